// The OpenCL profiles through the bake pipeline: a spec without `profile` resolves to the fast
// defaults when there is a device (and to `reference` without one), every approximate output
// carries an error_estimate in the manifest, half output never holds Inf.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/pipeline/bake.h"
#include "engine/cubemap/cubemap.h"
#include "engine/base/errors.h"
#include "engine/base/executor.h"
#include "engine/opencl/runtime.h"
#include "engine/image/probe.h"
#include "support/opencl_fixture.h"
#include "service/spec_convert.h"
#include "support/test_files.h"

namespace probebake::engine {
namespace {

using test_support::TestRuntime;

Probe SmallProbe(int n, float value) {
  Probe p;
  p.cube = CubeMap(n);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c)
          p.cube.Texel(f, i, j)[c] =
              value * (1.0f + 0.25f * static_cast<float>((i + 2 * j + f + c) % 4));
  p.layout = Layout::kCubeStack;
  p.width = n;
  p.height = 6 * n;
  p.digest = "sha256:test";
  return p;
}

Job JobFromSpec(const std::string& json) {
  return service::ToEngineJob(service::ParseSpecJson(json));
}

constexpr const char* kSpec = R"({
  "irradiance": {"size": 8}, "sh": {"order": 3},
  "specular": {"lobe": "ggx", "levels": [{"roughness": 0.0}, {"roughness": 0.3, "size": 16},
                                         {"roughness": 1.0, "size": 2}]}})";

TEST(OpenClBake, DefaultsAreTheFastProfilesWithErrorEstimates) {
  Executor executor(2);
  NullJobControl control;
  EngineContext context{executor, IdentityFor(&TestRuntime()), &TestRuntime()};
  const BakeResult r = Bake(SmallProbe(32, 1.0f), JobFromSpec(kSpec), context, control);
  EXPECT_EQ(r.job.irradiance->profile, Profile::kHierarchical);
  EXPECT_EQ(r.job.specular->profile, Profile::kHierarchical);
  ASSERT_TRUE(r.irradiance_error);
  EXPECT_EQ(r.irradiance_error->samples, 32);
  EXPECT_LT(*r.irradiance_error->value, r.irradiance_error->bound);
  ASSERT_EQ(r.specular.size(), 3u);
  EXPECT_FALSE(r.specular[0].error_estimate);  // the mirror level is the source itself
  for (int i : {1, 2}) {
    ASSERT_TRUE(r.specular[i].error_estimate);
    EXPECT_LT(*r.specular[i].error_estimate->value, r.specular[i].error_estimate->bound);
  }
  ASSERT_TRUE(r.sh_error);

  testing::ScratchDir dir("opencl_bake_manifest");
  const nlohmann::json m = WriteBakeOutputs(r, dir.path());
  EXPECT_EQ(m["irradiance"]["profile"], "hierarchical");
  EXPECT_TRUE(m["irradiance"].contains("error_estimate"));
  EXPECT_EQ(m["irradiance"]["error_estimate"]["metric"], "relative_rms");
  EXPECT_TRUE(m["sh"].contains("error_estimate"));
  EXPECT_FALSE(m["specular"]["levels"][0].contains("error_estimate"));
  EXPECT_TRUE(m["specular"]["levels"][1]["error_estimate"].contains("value"));
  EXPECT_EQ(m["specular"]["levels"][1]["error_estimate"]["within_bound"], true);
  EXPECT_FALSE(m.contains("warnings"));

  // An estimate over its bound is marked and named in the manifest's warnings.
  BakeResult over = r;
  over.specular[2].error_estimate->value = 2.0 * over.specular[2].error_estimate->bound;
  testing::ScratchDir dir2("opencl_bake_manifest_over");
  const nlohmann::json w = WriteBakeOutputs(over, dir2.path());
  EXPECT_EQ(w["specular"]["levels"][2]["error_estimate"]["within_bound"], false);
  ASSERT_EQ(w["warnings"].size(), 1u);
  EXPECT_EQ(w["warnings"][0].get<std::string>().rfind("specular.levels[2]: measured error", 0), 0u)
      << w["warnings"][0];
}

TEST(OpenClBake, WithoutDeviceDefaultsAreReference) {
  Executor executor(2);
  NullJobControl control;
  EngineContext context{executor, EngineIdentity{}};
  const BakeResult r = Bake(SmallProbe(8, 1.0f), JobFromSpec(kSpec), context, control);
  EXPECT_EQ(r.job.irradiance->profile, Profile::kReference);
  EXPECT_EQ(r.job.specular->profile, Profile::kReference);
  EXPECT_FALSE(r.irradiance_error);
}

