#!/usr/bin/env bash
# Configures (once) and builds the project in Release into ${PROBEBAKE_BUILD_DIR:-build}.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${PROBEBAKE_BUILD_DIR:-$root/build}
jobs=${PROBEBAKE_JOBS:-$(nproc)}
if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j "$jobs"
