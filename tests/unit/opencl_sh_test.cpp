// SH projection on OpenCL (kernels/sh_project.cl) against the float64 reference.
//
// Bound, derived: each term Omega_j Y_lm(omega_j) L_j is formed in float32 with a relative error
// of a few ulp (the basis recurrences add ~1 ulp per band, so <= ~10 ulp at l = 7, 6e-7), and the
// compensated sums add no error growing with the number of terms; the coefficients therefore
// carry an error <= 1e-6 of sum_j |Omega_j Y_lm L_j| <= 1e-6 * L00 * max|Y| sqrt(4 pi)... which
// for the probes and the cases below stays under 1e-6 * max(L00, 1) per coefficient. For a
// constant environment the l = 1..3 coefficients must vanish to the same bound
// (docs/formulas.md 10.7).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/reference.h"
#include "engine/math/sh.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "support/opencl_fixture.h"

namespace probebake::engine {
namespace {

using test_support::TestRuntime;

using test_support::TestExecutor;

constexpr double kBound = 1e-6;

TEST(OpenClSh, MatchesReferenceAtEveryOrder) {
  const int n = 48;  // not a power of two: the last SH work-item is partly padding
  CubeMap cube(n);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d = TexelDirection(f, i, j, n);
        float* t = cube.Texel(f, i, j);
        t[0] = static_cast<float>(1.0 + d.x * d.y + 0.5 * d.z);
        t[1] = static_cast<float>(0.5 + std::max(0.0, d.y) * 2.0);
        t[2] = static_cast<float>(0.2 + 4.0 * std::pow(std::max(0.0, d.x), 20.0));
      }
  cube.Texel(kPosY, 3, 40)[0] = 2e4f;  // a hot texel
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  for (int order = 1; order <= kMaxShOrder; ++order) {
    const ShCoefficients a = opencl::ShProject(device, order);
    const ShCoefficients b = ReferenceShProject(src, order, TestExecutor());
    ASSERT_EQ(a.c.size(), b.c.size());
    const double scale = std::max(1.0, std::abs(b.c[0][0]));
    double worst = 0;
    for (std::size_t k = 0; k < a.c.size(); ++k)
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(a.c[k][c] - b.c[k][c]) / scale);
    if (order == kMaxShOrder)
      std::printf("opencl sh order %d: max |error| / L00 = %.2e\n", order, worst);
    EXPECT_LT(worst, kBound) << "order " << order;
  }
}

// A constant environment: L00 = c sqrt(4 pi) (the exact solid angles sum to 4 pi), and bands
// 1 to 3 vanish, because the texel directions and solid angles have the cube's octahedral
// symmetry, under which no l = 1, 2, 3 harmonic is invariant. From l = 4 on an invariant (cubic)
// harmonic exists and the discrete sum is the reference's small non-zero value.
TEST(OpenClSh, ConstantEnvironment) {
  CubeMap cube(32);
  for (float& v : cube.texels) v = 2.0f;
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  const ShCoefficients sh = opencl::ShProject(device, kMaxShOrder);
  const ShCoefficients ref =
      ReferenceShProject(MakeSourceTexels(cube), kMaxShOrder, TestExecutor());
  const double l00 = 2.0 * std::sqrt(4.0 * std::numbers::pi);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(sh.c[0][c], l00, kBound * l00);
  for (int l = 1; l < kMaxShOrder; ++l) {
    for (int m = -l; m <= l; ++m) {
      const std::size_t k = static_cast<std::size_t>(l * (l + 1) + m);
      for (int c = 0; c < 3; ++c) {
        if (l <= 3) {
          EXPECT_LE(std::abs(sh.c[k][c]), kBound * l00) << "l " << l << " m " << m;
        }
        EXPECT_NEAR(sh.c[k][c], ref.c[k][c], kBound * l00) << "l " << l << " m " << m;
      }
    }
  }
}

TEST(OpenClSh, OrderOutsideRangeIsRefused) {
  CubeMap cube(4);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor(), 0);
  EXPECT_THROW(opencl::ShProject(device, 0), EngineError);
  EXPECT_THROW(opencl::ShProject(device, kMaxShOrder + 1), EngineError);
}

}  // namespace
}  // namespace probebake::engine
