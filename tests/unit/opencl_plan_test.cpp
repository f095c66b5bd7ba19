// The partitions of the `hierarchical` profile (engine/hierarchy/gather_plan.h): every source texel
// is summed at most once per tile, and the texels left out are exactly those no output of the
// tile can see (beyond every output's horizon), so the plan is the reference sum regrouped.
#include <gtest/gtest.h>

#include <glm/geometric.hpp>
#include <vector>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/hierarchy/gather_plan.h"

namespace probebake::engine::opencl {
namespace {

// For every tile: how many times each source texel is covered by the tile's entries. Node entries
// index the pack that starts at level `node_level` (node_first for GGX, cosine_first for
// irradiance).
std::vector<std::vector<int>> Coverage(const MomentPyramid& p, const TileSet& tiles,
                                       const GatherPlan& plan, int node_level) {
  const int n0 = p.source_size;
  std::vector<std::vector<int>> cover(tiles.count(), std::vector<int>(std::size_t{6} * n0 * n0, 0));
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    for (std::uint32_t e = plan.ranges[t * 4]; e < plan.ranges[t * 4 + 2]; ++e) {
      const std::uint32_t base = plan.list[2 * e], w = plan.list[2 * e + 1] >> 16,
                          stride = plan.list[2 * e + 1] & 0xffff;
      const bool texel = e < plan.ranges[t * 4 + 1];
      // The level of the entry: texels are level 0, nodes are found by their stride.
      int k = 0;
      if (!texel) {
        while (p.sizes[k] != static_cast<int>(stride)) ++k;
      }
      for (std::uint32_t r = 0; r < w; ++r) {
        for (std::uint32_t q = 0; q < w; ++q) {
          std::size_t index = base + r * stride + q;
          if (!texel) index += p.offset[node_level] - p.offset[k];
          const int s = p.sizes[k];
          const int f = static_cast<int>(index / (std::size_t(s) * s));
          const int j = static_cast<int>(index / s % s), i = static_cast<int>(index % s);
          const int span = 1 << k;
          for (int jj = 0; jj < span; ++jj)
            for (int ii = 0; ii < span; ++ii)
              ++cover[t][(std::size_t(f) * n0 + j * span + jj) * n0 + i * span + ii];
        }
      }
    }
  }
  return cover;
}

void ExpectExactPartition(const MomentPyramid& p, const TileSet& tiles, const GatherPlan& plan,
                          int node_level) {
  const auto cover = Coverage(p, tiles, plan, node_level);
  const std::vector<glm::dvec3> src = CubeDirections(p.source_size);
  for (std::size_t t = 0; t < tiles.count(); ++t) {
    for (std::size_t j = 0; j < src.size(); ++j) {
      ASSERT_LE(cover[t][j], 1) << "tile " << t << " texel " << j;
      if (cover[t][j] == 0) {
        // Left out: no lane of the tile sees it.
        for (int lane = 0; lane < kTileLanes; ++lane) {
          const glm::dvec3 r(tiles.dirs[t * 48 + lane], tiles.dirs[t * 48 + 16 + lane],
                             tiles.dirs[t * 48 + 32 + lane]);
          ASSERT_LE(glm::dot(r, src[j]), 1e-6) << "tile " << t << " dropped visible texel " << j;
        }
      }
    }
  }
}

TEST(OpenClPlan, GgxPartitionIsExact) {
  CubeMap cube(32);
  for (std::size_t k = 0; k < cube.texels.size(); ++k)
    cube.texels[k] = 1.0f + static_cast<float>(k % 5);
  Executor executor(2);
  const MomentPyramid p = BuildMomentPyramid(cube, 0, executor);
  for (double alpha : {0.01, 0.1, 0.5, 1.0}) {
    for (int size : {16, 5, 1}) {
      const TileSet tiles = MakeTileSet(size);
      const GatherPlan plan = BuildGgxPlan(p, tiles, alpha, GgxPlanOptions{}, executor);
      ExpectExactPartition(p, tiles, plan, p.node_first);
    }
  }
}

TEST(OpenClPlan, IrradiancePartitionIsExact) {
  CubeMap cube(32);
  Executor executor(2);
  const MomentPyramid p = BuildMomentPyramid(cube, 8, executor);
  for (int size : {8, 3, 1}) {
    const TileSet tiles = MakeTileSet(size);
    IrradiancePlanOptions o;
    o.terminator_face = 8;
    const GatherPlan plan = BuildIrradiancePlan(p, tiles, o, executor);
    ExpectExactPartition(p, tiles, plan, p.cosine_first);
  }
}

TEST(OpenClPlan, PyramidSumsAreExact) {
  CubeMap cube(16);
  for (std::size_t k = 0; k < cube.texels.size(); ++k) cube.texels[k] = static_cast<float>(k % 11);
  Executor executor(1);
  const MomentPyramid p = BuildMomentPyramid(cube, 8, executor);
  // The coarsest level's solid angles sum to 4 pi; its mean radiance is the cube's mean.
  const int top = p.levels() - 1;
  double omega = 0, s = 0, want = 0;
  for (std::size_t n = p.offset[top]; n < p.offset[top + 1]; ++n) {
    const float* g = &p.ggx[(n - p.offset[p.node_first]) * 12];
    omega += g[8];
    s += g[8] * g[9];
  }
  const std::vector<double> w = FaceSolidAngles(16);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 16; ++i) want += w[j * 16 + i] * cube.Texel(f, i, j)[0];
  EXPECT_NEAR(omega, 4.0 * 3.14159265358979323846, 1e-5);
  EXPECT_NEAR(s, want, 1e-5 * want);
}

}  // namespace
}  // namespace probebake::engine::opencl
