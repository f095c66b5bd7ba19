// The scene planner (engine/planner/plan.h): lobe distances against closed forms, level merging and
// counts, the size rule against the float64 reference on a real probe, range coverage, the
// memory budget, spec errors, the cache key, and a scene bake end to end.
#include "engine/planner/plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <set>

#include "engine/base/errors.h"
#include "engine/base/executor.h"
#include "engine/filters/reference.h"
#include "engine/image/image.h"
#include "engine/image/probe.h"
#include "engine/math/lod.h"
#include "engine/pipeline/bake.h"
#include "engine/pipeline/plan_bake.h"
#include "service/spec_convert.h"
#include "support/test_files.h"

namespace probebake {
namespace {

using engine::Lobe;
using engine::LobeForValue;
using engine::PlanLobe;
using engine::SceneJob;
using engine::SceneMaterial;

SceneMaterial Material(const std::string& name, Lobe lobe, std::vector<double> values) {
  SceneMaterial m;
  m.name = name;
  m.lobe = lobe;
  m.values = std::move(values);
  return m;
}

SceneJob Scene(std::vector<SceneMaterial> materials, double budget) {
  SceneJob s;
  s.materials = std::move(materials);
  s.error_budget = budget;
  s.diffuse = engine::SceneDiffuse::kNone;
  return s;
}

engine::ScenePlan Plan(const SceneJob& s, int face = 256) {
  return engine::PlanScene(s, face, engine::PixelType::kFloat, false);
}

// The quadrature of LobeInner against the closed form of the Phong inner product (lod.h):
// <K_p, K_q> = (p + 1)(q + 1) / (2 pi (p + q + 1)). The 16-point panels resolve these smooth
// integrands to ~1e-12 relative; 1e-9 leaves room for the narrowest lobe (p = 1e5).
TEST(PlanLobes, PhongInnerMatchesClosedForm) {
  for (double p : {0.0, 1.0, 10.0, 300.0, 1e5}) {
    for (double q : {1.0, 64.0, 4096.0}) {
      const double got =
          engine::LobeInner({PlanLobe::Kind::kPhong, p, 0}, {PlanLobe::Kind::kPhong, q, 0});
      const double want = engine::PhongLobeInner(p, q);
      EXPECT_NEAR(got / want, 1.0, 1e-9) << p << " " << q;
    }
  }
}

// Small-difference limit of the Phong distance: with q = p (1 + delta), d^2 = delta^2 / (2 + delta)
// for large p (from the closed form), so d ~ delta / sqrt(2). And a GGX lobe is its own zero.
TEST(PlanLobes, DistanceLimits) {
  const double p = 1000.0, delta = 0.01;
  const double d = engine::LobeDistance({PlanLobe::Kind::kPhong, p, 0},
                                        {PlanLobe::Kind::kPhong, p * (1 + delta), 0});
  EXPECT_NEAR(d, delta / std::sqrt(2.0 + delta), 2e-5);
  EXPECT_LT(engine::LobeDistance(LobeForValue(Lobe::kGgx, 0.3), LobeForValue(Lobe::kGgx, 0.3)),
            1e-6);
  // Blend at t = 0 and t = 1 is the distance to the node itself.
  const PlanLobe x = LobeForValue(Lobe::kGgx, 0.35), a = LobeForValue(Lobe::kGgx, 0.3),
                 b = LobeForValue(Lobe::kGgx, 0.4);
  EXPECT_NEAR(engine::BlendDistance(x, a, b, 0.0), engine::LobeDistance(x, a), 1e-7);
  EXPECT_NEAR(engine::BlendDistance(x, a, b, 1.0), engine::LobeDistance(x, b), 1e-7);
}

// The example scene of the spec: two ggx values, a mirror, two blinn values: exactly
// mirror + 2 ggx + 2 blinn levels, plus the range's chain, and no level beyond them.
TEST(PlanScene, MaterialsGetExactlyTheLevelsTheyNeed) {
  SceneJob s =
      Scene({Material("Floor", Lobe::kGgx, {0.5, 0.7}), Material("Chrome", Lobe::kGgx, {0.0}),
             Material("Legacy", Lobe::kBlinn, {64, 2048})},
            0.01);
  engine::ScenePlan plan = Plan(s);
  ASSERT_EQ(plan.levels.size(), 5u);
  EXPECT_TRUE(plan.levels[0].mirror);
  EXPECT_EQ(plan.levels[0].size, 256);
  EXPECT_DOUBLE_EQ(plan.levels[1].value, 0.5);
  EXPECT_DOUBLE_EQ(plan.levels[2].value, 0.7);
  EXPECT_EQ(plan.levels[3].family, Lobe::kBlinn);
  EXPECT_DOUBLE_EQ(plan.levels[3].value, 2048);  // ascending lobe width: sharpest first
  EXPECT_DOUBLE_EQ(plan.levels[4].value, 64);
  ASSERT_EQ(plan.luts.size(), 2u);  // DFG for ggx, ambient BRDF for blinn
  EXPECT_EQ(plan.materials[1].mirror_level, 0);

  // No mirror without a material that needs it; no blinn LUT without a blinn material.
  s.materials.erase(s.materials.begin() + 1, s.materials.end());
  plan = Plan(s);
  ASSERT_EQ(plan.levels.size(), 2u);
  EXPECT_FALSE(plan.levels[0].mirror);
  ASSERT_EQ(plan.luts.size(), 1u);
  EXPECT_EQ(plan.luts[0].model, "ggx_dfg");

  // A second material at the same roughness, and one within the budget, share the level; one
  // just outside it does not.
  const double close = 0.5 * (1 + 1e-4), far = 0.52;
  ASSERT_LE(engine::LobeDistance(LobeForValue(Lobe::kGgx, 0.5), LobeForValue(Lobe::kGgx, close)),
            0.01);
  ASSERT_GT(engine::LobeDistance(LobeForValue(Lobe::kGgx, 0.5), LobeForValue(Lobe::kGgx, far)),
            0.01);
  s = Scene({Material("A", Lobe::kGgx, {0.5}), Material("B", Lobe::kGgx, {0.5, close})}, 0.01);
  EXPECT_EQ(Plan(s).levels.size(), 1u);
  s.materials.push_back(Material("C", Lobe::kGgx, {far}));
  EXPECT_EQ(Plan(s).levels.size(), 2u);
}

// A material whose lobe needs no more than 32 texels gets no larger level, on a 256 probe.
TEST(PlanScene, WideLobeGetsNo256Level) {
  const SceneJob s = Scene({Material("Rough", Lobe::kGgx, {0.7})}, 0.01);
  const engine::ScenePlan plan = Plan(s, 256);
  ASSERT_EQ(plan.levels.size(), 1u);
  EXPECT_LE(plan.levels[0].size, 32);
  EXPECT_LE(engine::PlannedSize(LobeForValue(Lobe::kGgx, 0.7), 0.01, 256), 32);
}

// Every roughness of a range is within the budget of what the runtime samples: the level itself
// or the blend of the two chain levels around it (checked here at 400 points, independently of
// the planner's own checks), and the chain's ends are the range's ends.
TEST(PlanScene, RangeIsCoveredWithinBudget) {
  SceneMaterial m;
  m.name = "Brushed";
  m.lobe = Lobe::kGgx;
  m.range_min = 0.1;
  m.range_max = 0.4;
  for (double budget : {0.03, 0.01}) {
    const engine::ScenePlan plan = Plan(Scene({m}, budget));
    const auto& r = *plan.materials[0].range;
    ASSERT_GE(r.levels.size(), 2u);
    EXPECT_DOUBLE_EQ(plan.levels[r.levels.front()].value, 0.1);
    EXPECT_NEAR(plan.levels[r.levels.back()].value, 0.4, 1e-12);
    for (int k = 0; k <= 400; ++k) {
      const double x = 0.1 * std::pow(4.0, k / 400.0);
      std::size_t i = 0;
      while (i + 2 < r.levels.size() && plan.levels[r.levels[i + 1]].value < x) ++i;
      const double a = plan.levels[r.levels[i]].value, b = plan.levels[r.levels[i + 1]].value;
      const double t = std::log(x / a) / std::log(b / a);
      const double d = engine::BlendDistance(
          LobeForValue(Lobe::kGgx, x), LobeForValue(Lobe::kGgx, a), LobeForValue(Lobe::kGgx, b), t);
      EXPECT_LE(d, budget) << "roughness " << x << " budget " << budget;
    }
    EXPECT_LE(r.max_distance, budget);
  }
  // A tighter budget needs more levels on the same range.
  EXPECT_GT(Plan(Scene({m}, 0.01)).levels.size(), Plan(Scene({m}, 0.03)).levels.size());
}

// Relative RMS over random directions of a level baked at `size` (float64 reference at texel
// centres, then the seamless bilinear lookup) against the reference evaluated at each direction.
double MeasuredLevelError(const engine::SourceTexels& src, const engine::ReferenceLobe& lobe,
                          int size, engine::Executor& executor) {
  engine::NullJobControl control;
  const engine::CubeMap level =
      engine::ReferenceFilterCube(src, lobe, size, executor, control, "t", 1, 1);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  double e2 = 0, r2 = 0;
  for (int k = 0; k < 1500; ++k) {
    glm::dvec3 d(g(rng), g(rng), g(rng));
    d /= std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    const auto ref = engine::ReferenceFilterAt(src, lobe, d);
    const auto got = engine::SampleCubeSeamless(level, d);
    for (int c = 0; c < 3; ++c) {
      e2 += (got[c] - ref[c]) * (got[c] - ref[c]);
      r2 += ref[c] * ref[c];
    }
  }
  return std::sqrt(e2 / r2);
}

// The size rule against the float64 reference on a real probe (studio, resampled to face 64):
// at each budget the planned size's measured error is within it, and a tighter budget gives a
// larger size and a smaller measured error. The rule is derived for a point light at a face
// centre (plan.h), the worst case for interpolation; a real probe should measure below it.
TEST(PlanScene, PlannedSizesMeetTheBudgetAgainstTheReference) {
  engine::InputOptions in;
  in.layout = engine::Layout::kLatLong;
  in.face_size = 64;
  const std::string path = std::string(PROBEBAKE_TEST_DATA) + "/studio.exr";
  const auto bytes = testing::ReadBytes(path);
  const engine::Probe probe = engine::LoadProbe(bytes, in, {}, path);
  const engine::SourceTexels src = engine::MakeSourceTexels(probe.cube);
  engine::Executor executor(0);
  for (double roughness : {0.5, 0.7}) {
    const engine::PlanLobe pl = LobeForValue(Lobe::kGgx, roughness);
    const engine::ReferenceLobe lobe{engine::ReferenceKernel::kGgx, 0.0, roughness * roughness};
    int last_size = 0;
    double last_error = 1.0;
    for (double budget : {0.04, 0.01, 0.0025}) {
      bool capped = false;
      const int size = engine::PlannedSize(pl, budget, 64, &capped);
      ASSERT_FALSE(capped) << roughness << " " << budget;
      const double measured = MeasuredLevelError(src, lobe, size, executor);
      const double predicted = engine::PredictedLevelError(pl, size);
      EXPECT_LE(measured, budget) << "roughness " << roughness << " budget " << budget << " size "
                                  << size << " predicted " << predicted;
      EXPECT_GT(size, last_size) << roughness << " " << budget;
      EXPECT_LT(measured, last_error) << roughness << " " << budget;
      last_size = size;
      last_error = measured;
      std::printf("roughness %.2f budget %.4f: size %d, predicted %.3g, measured %.3g\n", roughness,
                  budget, size, predicted, measured);
    }
  }
}

TEST(PlanScene, MemoryBudgetSaysWhatFits) {
  SceneJob s = Scene({Material("Floor", Lobe::kGgx, {0.2, 0.5})}, 0.002);
  const std::int64_t need = Plan(s).bytes;
  s.memory_budget_bytes = need / 3;
  try {
    Plan(s);
    FAIL() << "expected an error";
  } catch (const engine::EngineError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("scene.memory_budget_bytes: ", 0), 0u) << m;
    EXPECT_NE(m.find("fits with error_budget >="), std::string::npos) << m;
  }
  s.memory_budget_bytes = need;
  EXPECT_EQ(Plan(s).bytes, need);
  s.materials.push_back(Material("Chrome", Lobe::kGgx, {0.0}));
  s.memory_budget_bytes = 1000;  // the mirror level alone is 6 * 256^2 * 12 bytes
  try {
    Plan(s);
    FAIL() << "expected an error";
  } catch (const engine::EngineError& e) {
    EXPECT_NE(std::string(e.what()).find("nothing fits"), std::string::npos) << e.what();
  }
}

std::string SpecError(const std::string& json) {
  try {
    service::ToEngineJob(service::ParseSpecJson(json));
  } catch (const engine::EngineError& e) {
    return e.what();
  }
  return "";
}

TEST(PlanSpec, ErrorsNameTheField) {
  const auto starts = [](const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; };
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx",
      "roughness": [0.5]}]}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0}]}})"),
                     "scene: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx",
      "roughness": [1.5]}]}})"),
                     "scene.materials[0].roughness[0]: 1.5 is outside [0, 1]"));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "blinn",
      "roughness": [0.5]}]}})"),
                     "scene.materials[0].roughness: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "cook"}]}})"),
                     "scene.materials[0].lobe: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx",
      "roughness_range": {"min": 0.5, "max": 0.2}}]}})"),
                     "scene.materials[0].roughness_range: "));
  EXPECT_TRUE(
      starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.1]},
      {"name": "A", "lobe": "ggx", "roughness": [0.2]}]}})"),
             "scene.materials[1].name: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx"}]}})"),
                     "scene.materials[0]: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": []}})"), "scene.materials: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx",
      "roughness": [0.1]}], "error_budget": 0}})"),
                     "scene.error_budget: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx",
      "roughness": [0.1]}], "diffuse": "lambert"}})"),
                     "scene.diffuse: "));
  EXPECT_TRUE(starts(SpecError(R"({"scene": {"materials": [{"name": "A", "lobe": "ggx",
      "roughness": [0.1]}], "diffuse": "none", "sh_order": 3}})"),
                     "scene.sh_order: "));
  // The common form parses.
  EXPECT_EQ(SpecError(R"({"scene": {"materials": [
      {"name": "Floor", "lobe": "ggx", "roughness": [0.5, 0.7]},
      {"name": "Brushed", "lobe": "ggx", "roughness_range": {"min": 0.1, "max": 0.4}},
      {"name": "Chrome", "lobe": "ggx", "roughness": [0.0]},
      {"name": "Legacy", "lobe": "blinn", "shininess": [64, 2048]}],
      "diffuse": "sh", "sh_order": 3, "seamless": true, "error_budget": 0.01,
      "memory_budget_bytes": 4194304}})"),
            "");
}

