// Every specular level of a bake, for any lobe, profile and edge fix-up (docs/phong.md): the
// Phong-family profiles (phong, bent_phong, box, gaussian; job.h), hierarchical (GGX, its error
// budget), brute_force, reference and mirror levels. Bake() hands each level here (one call).
//
// Per profile, for one level of exponent p and face size N (source cube of face size N0):
//   phong       opencl::PhongGather (engine/opencl/phong_gather.h) at the fix-up's directions.
//   bent_phong  the same kernel at bent output directions (edge_fixup.h BentTexelDirection) with
//               kBentPhongOptions, the fraction of the talk's target angle chosen by the seam
//               metric and the error (docs/phong.md, "bent_phong").
//   box         the box chain (S18) read at this level's exponent: the solid-angle box
//               reductions of the source to N, N/2, N/4, ..., each read at the texels'
//               directions (seamless bilinear); the two adjacent mips whose kernel variance
//               brackets the lobe's 1 / p are blended so that the mixture's is 1 / p
//               (BoxProfileLevel: the variance of mip m read at phase f per axis is
//               (2/m)^2 (1/12 + f (1 - f)) in face units, averaged over the level's texels).
//               Outside the range the mips span (1 / p below the level's own box, or above the
//               coarsest mip) the nearest mip alone. The default size is BoxLevelSizeForExponent.
//   gaussian    per-face separable Gaussian blur of the source reduced to W = 2N (or N where 2N
//               does not divide N0), as a normalised convolution with the texels' solid angles
//               (blur(L Omega) / blur(Omega), taps beyond the face dropped: seams and all), then
//               reduced to N (or read at the moved directions). The blur's variance is the Phong
//               lobe's 1 / p (face units, rad^2 at the face centre) less the final step's
//               1 / (3 N^2) at a texel centre; taps to 4 sigma.
//   Both match the lobe's variance, not its shape, in face units (the solid-angle weights
//   narrow both a little away from the face centre), and blur within a face (gaussian) or read
//   across edges only through the bilinear lookups (box). Neither approximates the Phong kernel
//   to a fixed error (the talk, S18: "not even an approximation"), so each level records a
//   bound computed for it, PointLightBound.
// Mirror levels (the mirror rule, job.h PhongLevelIsMirror, or GGX roughness 0) are the source
// reduced to N (read at the moved directions under bent / warp). Edge fix-ups (edge_fixup.h): bent
// and warp filter at FixupFilterDirections (every profile but bent_phong, which bends its own:
// box reads its mips there, gaussian its blurred faces, both seamless bilinear); every level
// then gets ApplyEdgeFixup, the value part (blend / blend2, and the six-face average of a 1x1
// level).
//
// error_estimate: per approximate level, against the float32 brute force (within 1e-4 of the
// reference) on 32 sampled texels at the directions the level was filtered for, before the
// value-space fix-up (blend changes edge values on purpose); without an OpenCL device, against
// the float64 reference itself.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/edge_fixup.h"
#include "engine/filters/reference.h"
#include "engine/job/job.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

namespace opencl {
class DeviceSource;
}

// The bent_phong profile's fraction of the talk's target angle 2 A_c (edge_fixup.h BentOptions).
inline constexpr BentOptions kBentPhongOptions = kBentTriAce;

// Bound of the phong gather with its default plan (PhongGatherOptions; relative RMS against the
// reference, the limit tests/unit/opencl_phong_test.cpp enforces). Bakes of the phong and
// bent_phong profiles plan for the spec's budget instead (`specular.tolerance`, BakeForBudget).
// Box and gaussian: PointLightBound.
inline constexpr double kPhongProfileBound = 2e-3;

struct LevelFilterContext {
  const CubeMap& source;         // the probe's cube
  const SourceTexels* texels;    // float64 texels (reference profile; nullptr otherwise)
  opencl::DeviceSource* device;  // nullptr without OpenCL
  Executor& executor;
  JobControl& control;
  int stage = 0;
  int stages = 0;
  std::size_t index = 0;  // level index (for error messages)
};

struct LevelFilterResult {
  CubeMap cube;
  std::optional<ErrorEstimate> error_estimate;
  double estimate_ms = 0.0;  // of which measuring error_estimate (budgeted levels)
};

// Bakes one level of `spec` (resolved) as the file comment describes.
LevelFilterResult FilterSpecularLevel(const SpecularJob& spec, const SpecularLevelJob& level,
                                      const LevelFilterContext& context);

// The directions a level of face size `size` is filtered for under `spec`'s profile and fix-up
// (texel centres unless bent / warp / bent_phong).
std::vector<glm::dvec3> SpecularFilterDirections(const SpecularJob& spec, int size);

// Per-face Gaussian blur (the gaussian profile) of `source` to face size `size`; with
// `directions` (one per texel: bent / warp) the blurred face is read there (seamless bilinear)
// instead of reduced.
CubeMap GaussianProfileLevel(const CubeMap& source, double p, int size, Executor& executor,
                             const std::vector<glm::dvec3>& directions = {});

// The box profile's level of exponent p at face size `size` (which divides the source size);
// with `directions` its mips are read there.
CubeMap BoxProfileLevel(const CubeMap& source, double p, int size,
                        const std::vector<glm::dvec3>& directions = {});

// The bound of a box or gaussian level (exponent p, face size `size`, from a source of face
// `source_size`): the largest relative RMS error over the level's texels among point lights at a
// sampled set of spots of a face (per axis: the edge texel at its rim and centre, texels out to
// the face centre at their rims and centres, both sides of the centre; all pairs u <= v, the
// rest by the face's symmetries), of the profile's level of that light against the exactly
// filtered light (p + 1) / 2pi max(0, d.l)^p. It is a sampled worst case, not a proof: a probe is
// a positive sum of such lights, whose errors partly cancel (the bundled probes and the hard
// cases measure well under it, tests/unit/phong_profiles_test.cpp prints both), but coherent
// errors of many lights could add. The lights are placed at the finest resolution the profile
// reads (what its reduction of any finer source gives), so the bound depends on the source size
// only through the gaussian's W.
// `fixup`: the level's edge fix-up (bent / warp move the directions it is filtered for). A pure
// function of its arguments, memoised per process (a daemon computes it once per level spec).
double PointLightBound(Profile profile, double p, int size, int source_size, EdgeFixup fixup,
                       Executor& executor);

}  // namespace probebake::engine