TEST(OpenClBake, ProfilesNeedingADeviceOrAnotherLobeAreRefused) {
  Executor executor(1);
  NullJobControl control;
  EngineContext cpu{executor, EngineIdentity{}};
  try {
    Bake(SmallProbe(4, 1.0f),
         JobFromSpec(R"({"irradiance": {"size": 2, "profile": "brute_force"}})"), cpu, control);
    FAIL();
  } catch (const EngineError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kDevice);
    EXPECT_NE(std::string(e.what()).find("irradiance.profile"), std::string::npos);
  }
  EngineContext gpu{executor, IdentityFor(&TestRuntime()), &TestRuntime()};
  try {
    Bake(
        SmallProbe(4, 1.0f),
        JobFromSpec(
            R"({"specular": {"lobe": "phong", "profile": "hierarchical", "levels": [{"exponent": 10}]}})"),
        gpu, control);
    FAIL();
  } catch (const EngineError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidSpec);
    EXPECT_NE(std::string(e.what()).find("specular.profile"), std::string::npos);
  }
  EXPECT_THROW(JobFromSpec(R"({"irradiance": {"profile": "magic"}})"), EngineError);
}

TEST(OpenClBake, BruteForceProfileRunsEveryLobe) {
  Executor executor(2);
  NullJobControl control;
  EngineContext context{executor, IdentityFor(&TestRuntime()), &TestRuntime()};
  const BakeResult r =
      Bake(SmallProbe(8, 1.0f), JobFromSpec(R"({"irradiance": {"size": 4, "profile": "brute_force"},
                      "specular": {"lobe": "blinn", "profile": "brute_force", "levels": [{"shininess": 40, "size": 4}]}})"),
           context, control);
  EXPECT_EQ(r.job.specular->profile, Profile::kBruteForce);
  ASSERT_TRUE(r.specular[0].error_estimate);
  EXPECT_FALSE(r.specular[0].error_estimate->value);  // a documented bound, not measured
  EXPECT_EQ(r.specular[0].error_estimate->bound, 1e-4);
}

// Radiance near the half maximum: outputs stay finite in a half EXR (clamped to 65504).
TEST(OpenClBake, HalfOutputNearHalfMaxHasNoInf) {
  Executor executor(2);
  NullJobControl control;
  EngineContext context{executor, IdentityFor(&TestRuntime()), &TestRuntime()};
  Probe probe = SmallProbe(16, 60000.0f);  // values 60000 .. 105000 (beyond half's range too)
  Job job = JobFromSpec(R"({"irradiance": {"size": 4}, "pixel": "half",
    "specular": {"lobe": "ggx", "levels": [{"roughness": 0.0}, {"roughness": 0.2, "size": 8}]}})");
  const BakeResult r = Bake(probe, std::move(job), context, control);
  testing::ScratchDir dir("opencl_bake_half");
  const nlohmann::json m = WriteBakeOutputs(r, dir.path());
  EXPECT_GT(m["half_clamped"].get<std::int64_t>(), 0);
  for (const std::string file : {"irradiance.exr", "specular_0.exr", "specular_1.exr"}) {
    const testing::RgbImage img = testing::ReadExr(dir.File(file));
    for (float v : img.rgb) ASSERT_TRUE(std::isfinite(v) && v <= 65504.0f) << file;
  }
}

// `probebaked bake` (the in-process command) with a spec without `profile`: the fast defaults,
// error estimates in the manifest.
TEST(OpenClBake, BakeCommandUsesTheDefaults) {
  TestRuntime();  // sets the test kernel cache for the process
  testing::ScratchDir dir("opencl_bake_command");
  const Probe probe = SmallProbe(16, 1.0f);
  testing::RgbImage stack{16, 96, probe.cube.texels};
  const std::string file = dir.File("probe.exr");
  testing::WriteExr(file, stack);
  ASSERT_EQ(testing::RunBakeInProcess(file, kSpec, dir.File("out"), /*opencl=*/true), 0);
  const nlohmann::json m = testing::ReadJson(dir.File("out/manifest.json"));
  EXPECT_EQ(m["irradiance"]["profile"], "hierarchical");
  EXPECT_EQ(m["specular"]["profile"], "hierarchical");
  EXPECT_TRUE(m["irradiance"]["error_estimate"].contains("value"));
  EXPECT_TRUE(m["specular"]["levels"][2]["error_estimate"].contains("value"));
  ASSERT_EQ(testing::RunBakeInProcess(file, kSpec, dir.File("cpu"), /*opencl=*/false), 0);
  EXPECT_EQ(testing::ReadJson(dir.File("cpu/manifest.json"))["specular"]["profile"], "reference");
}

// Constant radiance through the whole pipeline: every output is exactly the constant.
TEST(OpenClBake, ConstantProbeGivesConstantOutputs) {
  Executor executor(2);
  NullJobControl control;
  EngineContext context{executor, IdentityFor(&TestRuntime()), &TestRuntime()};
  Probe probe = SmallProbe(16, 1.0f);
  for (float& v : probe.cube.texels) v = 0.375f;
  const BakeResult r = Bake(probe, JobFromSpec(kSpec), context, control);
  for (float v : r.irradiance->texels) ASSERT_EQ(v, 0.375f);
  for (const auto& l : r.specular)
    for (float v : l.cube.texels) ASSERT_EQ(v, 0.375f);
}

}  // namespace
}  // namespace probebake::engine