// Every scene field that changes what is baked or the manifest changes the key.
TEST(PlanSpec, SceneIsInTheCacheKey) {
  const auto key = [](const std::string& scene) {
    const engine::Job job =
        service::ToEngineJob(service::ParseSpecJson("{\"scene\": " + scene + "}"));
    return engine::CanonicalKeyText(job, "sha256:00", {});
  };
  const std::string base =
      key(R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5]}]})");
  for (
      const std::string s : {
          R"({"materials": [{"name": "B", "lobe": "ggx", "roughness": [0.5]}]})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.51]}]})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5], "mirror": true}]})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness_range": {"min": 0.5, "max": 0.6}}]})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5]}], "error_budget": 0.02})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5]}], "seamless": false})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5]}], "diffuse": "none"})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5]}], "sh_order": 2})",
          R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5]}], "memory_budget_bytes": 99999999})",
      }) {
    EXPECT_NE(key(s), base) << s;
  }
  EXPECT_EQ(
      key(R"({"materials": [{"name": "A", "lobe": "ggx", "roughness": [0.5]}], "seamless": true})"),
      base);
}

// A scene bake end to end (in-process command, CPU reference, face 32): the manifest maps every
// material, the files it names exist, the LUTs are there for the models in use only.
TEST(PlanBake, SceneBakeWritesLevelsMappingAndLuts) {
  testing::ScratchDir dir("plan_bake");
  const std::string spec = R"({"input": {"face_size": 32}, "scene": {"materials": [
      {"name": "Floor", "lobe": "ggx", "roughness": [0.5, 0.7]},
      {"name": "Chrome", "lobe": "ggx", "roughness": [0.0]}],
      "diffuse": "irradiance", "error_budget": 0.02, "profile": "reference"}})";
  ASSERT_EQ(testing::RunBakeInProcess(std::string(PROBEBAKE_TEST_DATA) + "/sunset.exr", spec,
                                      dir.File("out")),
            0);
  const nlohmann::json m = testing::ReadJson(dir.File("out/manifest.json"));
  ASSERT_TRUE(m.contains("scene"));
  ASSERT_EQ(m["specular"]["levels"].size(), 3u);
  EXPECT_EQ(m["specular"]["levels"][0]["kernel"]["type"], "mirror");
  EXPECT_EQ(m["specular"]["levels"][0]["size"], 32);
  EXPECT_EQ(m["scene"]["materials"]["Chrome"]["mirror_level"], 0);
  EXPECT_EQ(m["scene"]["materials"]["Floor"]["values"][1]["level"], 2);
  EXPECT_TRUE(m.contains("irradiance"));
  EXPECT_FALSE(m.contains("sh"));
  ASSERT_EQ(m["luts"].size(), 1u);
  EXPECT_EQ(m["luts"][0]["model"], "ggx_dfg");
  for (const auto& l : m["specular"]["levels"])
    EXPECT_TRUE(std::filesystem::exists(dir.File("out/" + l["file"].get<std::string>())));
  EXPECT_TRUE(std::filesystem::exists(dir.File("out/lut_ggx_dfg.exr")));
  EXPECT_TRUE(std::filesystem::exists(dir.File("out/lut_ggx_dfg.h")));
  EXPECT_EQ(m["specular"]["levels"].size(), m["scene"]["levels"].size());
}

