#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang in a tree of their own and runs each for a
# fixed time, from its seed corpus (tests/fuzz/corpus/<name>) and its regression inputs
# (tests/fuzz/regressions/<name>). New inputs go to <build>/corpus/<name>, never into the
# repository. A crash, a leak, a sanitizer report or a hang fails the run and leaves the input in
# <build>/artifacts/<name>/: add it to tests/fuzz/regressions/<name>/ with the fix.
#   scripts/fuzz.sh [--seconds N] [--build DIR] [name...]     (names: probe spec upload)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=20
build="$root/build/fuzz"
targets=()
while (($#)); do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
((${#targets[@]})) || targets=(probe spec upload)
command -v clang++ >/dev/null || { echo "fuzz: clang++ not found (scripts/packages.txt: clang)" >&2; exit 1; }
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DPROBEBAKE_FUZZ=ON >/dev/null
fi
names=()
for t in "${targets[@]}"; do names+=("probebake_fuzz_$t"); done
cmake --build "$build" -j "${PROBEBAKE_JOBS:-$(nproc)}" --target "${names[@]}"
status=0
for t in "${targets[@]}"; do
  mkdir -p "$build/corpus/$t" "$build/artifacts/$t"
  log="$build/fuzz_$t.log"
  echo "fuzz: $t for ${seconds}s"
  # -timeout: one input taking longer is a hang; -rss_limit_mb: one using more is a finding.
  if ! ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
      "$build/tests/fuzz/probebake_fuzz_$t" -max_total_time="$seconds" -timeout=10 \
      -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$build/artifacts/$t/" "$build/corpus/$t" \
      "$root/tests/fuzz/corpus/$t" "$root/tests/fuzz/regressions/$t" >"$log" 2>&1; then
    tail -n 60 "$log" >&2
    echo "fuzz: $t FAILED; the input is in $build/artifacts/$t/" >&2
    status=1
    continue
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1)
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -n 1)
  corpus=$(find "$build/corpus/$t" -type f | wc -l)
  echo "fuzz: $t ok: $runs executions, $cov, $ft, $corpus new corpus inputs"
done
exit $status
