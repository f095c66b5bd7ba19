// probebake_bench --phong PROBE...: the Phong family (engine/phong_bake.h, docs/phong.md).
//
// Per probe and source face size S in --phong-faces (default 32,64: the talk's 32x32x6 and
// 64x64x6 chains, S16-S28), the resolution-matched Phong chain of M = log2 S + 1 levels
// (p_m = (N_m / 4)^2, lod.h PhongChainExponents, N_m = S >> m, every level filtered from the
// S source) is baked by every profile and fix-up; per combination the bench prints
//   - the wall time of the whole chain (filtering only, warm kernels, the device's source built
//     once per S; the float64 reference for comparison);
//   - the relative RMS against the float64 reference at the directions each level was filtered
//     for, worst level, and its mean over levels;
//   - the seam metrics of ibl-math.md 7.4 (seams.h MeasureSeams), S0 and S1 max and RMS, worst
//     level of size >= 2;
//   - the ground-truth seam error (seams.h MeasureSeamsAgainstReference) on level 2 (face S/4):
//     max relative error of per-face bilinear lookups within 2 texels of an edge and inside.
// The table of docs/phong.md is this output for tests/data/*.exr:
//   probebake_bench --skip-startup --phong tests/data/studio.exr tests/data/sunset.exr
#pragma once

#include <string>
#include <vector>

#include "engine/executor.h"
#include "engine/opencl/runtime.h"

namespace probebake::bench {

int PhongBench(const std::vector<std::string>& probes, const std::vector<int>& faces,
               engine::opencl::Runtime& runtime, engine::Executor& executor);

}  // namespace probebake::bench
