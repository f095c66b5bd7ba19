// Seam metrics of a cube level (docs/formulas.md 7.4).
//
// Texel metrics, over the 12 edges (edge_fixup.h's derived table) and every position k along
// each, with a_d / b_d the texels at depth d on the two sides (paired across the edge):
//   S0 = max_k |a0 - b0| / max(eps, (a0 + b0)/2)                      C0 jump
//   S1 = max_k |(a0 - a1) - (b1 - b0)| / max(eps, (a0 + b0)/2)        slope jump ("gradation
//        velocity", S30): the one-texel differences on either side should continue each other
// per channel, the maximum over R, G, B. eps = relative_floor * the level's mean of that channel,
// so near-black texels do not dominate. S1 needs depth 1, i.e. S >= 2. Both are O(1/S) even
// for a perfectly filtered smooth environment: S0 because paired texel centres are a texel apart,
// S1 because lines of constant along-edge coordinate kink at the edge. The maxima are usually set
// at the corners; the RMS over all positions shows the typical edge.
//
// Ground-truth metric: the level sampled the way the runtime will sample it, against a reference
// function (e.g. the float64 brute-force filter at the same directions):
//   - paths are great circles crossing each edge perpendicularly at the along-edge texel centres
//     (every along_stride-th), reaching path_texels edge-texel widths (angle) into each face with
//     samples_per_texel samples per such width; samples deeper than path_texels texels (face
//     coordinates) are dropped;
//   - sampling is per-face bilinear with clamp, no seamless filtering, with the fix-up's lookup
//     transform (FixupLookupCoords: warp's inverse);
//   - the relative error |sample - ref| / max(eps, ref) (per channel, the maximum over R, G, B;
//     eps = relative_floor * the level's channel mean) is reported as max and RMS separately for
//     samples within near_texels of a face border and for the rest of the path (the interior).
// This is the honest metric for bent and warp, which change what a texel position means.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <glm/vec3.hpp>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/job/job.h"

namespace probebake::engine {

struct SeamOptions {
  double relative_floor = 1e-3;
};

struct SeamMetrics {
  int size = 0;
  double s0 = 0.0;
  double s1 = 0.0;
  double s0_rms = 0.0;  // RMS over every edge position and channel (the max is set by corners)
  double s1_rms = 0.0;
  std::array<double, 12> edge_s0{};
  std::array<double, 12> edge_s1{};
  bool has_slope = false;  // S1 is defined (size >= 2)
};
SeamMetrics MeasureSeams(const CubeMap& level, const SeamOptions& options = {});

// Per-face bilinear lookup with clamp-to-edge at face coordinates of FixupLookupCoords.
std::array<double, 3> SampleCubeRuntime(const CubeMap& level, const glm::dvec3& d, EdgeFixup fixup,
                                        int newton_steps = -1);

using ReferenceFunction = std::function<std::array<double, 3>(const glm::dvec3&)>;

struct GroundTruthSeamOptions {
  double path_texels = 4.0;
  int samples_per_texel = 4;
  double near_texels = 2.0;
  int along_stride = 1;
  double relative_floor = 1e-3;
  int newton_steps = -1;  // warp lookup (-1: converged)
};

struct GroundTruthSeamError {
  double near_max = 0.0;
  double near_rms = 0.0;
  double interior_max = 0.0;
  double interior_rms = 0.0;
  std::size_t near_samples = 0;
  std::size_t interior_samples = 0;
};

// `reference` is called from the executor's threads when one is given (it must be thread-safe).
GroundTruthSeamError MeasureSeamsAgainstReference(const CubeMap& level, EdgeFixup lookup,
                                                  const ReferenceFunction& reference,
                                                  const GroundTruthSeamOptions& options = {},
                                                  Executor* executor = nullptr);

}  // namespace probebake::engine
