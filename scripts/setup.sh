#!/usr/bin/env bash
# First README command: installs the packages, builds in Release, and bakes a bundled real probe
# into out/ with examples/default.json.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
build=${PROBEBAKE_BUILD_DIR:-$root/build}
probe="$root/tests/data/sunset.exr"
echo "setup: baking $probe with examples/default.json"
"$build/server/probebaked" bake "$probe" --spec "$root/examples/default.json" --out "$root/out"
echo "setup: outputs are in $root/out (manifest: $root/out/manifest.json)"
