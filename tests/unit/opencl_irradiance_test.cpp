// The `hierarchical` irradiance profile (kernels/irradiance_gather.cl) against the float64
// reference.
//
// Bound 1e-3 relative RMS, derived: over every pyramid node wholly inside an output's hemisphere
// the moment sums r.G and r.M_c are the reference's own sums (exact up to float rounding, ~1e-6);
// only nodes straddling the horizon at the terminator level (face 64, or the source if smaller)
// are approximated. Such a node of angular size h carries kernel values |r.omega| <= h, and the
// clamp changes its sum by at most ~ Omega h / 8; about 2 pi / h of them line the horizon, so the
// weight they misplace is <= 2 pi / h * h^2 * h / 8 = pi h^2 / 4 against a total of pi, i.e.
// h^2 / 4 = 2.4e-4 at h = 2/64, times the radiance contrast across the horizon (< ~4 on real
// skies and on the cases below). The test asserts 1e-3.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <random>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/filters/reference.h"
#include "engine/image/probe.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "support/engine_cases.h"
#include "support/opencl_fixture.h"

namespace probebake::engine {
namespace {

using test_support::TestExecutor;
using test_support::TestRuntime;

double RelRms(const CubeMap& out, const SourceTexels& src) {
  const std::vector<glm::dvec3> dirs = CubeDirections(out.size);
  double e2 = 0, r2 = 0;
  for (std::size_t t = 0; t < dirs.size(); ++t) {
    const auto ref = ReferenceFilterAt(src, ReferenceLobe{ReferenceKernel::kCosine}, dirs[t]);
    for (int c = 0; c < 3; ++c) {
      e2 += (out.texels[t * 3 + c] - ref[c]) * (out.texels[t * 3 + c] - ref[c]);
      r2 += ref[c] * ref[c];
    }
  }
  return std::sqrt(e2 / r2);
}

constexpr double kBound = 1e-3;

TEST(OpenClIrradiance, ProbeWithinBound) {
  NullJobControl control;
  // The first probe of tests/data.
  const auto [name, cube] = test_support::BundledProbes(64).front();
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor());
  for (int size : {16, 8, 2, 1}) {
    const CubeMap out =
        opencl::IrradianceGather(device, size, opencl::IrradiancePlanOptions{}, control);
    const double e = RelRms(out, src);
    std::printf("hierarchical irradiance %s size %2d: relative RMS %.2e\n", name.c_str(), size, e);
    EXPECT_LT(e, kBound) << name << " size " << size;
  }
}

TEST(OpenClIrradiance, ConstantInputIsExact) {
  NullJobControl control;
  CubeMap cube(32);
  for (float& v : cube.texels) v = 3.25f;
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor());
  for (int size : {16, 5, 2, 1}) {
    const CubeMap out =
        opencl::IrradianceGather(device, size, opencl::IrradiancePlanOptions{}, control);
    for (float v : out.texels) ASSERT_EQ(v, 3.25f) << "size " << size;
  }
}

// A sun of 1e6 on the cube corner over a sky of 1 (one corner texel of each of the three faces)
// and a hot texel on an edge: outputs finite, >= 0, within the bound.
TEST(OpenClIrradiance, SunOnCornerAndHotEdgeTexel) {
  NullJobControl control;
  const int n = 32;
  CubeMap cube(n);
  for (float& v : cube.texels) v = 1.0f;
  for (float* t :
       {cube.Texel(kPosX, 0, 0), cube.Texel(kPosY, n - 1, n - 1), cube.Texel(kPosZ, n - 1, 0)})
    for (int c = 0; c < 3; ++c) t[c] = 1e6f;
  cube.Texel(kNegZ, n / 2, n - 1)[1] = 5e3f;
  const SourceTexels src = MakeSourceTexels(cube);
  opencl::DeviceSource device(TestRuntime(), cube, TestExecutor());
  for (int size : {8, 2}) {
    const CubeMap out =
        opencl::IrradianceGather(device, size, opencl::IrradiancePlanOptions{}, control);
    for (float v : out.texels) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f);
    EXPECT_LT(RelRms(out, src), kBound) << "size " << size;
  }
}

}  // namespace
}  // namespace probebake::engine