// The seamless lookup returns texel values at texel centres and interpolates a smooth function
// across face edges (a linear function of direction, sampled at a face edge, is off only by the
// curvature of the cube over one texel).
TEST(PlanLookup, SeamlessBilinear) {
  const int s = 8;
  engine::CubeMap cube(s);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i) {
        const glm::dvec3 d = engine::TexelDirection(f, i, j, s);
        float* t = cube.Texel(f, i, j);
        t[0] = static_cast<float>(2.0 + d.x);
        t[1] = static_cast<float>(2.0 + d.y);
        t[2] = static_cast<float>(2.0 + d.z);
      }
  const auto c = engine::SampleCubeSeamless(cube, engine::TexelDirection(2, 3, 5, s));
  EXPECT_NEAR(c[0], cube.Texel(2, 3, 5)[0], 1e-6);
  // On the edge between +X and +Z, halfway along it.
  glm::dvec3 d(1.0, 0.1, 1.0);
  d /= std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  const auto e = engine::SampleCubeSeamless(cube, d);
  EXPECT_NEAR(e[0], 2.0 + d.x, 0.02);
  EXPECT_NEAR(e[2], 2.0 + d.z, 0.02);
}

// Report (disabled: run by hand): the measured error of every level of a finished scene bake
// against the float64 reference of its own lobe, with the lookup a seamless runtime does.
//   PROBEBAKE_REPORT_BAKE=<output folder of `probebaked bake PROBE --spec SCENE`>
//   PROBEBAKE_REPORT_PROBE=<PROBE>
//   probebake_unit_tests --gtest_also_run_disabled_tests --gtest_filter='PlanReport.*'
// The source is the probe resampled exactly as the bake did (the manifest's face size, default
// sanitising). Mirror levels are the source itself and are left out.
TEST(PlanReport, DISABLED_SceneLevelsAgainstTheReference) {
  const char* bake_dir = std::getenv("PROBEBAKE_REPORT_BAKE");
  const char* probe_path = std::getenv("PROBEBAKE_REPORT_PROBE");
  if (bake_dir == nullptr || probe_path == nullptr) {
    GTEST_SKIP() << "set PROBEBAKE_REPORT_BAKE and PROBEBAKE_REPORT_PROBE";
  }
  std::ifstream in(std::string(bake_dir) + "/manifest.json");
  ASSERT_TRUE(in.good()) << bake_dir;
  const nlohmann::json m = nlohmann::json::parse(in);
  engine::InputOptions options;
  options.face_size = m.at("probe").at("face_size").get<int>();
  const engine::Probe probe =
      engine::LoadProbe(testing::ReadBytes(probe_path), options, {}, probe_path);
  const engine::SourceTexels src = engine::MakeSourceTexels(probe.cube);
  const double budget = m.at("scene").value("error_budget", 0.0);
  for (const nlohmann::json& level : m.at("specular").at("levels")) {
    const nlohmann::json& k = level.at("kernel");
    if (k.at("type") != "ggx") continue;
    const std::string file = std::string(bake_dir) + "/" + level.at("file").get<std::string>();
    engine::InputOptions stack;
    stack.layout = engine::Layout::kCubeStack;
    const engine::Probe baked = engine::LoadProbe(testing::ReadBytes(file), stack, {}, file);
    const engine::ReferenceLobe lobe{engine::ReferenceKernel::kGgx, 0.0, k.at("alpha").get<double>()};
    std::mt19937_64 rng(11);
    std::normal_distribution<double> g;
    double e2 = 0, r2 = 0;
    for (int i = 0; i < 1500; ++i) {
      glm::dvec3 d(g(rng), g(rng), g(rng));
      d /= std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
      const auto ref = engine::ReferenceFilterAt(src, lobe, d);
      const auto got = engine::SampleCubeSeamless(baked.cube, d);
      for (int c = 0; c < 3; ++c) {
        e2 += (got[c] - ref[c]) * (got[c] - ref[c]);
        r2 += ref[c] * ref[c];
      }
    }
    const double error = std::sqrt(e2 / r2);
    std::printf("%s: roughness %.4f, face %d, relative RMS %.3g (budget %.3g)\n",
                level.at("file").get<std::string>().c_str(), k.at("roughness").get<double>(),
                level.at("size").get<int>(), error, budget);
  }
}

