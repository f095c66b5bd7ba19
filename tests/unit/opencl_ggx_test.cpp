// The `hierarchical` GGX profile (engine/hierarchy/gather_plan.h, kernels/ggx_gather.cl) against the
// float64 reference (engine/filters/reference.h) on the probes of tests/data and on synthetic hard cases.
//
// Metric: relative RMS = sqrt(sum (out - ref)^2 / sum ref^2) over the RGB values of the compared
// texels (every texel of small levels, a fixed random subset of larger ones).
//
// Bounds. The profile promises 0.5 % relative RMS per level (README, "Profiles"); that is the
// bound on real probes. Where it comes from: outputs are exact sums over source texels near the
// lobe and second-order Taylor sums over pyramid nodes further away. A node is used whole only
// when its distance exceeds (1 + 2 * 1.5) = 4 node radii from every output of the tile, where the
// kernel's relative third derivative times rho^3 is at most ~(rho / theta)^3 * O(10) ~ 0.15 of
// the node's own weight in the worst (sun-in-node) case, and ~ (rho/theta)^2 / 6 < 1 % for smooth
// content; the far weight fraction is itself small, which leaves the measured 1e-4 .. 1.5e-3 on
// the probes (benchmark table in the README). Constant input is exact: every radiance term is
// (L - lref) with lref = the smallest radiance of the tile's entries = the constant, i.e. 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <random>
#include <string>
#include <vector>

#include "engine/cubemap/cubemap.h"
#include "engine/base/executor.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "engine/image/probe.h"
#include "engine/filters/reference.h"
#include "support/engine_cases.h"
#include "support/opencl_fixture.h"

namespace probebake::engine {
namespace {

using test_support::AllFinite;
using test_support::BundledProbes;
using test_support::CompareToReference;
using test_support::CornerSun;
using test_support::ReferenceError;
using test_support::TestExecutor;
using test_support::TestRuntime;

// This file's fixed texel samples (test_support::SampleTexels, seeded per size).
std::vector<std::size_t> Texels(int size, std::size_t count) {
  return test_support::SampleTexels(size, count, 12345u + static_cast<unsigned>(size));
}

constexpr double kProfileBound = 5e-3;  // the profile's promise: 0.5 % relative RMS per level

TEST(OpenClGgx, ProbesWithinProfileBound) {
  NullJobControl control;
  // Source 64: levels from near-mirror to rough, down to 2x2 and 1x1.
  const struct {
    double roughness;
    int size;
  } levels[] = {{0.1, 32}, {0.2, 32}, {0.35, 16}, {0.5, 8}, {0.75, 4}, {1.0, 2}, {1.0, 1}};
  for (auto& [name, cube] : BundledProbes(64)) {
    const SourceTexels src = MakeSourceTexels(cube);
    opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
    for (const auto& l : levels) {
      const double alpha = l.roughness * l.roughness;
      const CubeMap out =
          opencl::GgxGather(device, alpha, l.size, opencl::GgxPlanOptions{}, control);
      ASSERT_TRUE(AllFinite(out));
      const ReferenceError e =
          CompareToReference(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, alpha}, Texels(l.size, 96));
      std::printf(
          "hierarchical ggx %-16s roughness %.2f size %2d: relative RMS %.2e (worst texel %.2e)\n",
          name.c_str(), l.roughness, l.size, e.rel_rms, e.worst_texel);
      EXPECT_LT(e.rel_rms, kProfileBound) << name << " roughness " << l.roughness << " size "
                                          << l.size << " worst " << e.worst_texel;
    }
  }
}

TEST(OpenClGgx, ConstantInputIsExact) {
  NullJobControl control;
  CubeMap cube(32);
  for (float& v : cube.texels) v = 0.7123f;
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (double r : {0.05, 0.3, 1.0}) {
    for (int size : {32, 7, 2, 1}) {
      const CubeMap out = opencl::GgxGather(device, r * r, size, opencl::GgxPlanOptions{}, control);
      for (float v : out.texels) ASSERT_EQ(v, 0.7123f) << "roughness " << r << " size " << size;
    }
  }
}

// A 0.5-degree sun of 1e6 centred on the cube corner (1, 1, 1) over a sky of 1: the corner
// texels of three faces share it. Near the sun the outputs are sun-dominated; away from it the
// sky must survive the sun's magnitude in the sums (compensated summation).
TEST(OpenClGgx, HalfDegreeSunOnCubeCorner) {
  NullJobControl control;
  const CubeMap cube = CornerSun(64);
  const glm::dvec3 sun = glm::normalize(glm::dvec3(1, 1, 1));
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (const auto& [r, size] : {std::pair{0.1, 32}, {0.3, 16}, {0.7, 4}}) {
    const double alpha = r * r;
    const CubeMap out = opencl::GgxGather(device, alpha, size, opencl::GgxPlanOptions{}, control);
    ASSERT_TRUE(AllFinite(out));
    const ReferenceLobe lobe{ReferenceKernel::kGgx, 0.0, alpha};
    // Texels around the corner (sun-dominated) and everywhere else.
    std::vector<std::size_t> near, far;
    const std::vector<glm::dvec3> dirs = CubeDirections(size);
    for (std::size_t t = 0; t < dirs.size(); ++t)
      (glm::dot(dirs[t], sun) > 0.9 ? near : far).push_back(t);
    std::mt19937 rng(7);
    std::shuffle(far.begin(), far.end(), rng);
    far.resize(std::min<std::size_t>(far.size(), 64));
    const ReferenceError en = CompareToReference(out, src, lobe, near);
    const ReferenceError ef = CompareToReference(out, src, lobe, far);
    EXPECT_LT(en.rel_rms, kProfileBound) << "near the sun, roughness " << r;
    EXPECT_LT(ef.rel_rms, kProfileBound) << "sky, roughness " << r;
  }
}

// One hot texel on an edge of +X (its top row, middle), zero elsewhere: outputs >= 0, finite,
// the brightest output points at it, and the reference is matched.
TEST(OpenClGgx, HotTexelOnEdge) {
  NullJobControl control;
  const int n = 32;
  CubeMap cube(n);
  cube.Texel(kPosX, n / 2, 0)[0] = 1e3f;
  cube.Texel(kPosX, n / 2, 0)[1] = 1e3f;
  cube.Texel(kPosX, n / 2, 0)[2] = 1e3f;
  const glm::dvec3 hot = TexelDirection(kPosX, n / 2, 0, n);
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (const auto& [r, size] : {std::pair{0.15, 16}, {0.4, 8}}) {
    const double alpha = r * r;
    const CubeMap out = opencl::GgxGather(device, alpha, size, opencl::GgxPlanOptions{}, control);
    ASSERT_TRUE(AllFinite(out));
    std::size_t best = 0;
    for (std::size_t t = 0; t < out.TexelCount(); ++t) {
      ASSERT_GE(out.texels[t * 3], 0.0f);
      if (out.texels[t * 3] > out.texels[best * 3]) best = t;
    }
    const std::vector<glm::dvec3> dirs = CubeDirections(size);
    EXPECT_GT(glm::dot(dirs[best], hot), std::cos(2.5 * 2.0 / size))
        << "argmax far from the hot texel";
    // Only texels that see the hot texel carry signal: compare where the reference is non-zero.
    const ReferenceError e =
        CompareToReference(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, alpha}, Texels(size, 1u << 20));
    EXPECT_LT(e.rel_rms, kProfileBound) << "roughness " << r;
  }
}

