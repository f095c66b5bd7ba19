#!/usr/bin/env bash
# systemd-analyze verify of deploy/systemd/probebaked.service, with ExecStart pointed at the built
# probebaked (verify checks that the binary exists). verify exits 0 on unknown keys or bad values
# (it only warns), so any output at all fails the test.
# Usage: systemd_verify_test.sh SYSTEMD_ANALYZE PROBEBAKED
set -euo pipefail
analyze="$1" probebaked="$2"
here=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
sed "s|^ExecStart=/usr/bin/probebaked |ExecStart=$probebaked |" "$here/../../deploy/systemd/probebaked.service" \
  >"$T/probebaked.service"
grep -q "^ExecStart=$probebaked serve" "$T/probebaked.service" || { echo "FAIL: no ExecStart=/usr/bin/probebaked line"; exit 1; }
set +e
out=$("$analyze" verify "$T/probebaked.service" 2>&1)
rc=$?
set -e
if [[ $rc != 0 || -n "$out" ]]; then
  echo "FAIL: systemd-analyze verify: exit $rc"
  echo "$out"
  exit 1
fi
# A planted mistake must be reported (the check itself works).
sed 's/^ProtectSystem=strict$/ProtectSystm=strict/' "$T/probebaked.service" >"$T/broken.service"
out=$("$analyze" verify "$T/broken.service" 2>&1 || true)
grep -q "Unknown key 'ProtectSystm'" <<<"$out" || { echo "FAIL: a misspelt key was not reported: $out"; exit 1; }
echo "systemd_verify_test: passed (and a misspelt key is reported)"