// A scene bake's stage count, as the daemon's `started` event and `validate` report it
// (BakeStageCount, before anything is baked), is the `stage_count` of every progress event, and
// the stages run are 1..count, each once.
TEST(PlanBake, StageCountIsTheStagesRun) {
  class Recorder final : public engine::JobControl {
   public:
    void Progress(std::string_view, int stage, int stages, double) override {
      if (stage != last_) stages_run.push_back(stage);
      last_ = stage;
      counts.insert(stages);
    }
    void Check() override {}
    std::vector<int> stages_run;
    std::set<int> counts;

   private:
    int last_ = 0;
  };
  constexpr int kFace = 16;
  engine::Probe probe;
  probe.cube = engine::CubeMap(kFace);
  for (std::size_t i = 0; i < probe.cube.texels.size(); ++i)
    probe.cube.texels[i] = 1.0f + 0.25f * static_cast<float>(i % 7);
  probe.layout = engine::Layout::kCubeStack;
  probe.width = kFace;
  probe.height = 6 * kFace;
  probe.digest = "sha256:stages";
  const engine::Job job = service::ToEngineJob(service::ParseSpecJson(R"({"scene": {
      "materials": [{"name": "Floor", "lobe": "ggx", "roughness": [0.4, 0.9]},
                    {"name": "Chrome", "lobe": "ggx", "roughness": [0.0]}],
      "diffuse": "irradiance", "error_budget": 0.05, "profile": "reference"}})"));
  EXPECT_EQ(engine::StageCount(job), 0);  // a scene's stages follow from its plan
  const int count = engine::BakeStageCount(job, kFace, /*opencl=*/false);
  ASSERT_GT(count, 1);
  engine::Executor executor(2);
  engine::EngineContext context{executor, engine::EngineIdentity{}};
  Recorder recorder;
  (void)engine::Bake(probe, job, context, recorder);
  EXPECT_EQ(recorder.counts, std::set<int>{count});
  std::vector<int> expected(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) expected[static_cast<std::size_t>(i)] = i + 1;
  EXPECT_EQ(recorder.stages_run, expected);
}

}  // namespace
}  // namespace probebake