// Texel-scale checkerboard (0 and 2 on alternate source texels): every lobe wider than a texel
// averages it; the sums over pyramid nodes see the exact node means.
TEST(OpenClGgx, TexelCheckerboard) {
  NullJobControl control;
  const int n = 64;
  CubeMap cube(n);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) cube.Texel(f, i, j)[c] = ((i + j + f) % 2) ? 2.0f : 0.0f;
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (const auto& [r, size] : {std::pair{0.1, 32}, {0.3, 16}, {0.8, 4}}) {
    const double alpha = r * r;
    const CubeMap out = opencl::GgxGather(device, alpha, size, opencl::GgxPlanOptions{}, control);
    ASSERT_TRUE(AllFinite(out));
    const ReferenceError e =
        CompareToReference(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, alpha}, Texels(size, 96));
    EXPECT_LT(e.rel_rms, kProfileBound) << "roughness " << r;
  }
}

// 1x1 and 2x2 levels of a rough lobe on a probe, every texel compared.
TEST(OpenClGgx, TinyLevels) {
  NullJobControl control;
  for (auto& [name, cube] : BundledProbes(32)) {
    const SourceTexels src = MakeSourceTexels(cube);
    opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
    for (int size : {1, 2}) {
      for (double r : {0.3, 1.0}) {
        const CubeMap out =
            opencl::GgxGather(device, r * r, size, opencl::GgxPlanOptions{}, control);
        const ReferenceError e =
            CompareToReference(out, src, ReferenceLobe{ReferenceKernel::kGgx, 0.0, r * r}, Texels(size, 64));
        EXPECT_LT(e.rel_rms, kProfileBound) << name << " size " << size << " roughness " << r;
      }
    }
  }
}

// Results do not depend on the number of threads that built the plan (fixed chunking).
TEST(OpenClGgx, DeterministicAcrossThreadCounts) {
  NullJobControl control;
  auto probes = BundledProbes(32);
  const CubeMap& cube = probes.front().second;
  Executor one(1);
  opencl::DeviceSource a(TestRuntime(), cube, one, 0);
  opencl::DeviceSource b(TestRuntime(), cube, TestExecutor(), 0);
  const CubeMap x = opencl::GgxGather(a, 0.09, 16, opencl::GgxPlanOptions{}, control);
  const CubeMap y = opencl::GgxGather(b, 0.09, 16, opencl::GgxPlanOptions{}, control);
  EXPECT_EQ(x.texels, y.texels);
}

}  // namespace
}  // namespace probebake::engine
