#!/bin/sh
# Regenerates docs/images/speed_error.{csv,png} and docs/images/cost_vs_face_size.png: builds the
# bench, runs it on the bundled probes (the default chain at several budgets, the brute_force
# profile, cmgen at 256..4096 samples, face sizes 64..1024, the Phong family on the 64x64x6 chain)
# and plots the CSV it writes
# (bench/plot_speed_error.py, Debian's python3-matplotlib). About 5 minutes on 2 cores.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
cmake --build "$build" --target probebake_bench -j"$(nproc)"
"$build/bench/probebake_bench" "$root/tests/data/sunset.exr" "$root/tests/data/studio.exr" \
  --runs 5 --skip-startup --brute-force --face-sizes 64,128,256,512,1024 --phong-chain 64 \
  --csv "$root/docs/images/speed_error.csv" | tee "$root/docs/images/speed_error.txt"
# Debian's interpreter, which has Debian's python3-matplotlib (another python3 may come first on PATH).
/usr/bin/python3 "$root/bench/plot_speed_error.py" "$root/docs/images/speed_error.csv" "$root/docs/images"
