// The specular levels of the Phong-family profiles (phong, bent_phong, box, gaussian; job.h) and
// every level with an edge fix-up, for any lobe and profile (docs/phong.md). Bake() hands such a
// level here (one call); everything else it filters itself.
//
// Per profile, for one level of exponent p and face size N (source cube of face size N0):
//   phong       opencl::PhongGather (engine/opencl/phong_gather.h) at the fix-up's directions.
//   bent_phong  the same kernel at bent output directions (edge_fixup.h BentTexelDirection) with
//               kBentPhongOptions, the fraction of the talk's target angle chosen by the seam
//               metric and the error (docs/phong.md, "bent_phong").
//   box         the solid-angle box reduction of the source to N (cubemap.h ReduceTo), the talk's
//               box chain (S18): level m holds p_m = N_m^2 (lod.h BoxChainExponents), whatever
//               was asked; the default size is BoxLevelSizeForExponent.
//   gaussian    per-face separable Gaussian blur of the source reduced to W = 2N (or N where 2N
//               does not divide N0), clamped at each face's edges (seams and all), then reduced
//               to N. The blur's standard deviation is the Phong lobe's, 1 / sqrt(p) radians, in
//               face texels at the face centre: sigma = W / (2 sqrt(p)); taps to 3 sigma.
// Mirror levels (the mirror rule, job.h PhongLevelIsMirror, or GGX roughness 0) are the source
// reduced to N. Edge fix-ups (edge_fixup.h): bent and warp filter at FixupFilterDirections (the
// reference, brute_force, hierarchical and phong profiles; box and gaussian have no direction
// to move and refuse them, as bent_phong does); every level then gets ApplyEdgeFixup, the value
// part (blend / blend2, and the six-face average of a 1x1 level).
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

#include "engine/bake.h"
#include "engine/cubemap.h"
#include "engine/edge_fixup.h"
#include "engine/executor.h"
#include "engine/job.h"
#include "engine/reference.h"

namespace probebake::engine {

namespace opencl {
class DeviceSource;
}

// The bent_phong profile's fraction of the talk's target angle 2 A_c (edge_fixup.h BentOptions).
inline constexpr BentOptions kBentPhongOptions = kBentTriAce;

// Documented bounds of the Phong-family profiles (relative RMS against the reference; each is
// the limit tests/unit/opencl_phong_test.cpp or phong_profiles_test.cpp enforces).
inline constexpr double kPhongProfileBound = 2e-3;
inline constexpr double kBoxProfileBound = 0.5;
inline constexpr double kGaussianProfileBound = 0.5;

// True when FilterSpecularLevel must bake this level (a Phong-family profile or a fix-up).
bool HandlesSpecularLevel(const SpecularJob& spec);

struct LevelFilterContext {
  const CubeMap& source;              // the probe's cube
  const SourceTexels* texels;         // float64 texels (reference profile; nullptr otherwise)
  opencl::DeviceSource* device;       // nullptr without OpenCL
  Executor& executor;
  JobControl& control;
  int stage = 0;
  int stages = 0;
  std::size_t index = 0;  // level index (for error messages)
};

struct LevelFilterResult {
  CubeMap cube;
  std::optional<ErrorEstimate> error_estimate;
};

// Bakes one level of `spec` (resolved) as the file comment describes.
LevelFilterResult FilterSpecularLevel(const SpecularJob& spec, const SpecularLevelJob& level,
                                      const LevelFilterContext& context);

// The directions a level of face size `size` is filtered for under `spec`'s profile and fix-up
// (texel centres unless bent / warp / bent_phong).
std::vector<glm::dvec3> SpecularFilterDirections(const SpecularJob& spec, int size);

// Per-face Gaussian blur (the gaussian profile) of `source` to face size `size`.
CubeMap GaussianProfileLevel(const CubeMap& source, double p, int size, Executor& executor);

// The manifest's "specular.lod" (lod.h, per profile): GGX levels UE4's roughness mapping; Phong /
// Blinn levels that form a halving chain from level 0 the resolution-matched fit of their stored
// exponents (box: of BoxChainExponents, without the bilinear widening it already includes);
// other Phong / Blinn level sets an explicit per-level table. `levels` are the results' kernels
// and sizes in level order.
nlohmann::json SpecularLodManifest(const SpecularJob& spec,
                                   const std::vector<SpecularLevelResult>& levels);

}  // namespace probebake::engine
