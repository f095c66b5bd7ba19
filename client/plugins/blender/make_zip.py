#!/usr/bin/env python3
"""Builds the installable add-on: probebake_blender.zip holding probebake_blender/ (the package)
and probebake_blender/presets/ (the repository's examples/*.json as spec presets).

  python3 client/plugins/blender/make_zip.py OUT.zip

Install it in Blender with Edit > Preferences > Add-ons > Install... The zip is reproducible:
entries are sorted and carry a fixed timestamp.
"""

import glob
import os
import sys
import zipfile

HERE = os.path.dirname(os.path.realpath(__file__))
PACKAGE = os.path.join(HERE, "probebake_blender")
EXAMPLES = os.path.normpath(os.path.join(HERE, "..", "..", "..", "examples"))
FIXED_TIME = (2026, 1, 1, 0, 0, 0)


def entries():
    out = []
    for root, dirs, files in os.walk(PACKAGE):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith((".py", ".json", ".md")):
                path = os.path.join(root, name)
                out.append((path, os.path.join("probebake_blender",
                                               os.path.relpath(path, PACKAGE))))
    for path in sorted(glob.glob(os.path.join(EXAMPLES, "*.json"))):
        out.append((path, "probebake_blender/presets/" + os.path.basename(path)))
    return sorted(out, key=lambda e: e[1])


def main(argv):
    if len(argv) != 2:
        sys.stderr.write("usage: make_zip.py OUT.zip\n")
        return 2
    out = argv[1]
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    tmp = out + ".tmp"
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for src, arc in entries():
            info = zipfile.ZipInfo(arc, FIXED_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            with open(src, "rb") as f:
                z.writestr(info, f.read())
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
