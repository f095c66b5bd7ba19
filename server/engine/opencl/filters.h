// The OpenCL filters: the `hierarchical` profile (GGX levels and irradiance, gather_plan.h and
// kernels/ggx_gather.cl, kernels/irradiance_gather.cl), the `brute_force` profile (the reference
// definition in float32 with compensated sums, kernels/brute_force.cl) and the SH projection
// (kernels/sh_project.cl). Every output is finite: an output whose kernel sum is not positive
// takes the nearest source texel.
#pragma once

#include <array>
#include <glm/vec3.hpp>
#include <memory>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/reference.h"
#include "engine/hierarchy/gather_plan.h"
#include "engine/math/sh.h"
#include "engine/opencl/runtime.h"

namespace probebake::engine::opencl {

// What one filter call did (the benchmark prints it).
struct FilterStats {
  std::size_t tiles = 0;
  std::size_t pairs = 0;  // (output lane, source entry) pairs evaluated, unused lanes included
  std::size_t texel_pairs = 0;  // of which with source texels (the rest: pyramid nodes)
  int finest_level = 0;         // hierarchical: the finest pyramid level used
  std::size_t fallbacks = 0;    // outputs that took the nearest source texel
  double plan_ms = 0, upload_ms = 0, kernel_ms = 0, finish_ms = 0;
};

// One source cube on the device for the duration of a bake: its texels, its moment pyramid (built
// on first use) and a command queue. `source` must outlive it.
class DeviceSource {
 public:
  // irradiance_face > 0 also builds the pyramid's irradiance moments down to that face size
  // (IrradiancePlanOptions::terminator_face; IrradianceGather needs it).
  DeviceSource(Runtime& runtime, const CubeMap& source, Executor& executor,
               int irradiance_face = IrradiancePlanOptions{}.terminator_face);
  ~DeviceSource();
  DeviceSource(const DeviceSource&) = delete;
  DeviceSource& operator=(const DeviceSource&) = delete;

  const CubeMap& cube() const;
  Runtime& runtime() const;
  Executor& executor() const;
  const MomentPyramid& Pyramid();  // built on first call
  double pyramid_ms() const;

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

// GGX level of roughness alpha (> 0), face size `size` (hierarchical profile).
CubeMap GgxGather(DeviceSource& source, double alpha, int size, const GgxPlanOptions& options,
                  JobControl& control, FilterStats* stats = nullptr);

// A pyramid gather with a caller-built plan over `tiles` (texel or direction tiles), for the
// kernels with ggx_gather's argument list (texels, nodes, list, ranges, dirs, lref, float param,
// tile base, tile count, out): ggx_gather (param alpha^2) and phong_gather (param p). Returns
// one RGB per lane, 16 per tile in tile order, resolved as out = lref + N / W with the
// nearest-source-texel fallback (unused lanes included).
std::vector<std::array<double, 3>> GatherTiles(DeviceSource& source, const char* kernel,
                                               float param, const TileSet& tiles,
                                               const GatherPlan& plan, JobControl& control,
                                               FilterStats* stats = nullptr);

// Irradiance map (E / pi), face size `size` (hierarchical profile).
CubeMap IrradianceGather(DeviceSource& source, int size, const IrradiancePlanOptions& options,
                         JobControl& control, FilterStats* stats = nullptr);

// The reference definition in float32 for every texel of a cube of face size `size`.
CubeMap BruteForceCube(DeviceSource& source, const ReferenceLobe& lobe, int size,
                       JobControl& control, FilterStats* stats = nullptr);

// The reference definition in float32 at chosen unit directions.
std::vector<std::array<double, 3>> BruteForceAt(DeviceSource& source, const ReferenceLobe& lobe,
                                                const std::vector<glm::dvec3>& dirs);

// SH projection of every source texel, any order in [1, kMaxShOrder].
ShCoefficients ShProject(DeviceSource& source, int order);

// Runs every kernel once on a tiny cube with the local sizes the filters use, so that PoCL's
// per-launch compilation happens at start-up (and lands in its kernel cache). Returns the wall ms.
double WarmUp(Runtime& runtime, Executor& executor);

}  // namespace probebake::engine::opencl
