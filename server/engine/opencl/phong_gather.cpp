#include "engine/opencl/phong_gather.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>

#include "engine/base/errors.h"

namespace probebake::engine::opencl {

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Smallest alpha^2 the GGX kernel takes (filters.cpp, kMinAlpha2).
constexpr double kMinAlpha2 = 1e-12;

// The tiles of a cube of face size `size`, with `directions` (CubeMap order) in place of texel
// centres when given; every group cap is widened by the largest displacement, so the plan's
// angular tests stay conservative.
TileSet MakeTiles(int size, int group_side, const std::vector<glm::dvec3>& directions) {
  TileSet tiles = MakeTileSet(size, group_side);
  if (directions.empty()) return tiles;
  const std::size_t n = std::size_t{6} * size * size;
  if (directions.size() != n) {
    throw EngineError(ErrorCode::kInternal, "phong gather: " + std::to_string(directions.size()) +
                                                " directions for a cube of " + std::to_string(n) +
                                                " texels");
  }
  double shift = 0.0;
  for (int f = 0; f < kFaceCount; ++f)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        const glm::dvec3 c = TexelDirection(f, i, j, size);
        const glm::dvec3& d = directions[(static_cast<std::size_t>(f) * size + j) * size + i];
        shift = std::max(shift, std::acos(std::clamp(glm::dot(c, d), -1.0, 1.0)));
      }
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    for (int lane = 0; lane < kTileLanes; ++lane) {
      const int i = std::min(tiles.i0[t] + lane % kTileSide, size - 1);
      const int j = std::min(tiles.j0[t] + lane / kTileSide, size - 1);
      const glm::dvec3& d =
          directions[(static_cast<std::size_t>(tiles.face[t]) * size + j) * size + i];
      for (int c = 0; c < 3; ++c) tiles.dirs[t * 48 + c * 16 + lane] = static_cast<float>(d[c]);
    }
  }
  for (double& r : tiles.radius) r = std::min(std::numbers::pi, r + shift + 1e-6);
  return tiles;
}

CubeMap Assemble(const TileSet& tiles, const std::vector<std::array<double, 3>>& lanes) {
  CubeMap out(tiles.size);
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    for (int lane = 0; lane < kTileLanes; ++lane) {
      int f, i, j;
      if (!tiles.Lane(t, lane, &f, &i, &j)) continue;
      float* o = out.Texel(f, i, j);
      for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(lanes[t * kTileLanes + lane][c]);
    }
  }
  return out;
}

}  // namespace

double PhongCutoffAngle(double p, double epsilon) {
  if (!(p > 0.0) || !(epsilon > 0.0) || epsilon >= 1.0) return 0.0;
  const double c = std::exp(std::log(epsilon) / p);
  const double angle = std::acos(std::clamp(c, -1.0, 1.0));
  return angle >= 0.5 * std::numbers::pi ? 0.0 : angle;
}

double PhongPlanAlpha(double p) { return p > 0.0 ? std::min(1.0, 0.91 / std::sqrt(p)) : 1.0; }

CubeMap PhongGather(DeviceSource& source, double p, int size,
                    const std::vector<glm::dvec3>& directions, const PhongGatherOptions& options,
                    JobControl& control, FilterStats* stats) {
  FilterStats local;
  FilterStats& st = stats ? *stats : local;
  if (p < kPhongDirectBelow) {
    // The kernel's kink at the horizon (c^p, p < 2: unbounded second derivative there) defeats
    // the node Taylor sums; these lobes are wide, their levels small (face <= 8 by the engine's
    // size rule), and the direct sum over every source texel is cheap and exact to float.
    const ReferenceLobe lobe{ReferenceKernel::kPhong, p, 0.0};
    if (directions.empty()) return BruteForceCube(source, lobe, size, control, &st);
    const auto v = BruteForceAt(source, lobe, directions);
    CubeMap out(size);
    for (std::size_t t = 0; t < out.TexelCount(); ++t)
      for (int c = 0; c < 3; ++c) out.texels[t * 3 + c] = static_cast<float>(v[t][c]);
    return out;
  }
  const auto t0 = Clock::now();
  const MomentPyramid& pyramid = source.Pyramid();
  const TileSet tiles = MakeTiles(size, options.plan.group_side, directions);
  GgxPlanOptions plan_options = options.plan;
  plan_options.cutoff_angle = PhongCutoffAngle(p, options.cutoff_epsilon);
  Executor& executor = source.executor();
  const GatherPlan plan = BuildGgxPlan(pyramid, tiles, PhongPlanAlpha(p), plan_options, executor);
  st.plan_ms += MsSince(t0);
  control.Check();
  const auto lanes =
      GatherTiles(source, "phong_gather", static_cast<float>(p), tiles, plan, control, &st);
  return Assemble(tiles, lanes);
}

CubeMap GgxGatherAt(DeviceSource& source, double alpha, int size,
                    const std::vector<glm::dvec3>& directions, const GgxPlanOptions& options,
                    JobControl& control, FilterStats* stats) {
  FilterStats local;
  FilterStats& st = stats ? *stats : local;
  const auto t0 = Clock::now();
  const MomentPyramid& pyramid = source.Pyramid();
  const TileSet tiles = MakeTiles(size, options.group_side, directions);
  const GatherPlan plan =
      BuildGgxPlan(pyramid, tiles, alpha, options, source.executor());
  st.plan_ms += MsSince(t0);
  control.Check();
  const float alpha2 = static_cast<float>(std::max(alpha * alpha, kMinAlpha2));
  const auto lanes = GatherTiles(source, "ggx_gather", alpha2, tiles, plan, control, &st);
  return Assemble(tiles, lanes);
}

}  // namespace probebake::engine::opencl
