// Progress inside a stage (pipeline/bake_stages.cpp StageControl, the OpenCL dispatch loop's
// Fraction()): a real bake with the default OpenCL profiles reports, within each stage of its
// irradiance and specular levels, fractions strictly between 0 and 1 that never decrease, and the
// stages in order.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/base/executor.h"
#include "engine/image/probe.h"
#include "engine/pipeline/bake.h"
#include "service/spec_convert.h"
#include "support/opencl_fixture.h"

namespace probebake::engine {
namespace {

struct Report {
  std::string name;
  int stage, stages;
  double fraction;
};

class RecordingControl final : public JobControl {
 public:
  void Progress(std::string_view name, int stage, int stages, double fraction) override {
    reports.push_back({std::string(name), stage, stages, fraction});
  }
  void Check() override {}
  std::vector<Report> reports;
};

// Each stage's gather runs over 6 size^2 / 16 tiles in dispatches that start at 64 tiles and grow
// at most fourfold (opencl/filters.cpp RunTiles), so a level of size 64 (1536 tiles) takes at
// least three dispatches whatever the device's speed: at least two fractions inside (0, 1) at
// 64 / 1536 and at most 320 / 1536 of the way.
TEST(BakeProgress, FractionGrowsInsideEachGatheredStage) {
  Probe probe;
  const int n = 64;
  probe.cube = CubeMap(n);
  for (std::size_t t = 0; t < probe.cube.TexelCount(); ++t)
    for (int c = 0; c < 3; ++c)
      probe.cube.texels[3 * t + c] = 0.25f + 0.5f * static_cast<float>((t * 7 + c) % 11) / 11;
  probe.layout = Layout::kCubeStack;
  probe.width = n;
  probe.height = 6 * n;
  probe.digest = "sha256:test";
  const Job job = service::ToEngineJob(service::ParseSpecJson(R"({
    "irradiance": {"size": 64},
    "specular": {"lobe": "ggx", "levels": [{"roughness": 0.0}, {"roughness": 0.3, "size": 64},
                                           {"roughness": 0.6, "size": 64}]}})"));
  RecordingControl control;
  EngineContext context{test_support::TestExecutor(), IdentityFor(&test_support::TestRuntime()),
                        &test_support::TestRuntime()};
  const BakeResult r = Bake(probe, job, context, control);
  ASSERT_EQ(r.job.irradiance->profile, Profile::kHierarchical);
  ASSERT_EQ(r.job.specular->profile, Profile::kHierarchical);

  ASSERT_FALSE(control.reports.empty());
  int stage = 0;
  double last = 0.0;
  std::vector<int> inside(5, 0);  // per stage: fractions strictly inside (0, 1)
  for (const Report& p : control.reports) {
    EXPECT_EQ(p.stages, 4);
    ASSERT_GE(p.stage, stage) << "stages go forward";
    if (p.stage != stage) {
      EXPECT_EQ(p.fraction, 0.0) << "a stage starts at 0";
      stage = p.stage;
      last = 0.0;
    }
    EXPECT_GE(p.fraction, last) << p.name << " stage " << p.stage;
    EXPECT_LE(p.fraction, 1.0);
    last = p.fraction;
    if (p.fraction > 0.0 && p.fraction < 1.0) ++inside[p.stage];
  }
  EXPECT_EQ(stage, 4);
  EXPECT_GE(inside[1], 2) << "irradiance";
  EXPECT_EQ(inside[2], 0) << "the mirror level is the source itself: nothing to gather";
  EXPECT_GE(inside[3], 2) << "specular level 1";
  EXPECT_GE(inside[4], 2) << "specular level 2";
}

}  // namespace
}  // namespace probebake::engine
