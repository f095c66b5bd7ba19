// The OpenCL runtime: device selection, identity, programs built once, loud errors, kernel
// source embedding, and that -cl-denorms-are-zero does not change the filters' results.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/base/executor.h"
#include "engine/cubemap/cubemap.h"
#include "engine/opencl/cl_error.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/kernel_sources.h"
#include "engine/opencl/runtime.h"
#include "engine/pipeline/bake.h"

namespace probebake::engine::opencl {
namespace {

RuntimeConfig TestConfig() {
  RuntimeConfig c;
  c.cache_dir = std::string(PROBEBAKE_BUILD_DIR) + "/pocl-kcache";
  return c;
}

Runtime& TestRuntime() {
  static Runtime runtime(TestConfig());
  return runtime;
}

TEST(OpenClRuntime, ReportsDeviceAndIdentity) {
  Runtime& rt = TestRuntime();
  EXPECT_FALSE(rt.device_name().empty());
  EXPECT_FALSE(rt.driver_version().empty());
  EXPECT_FALSE(rt.platform_name().empty());
  const EngineIdentity id = IdentityFor(&rt);
  EXPECT_EQ(id.device, rt.device_name());
  EXPECT_EQ(id.driver, rt.driver_version());
  EXPECT_EQ(id.build_options, rt.build_options());
  EXPECT_EQ(id.kernel_digest, std::string(EmbeddedKernelSetDigest()));
  EXPECT_EQ(IdentityFor(nullptr).device, "");
}

TEST(OpenClRuntime, NoFastMathInBuildOptions) {
  const std::string& o = TestRuntime().build_options();
  EXPECT_EQ(o.find("fast-relaxed"), std::string::npos);
  EXPECT_EQ(o.find("finite-math"), std::string::npos);
  EXPECT_EQ(o.find("unsafe-math"), std::string::npos);
  EXPECT_EQ(o.find("mad-enable"), std::string::npos);
}

TEST(OpenClRuntime, ProgramsAreBuiltOnceAndKept) {
  Runtime& rt = TestRuntime();
  const cl_program a = rt.ProgramFor("sh_project");
  const cl_program b = rt.ProgramFor("sh_project");
  EXPECT_EQ(a, b);
  int builds = 0;
  for (const BuildRecord& r : rt.build_records()) builds += r.kernel == "sh_project";
  EXPECT_EQ(builds, 1);
  Kernel k1 = rt.NewKernel("sh_project"), k2 = rt.NewKernel("sh_project");
  EXPECT_NE(k1.get(), k2.get());  // one kernel object per caller
}

TEST(OpenClRuntime, EveryEmbeddedKernelBuilds) {
  Runtime& rt = TestRuntime();
  const auto records = rt.BuildAll();
  int cl_files = 0;
  for (const KernelSource& k : EmbeddedKernelSources()) cl_files += k.name.ends_with(".cl");
  EXPECT_EQ(static_cast<int>(records.size()), cl_files);
  EXPECT_GE(cl_files, 4);
}

TEST(OpenClRuntime, IncludesAreResolvedFromEmbeddedHeaders) {
  const std::string text = ResolveKernelSource("ggx_gather.cl");
  EXPECT_EQ(text.find("#include \""), std::string::npos);
  EXPECT_NE(text.find("pb_neumaier16"), std::string::npos);
  EXPECT_THROW(ResolveKernelSource("no_such_kernel.cl"), EngineError);
}

TEST(OpenClRuntime, BuildFailureNamesCodeKernelOptionsAndLog) {
  Runtime& rt = TestRuntime();
  try {
    rt.BuildSource("broken_kernel",
                   "kernel void broken_kernel(global float* x) { x[0] = undefined_thing; }");
    FAIL() << "the build should fail";
  } catch (const ClError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kDevice);
    EXPECT_EQ(e.cl_code(), CL_BUILD_PROGRAM_FAILURE);
    const std::string m = e.what();
    EXPECT_NE(m.find("CL_BUILD_PROGRAM_FAILURE"), std::string::npos) << m;
    EXPECT_NE(m.find("broken_kernel"), std::string::npos) << m;
    EXPECT_NE(m.find(rt.build_options()), std::string::npos) << m;
    EXPECT_NE(m.find("undefined_thing"), std::string::npos) << "build log missing: " << m;
  }
}

TEST(OpenClRuntime, UnknownDeviceIsNamedWithWhatExists) {
  RuntimeConfig c = TestConfig();
  c.device = "no-such-device-anywhere";
  try {
    Runtime rt(c);
    FAIL() << "device selection should fail";
  } catch (const ClError& e) {
    EXPECT_EQ(e.cl_code(), CL_DEVICE_NOT_FOUND);
    const std::string m = e.what();
    EXPECT_NE(m.find("no-such-device-anywhere"), std::string::npos) << m;
    EXPECT_NE(m.find(TestRuntime().device_name()), std::string::npos) << m;
  }
}

TEST(OpenClRuntime, CodeNames) {
  EXPECT_EQ(ClCodeName(CL_OUT_OF_RESOURCES), "CL_OUT_OF_RESOURCES");
  EXPECT_EQ(ClCodeName(CL_INVALID_KERNEL_ARGS), "CL_INVALID_KERNEL_ARGS");
  EXPECT_EQ(ClCodeName(-12345), "CL_UNKNOWN_ERROR");
}

// -cl-denorms-are-zero (on by default, ~2x in PoCL) must not change results: the filters'
// intermediate values are far from the denormal range (weights >= Omega * cos * 0.25, radiance
// terms >= 0 after lref), so flushing can only drop terms below 1e-38 absolute.
TEST(OpenClRuntime, DenormsAreZeroDoesNotChangeResults) {
  RuntimeConfig c = TestConfig();
  c.denorms_are_zero = false;
  Runtime ieee(c);
  ASSERT_EQ(TestRuntime().build_options().find("-cl-denorms-are-zero") == std::string::npos, false);
  Executor executor(2);
  NullJobControl control;
  CubeMap cube(32);
  for (std::size_t k = 0; k < cube.texels.size(); ++k) {
    cube.texels[k] = 0.1f + static_cast<float>((k * 2654435761u) % 1000) * 0.01f;
  }
  cube.Texel(kPosZ, 3, 4)[0] = 1e5f;
  cube.Texel(kNegY, 7, 9)[2] = 1e-40f;  // a denormal input
  DeviceSource a(TestRuntime(), cube, executor), b(ieee, cube, executor);
  const auto same = [](const CubeMap& x, const CubeMap& y) {
    double worst = 0;
    for (std::size_t k = 0; k < x.texels.size(); ++k) {
      worst = std::max(worst, std::abs(double(x.texels[k]) - y.texels[k]) /
                                  std::max(1e-30, std::abs(double(y.texels[k]))));
    }
    return worst;
  };
  EXPECT_LE(same(GgxGather(a, 0.04, 16, GgxPlanOptions{}, control),
                 GgxGather(b, 0.04, 16, GgxPlanOptions{}, control)),
            1e-6);
  EXPECT_LE(same(IrradianceGather(a, 8, IrradiancePlanOptions{}, control),
                 IrradianceGather(b, 8, IrradiancePlanOptions{}, control)),
            1e-6);
  const ReferenceLobe lobe{ReferenceKernel::kGgx, 0, 0.3};
  EXPECT_LE(same(BruteForceCube(a, lobe, 8, control), BruteForceCube(b, lobe, 8, control)), 1e-6);
  const ShCoefficients sa = ShProject(a, 5), sb = ShProject(b, 5);
  for (std::size_t k = 0; k < sa.c.size(); ++k)
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(sa.c[k][ch], sb.c[k][ch], 1e-6 * std::abs(sb.c[0][ch]));
}

}  // namespace
}  // namespace probebake::engine::opencl
