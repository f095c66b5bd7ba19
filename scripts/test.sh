#!/usr/bin/env bash
# Second README command (and what .ci/run calls): installs what is missing, builds if needed, and
# runs the whole test suite through ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
build=${PROBEBAKE_BUILD_DIR:-$root/build}
ctest --test-dir "$build" --output-on-failure -j "${PROBEBAKE_TEST_JOBS:-2}" "$@"
