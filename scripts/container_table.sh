#!/usr/bin/env bash
# The size and error table of docs/containers.md: examples/default.json baked on a probe once per
# texel format of the KTX2 and DDS containers (and once with zstd supercompression per KTX2
# format), then each specular file's bytes, encoding error and the container's write time from
# the manifests.
#   scripts/container_table.sh BUILD_DIR OUT_DIR [PROBE.exr]   (default tests/data/sunset.exr)
set -euo pipefail
build=$1 out=$2
probe=${3:-$(dirname "$0")/../tests/data/sunset.exr}
root=$(dirname "$0")/..
mkdir -p "$out"
run() {  # name, outputs JSON
  local spec="$out/$1.json"
  /usr/bin/python3 - "$root/examples/default.json" "$2" > "$spec" <<'PY'
import json, sys
spec = json.load(open(sys.argv[1]))
spec["outputs"] = json.loads(sys.argv[2])
print(json.dumps(spec))
PY
  rm -rf "$out/$1"
  "$build/server/probebaked" bake "$probe" --spec "$spec" --out "$out/$1" --no-cache --quiet > /dev/null
}
names=()
for f in rgba16f rgba32f bc6h; do
  run "dds-$f" "{\"containers\": [\"dds\"], \"dds_format\": \"$f\"}"; names+=("dds-$f")
done
for f in rgba16f rgba32f bc6h astc_4x4_hdr; do
  for s in none zstd; do
    run "ktx2-$f-$s" "{\"containers\": [\"ktx2\"], \"ktx2_format\": \"$f\", \"ktx2_supercompression\": \"$s\"}"
    names+=("ktx2-$f-$s")
  done
done
/usr/bin/python3 - "$out" "${names[@]}" <<'PY'
import json, sys
out, names = sys.argv[1], sys.argv[2:]
print("| container | format | supercompression | bytes | rel_rms | max_rel | rel_rms per mip | write time (s) |")
print("|---|---|---|---|---|---|---|---|")
for n in names:
    kind = n.split("-")[0]
    c = json.load(open(f"{out}/{n}/manifest.json"))["containers"][kind]
    f = c["specular"]["files"][0]
    e = f["encoding_error"]
    mips = ", ".join(f"{m['encoding_error']['rel_rms']:.2e}" for m in f["mips"])
    sc = c.get("supercompression", "—")
    print(f"| {f['file']} | {c['format']} | {sc} | {f['bytes']} | {e['rel_rms']:.2e} | "
          f"{e['max_rel']:.2e} | {mips} | {c['write_ms'] / 1000:.2f} |")
PY
