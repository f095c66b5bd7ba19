#!/usr/bin/env bash
# Installs the Debian packages of scripts/packages.txt that are missing. Idempotent and
# non-interactive; does nothing (and needs no network) when everything is installed.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
mapfile -t wanted < <(sed -e 's/#.*//' -e '/^\s*$/d' -e 's/\s\+$//' "$here/packages.txt")
missing=()
# The independent container readers the tests run (tests/validators: ktx-parse, gltf-validator,
# parse-dds): exactly the versions of its package-lock.json, from the npm registry. Needs node
# and npm (Debian's nodejs has no npm; the npm package brings it).
install_validators() {
  local v="$here/../tests/validators"
  if [[ -f "$v/node_modules/.package-lock.json" && "$v/node_modules/.package-lock.json" -nt "$v/package-lock.json" ]]; then
    return 0
  fi
  if ! command -v npm >/dev/null; then
    local sudo=""
    if [[ $(id -u) -ne 0 ]]; then sudo="sudo"; fi
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq npm
  fi
  echo "install-deps: npm ci in tests/validators"
  (cd "$v" && npm ci --no-audit --no-fund --loglevel=error)
}
for p in "${wanted[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#wanted[@]} packages present"
  install_validators
  exit 0
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq "${missing[@]}"
install_validators
