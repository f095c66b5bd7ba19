// The `brute_force` profile (kernels/brute_force.cl: the reference definition in float32 with
// compensated sums) against the float64 reference: 1e-4 relative RMS.
//
// Bound, derived: directions, solid angles and radiance are rounded to float (relative 6e-8);
// 1 - cos comes from the chord, so the kernel's argument keeps that relative accuracy even at the
// lobe centre, and the GGX / Phong weights amplify it at most by their logarithmic slope
// (p (1 - c) for Phong, 2 (1 - c) / den for GGX, both O(1) where the weight matters): ~1e-6 per
// weight. Block sums of 32 terms add <= 31 ulp (2e-6) of their absolute sum, the compensated
// outer sum nothing that grows with the number of terms. The output error is therefore a few
// 1e-6 at most, also beside a 1e6 sun. The exception is a kernel with a step at the horizon
// (Phong p = 0, a hard-edged hemisphere): texels within ~1e-7 of an output's horizon can land on
// either side once directions are rounded to float, each moving Omega_j / 2 pi (~2e-4 at 32) of
// the weight; a few such texels give the measured 7e-5. 1e-4 is the profile's promise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <random>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/reference.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "support/opencl_fixture.h"

namespace probebake::engine {
namespace {

using test_support::TestRuntime;

using test_support::TestExecutor;

CubeMap SkyWithSun(int n) {
  CubeMap cube(n);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.5f, 1.5f);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) cube.Texel(f, i, j)[c] = u(rng);
  for (int c = 0; c < 3; ++c) cube.Texel(kPosX, 0, 0)[c] = 1e6f;  // on the cube corner
  return cube;
}

double RelRms(const CubeMap& out, const SourceTexels& src, const ReferenceLobe& lobe) {
  const std::vector<glm::dvec3> dirs = CubeDirections(out.size);
  double e2 = 0, r2 = 0;
  for (std::size_t t = 0; t < dirs.size(); ++t) {
    const auto ref = ReferenceFilterAt(src, lobe, dirs[t]);
    for (int c = 0; c < 3; ++c) {
      e2 += (out.texels[t * 3 + c] - ref[c]) * (out.texels[t * 3 + c] - ref[c]);
      r2 += ref[c] * ref[c];
    }
  }
  return std::sqrt(e2 / r2);
}

constexpr double kBound = 1e-4;

TEST(OpenClBruteForce, MatchesReference) {
  NullJobControl control;
  const CubeMap cube = SkyWithSun(32);
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  const ReferenceLobe lobes[] = {
      {ReferenceKernel::kCosine, 0, 0},    {ReferenceKernel::kGgx, 0, 0.01},
      {ReferenceKernel::kGgx, 0, 0.2},     {ReferenceKernel::kGgx, 0, 1.0},
      {ReferenceKernel::kPhong, 0.0, 0},   {ReferenceKernel::kPhong, 50.0, 0},
      {ReferenceKernel::kPhong, 5000.0, 0}};
  for (const ReferenceLobe& lobe : lobes) {
    for (int size : {16, 1}) {
      const CubeMap out = opencl::BruteForceCube(device, lobe, size, control);
      const double e = RelRms(out, src, lobe);
      std::printf("brute_force kernel %d exponent %g alpha %g size %d: relative RMS %.2e\n",
                  static_cast<int>(lobe.kernel), lobe.exponent, lobe.alpha, size, e);
      EXPECT_LT(e, kBound) << "kernel " << static_cast<int>(lobe.kernel) << " size " << size;
    }
  }
}

TEST(OpenClBruteForce, AtDirectionsMatchesCube) {
  NullJobControl control;
  const CubeMap cube = SkyWithSun(16);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  const ReferenceLobe lobe{ReferenceKernel::kGgx, 0, 0.3};
  const CubeMap out = opencl::BruteForceCube(device, lobe, 8, control);
  const std::vector<glm::dvec3> dirs = CubeDirections(8);
  const auto at = opencl::BruteForceAt(device, lobe, dirs);
  // Same sums in a different lane assignment: equal to float rounding of the division.
  for (std::size_t t = 0; t < dirs.size(); ++t)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(at[t][c], out.texels[t * 3 + c], 1e-6 * at[t][c]);
}

// A Phong lobe far narrower than the texel spacing underflows every weight to 0 (in double as
// well): the output is the nearest source texel, as in the reference, never 0/0.
TEST(OpenClBruteForce, EmptyKernelFallsBackToNearestTexel) {
  NullJobControl control;
  // Source 9, output 5: output texel centres sit between source centres (never half-way, so the
  // nearest texel is unique), except the face centres, which coincide (weight 1 there).
  CubeMap cube(9);
  for (std::size_t k = 0; k < cube.texels.size(); ++k)
    cube.texels[k] = static_cast<float>(k % 97) * 0.25f;
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  const ReferenceLobe lobe{ReferenceKernel::kPhong, 1e9, 0};
  opencl::FilterStats stats;
  const CubeMap out = opencl::BruteForceCube(device, lobe, 5, control, &stats);
  EXPECT_EQ(stats.fallbacks, 6u * 25u - 6u);
  const std::vector<glm::dvec3> dirs = CubeDirections(5);
  for (std::size_t t = 0; t < dirs.size(); ++t) {
    const auto ref = ReferenceFilterAt(src, lobe, dirs[t]);
    for (int c = 0; c < 3; ++c) ASSERT_EQ(out.texels[t * 3 + c], static_cast<float>(ref[c])) << t;
  }
}

}  // namespace
}  // namespace probebake::engine
