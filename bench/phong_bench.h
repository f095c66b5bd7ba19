// probebake_bench --phong PROBE...: the Phong family (engine/pipeline/phong_bake.h, docs/phong.md).
//
// Per probe and source face size S in --phong-faces (default 32,64: the talk's 32x32x6 and
// 64x64x6 chains, S16-S28), the resolution-matched Phong chain of M = log2 S + 1 levels
// (p_m = (N_m / 4)^2, lod.h PhongChainExponents, N_m = S >> m, every level filtered from the
// S source) is baked by every profile and fix-up; per combination the bench prints
//   - the wall time of the whole chain, fastest of 3 runs (filtering and each level's error
//     estimate, warm kernels, the device's source built once per S, box / gaussian's memoised
//     PointLightBound warmed; the float64 reference, run once, for comparison);
//   - the relative RMS against the float64 reference at the directions each level was filtered
//     for: worst level of size >= 2, mean over levels, the 1x1 level, and the largest ratio of a
//     level's error to the bound its bake recorded (error_estimate.bound: the profile's
//     documented bound, or box / gaussian's PointLightBound of that level; levels whose values a
//     fix-up changed after filtering are left out, 0 when none is left);
//   - on level 1 (face S/2): its error, the seam metrics of docs/formulas.md 7.4 (seams.h
//     MeasureSeams), S0 and S1 max and RMS, and the ground-truth seam error (seams.h
//     MeasureSeamsAgainstReference): max relative error of per-face bilinear lookups within 2
//     texels of an edge and inside;
//   - after each table, the seam metrics of every level of size >= 2 (docs/formulas.md 7.4 asks for
//     them per level): face, S0 max and RMS, S1 max and RMS.
// The table of docs/phong.md is this output for tests/data/*.exr:
//   probebake_bench --skip-startup --phong tests/data/studio.exr tests/data/sunset.exr
#pragma once

#include <string>
#include <vector>

#include "engine/base/executor.h"
#include "engine/opencl/runtime.h"

namespace probebake::bench {

int PhongBench(const std::vector<std::string>& probes, const std::vector<int>& faces,
               engine::opencl::Runtime& runtime, engine::Executor& executor);

// The resolution-matched Phong chain of `path` at source face `face` (no fix-up) per profile:
// phong and bent_phong at each of `budgets` (specular.tolerance), box, gaussian; the chain's wall
// time (fastest of 3, error estimates included) and its worst level of size >= 2 against the
// float64 reference. The reference's own time is the row with profile "reference".
struct PhongChainRow {
  std::string profile;
  double budget = 0;  // 0: not budgeted
  double ms = 0;
  double worst = 0;
};
std::vector<PhongChainRow> PhongChainRows(const std::string& path, int face,
                                          const std::vector<double>& budgets,
                                          engine::opencl::Runtime& runtime,
                                          engine::Executor& executor);

}  // namespace probebake::bench
