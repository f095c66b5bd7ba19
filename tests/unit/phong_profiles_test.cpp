// The Phong family's wiring and its CPU profiles (engine/phong_bake.h): spec -> job (profiles,
// edge fix-ups, cutoff), the fitted Blinn -> Phong conversion in the pipeline, the mirror rule,
// the cache key, the manifest's specular.lod round trip, and the box / gaussian profiles against
// the float64 reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <string>

#include "engine/bake.h"
#include "engine/cubemap.h"
#include "engine/errors.h"
#include "engine/executor.h"
#include "engine/job.h"
#include "engine/lod.h"
#include "engine/phong_bake.h"
#include "engine/reference.h"
#include "engine/seams.h"
#include "engine/shininess.h"
#include "service/spec_convert.h"

namespace probebake::engine {
namespace {

Job JobFromSpec(const std::string& json) {
  return service::ToEngineJob(service::ParseSpecJson(json));
}

std::string SpecError(const std::string& json, bool opencl = true) {
  try {
    Job j = JobFromSpec(json);
    Resolve(j, 64, opencl);
  } catch (const EngineError& e) {
    return e.what();
  }
  return {};
}

TEST(PhongSpec, ProfilesAndFixupsAreSelectable) {
  for (const char* profile : {"phong", "bent_phong", "box", "gaussian", "reference"}) {
    for (const char* fixup : {"none", "blend", "blend2", "bent", "warp"}) {
      const std::string json = std::string(R"({"specular": {"lobe": "blinn", "profile": ")") +
                               profile + R"(", "edge_fixup": ")" + fixup +
                               R"(", "levels": [{"shininess": 100}]}})";
      Job j = JobFromSpec(json);
      EXPECT_EQ(ProfileName(j.specular->profile), profile);
      EXPECT_EQ(EdgeFixupName(j.specular->edge_fixup), fixup);
      const bool moves = std::string(fixup) == "bent" || std::string(fixup) == "warp";
      const bool fixed_dirs = std::string(profile) == "box" || std::string(profile) == "gaussian" ||
                              std::string(profile) == "bent_phong";
      const std::string err = SpecError(json);
      if (moves && fixed_dirs) {
        EXPECT_NE(err.find("specular.edge_fixup"), std::string::npos) << profile << " " << fixup;
      } else {
        EXPECT_EQ(err, "") << profile << " " << fixup;
      }
    }
  }
  // A Phong profile on the ggx lobe, a bad name, the cutoff range.
  EXPECT_NE(SpecError(R"({"specular": {"lobe": "ggx", "profile": "box", "levels": [{"roughness": 0.5}]}})")
                .find("specular.profile"),
            std::string::npos);
  EXPECT_NE(SpecError(R"({"specular": {"lobe": "phong", "edge_fixup": "stretch", "levels": [{"exponent": 5}]}})")
                .find("specular.edge_fixup"),
            std::string::npos);
  EXPECT_NE(SpecError(R"({"specular": {"lobe": "phong", "cutoff_epsilon": 0.5, "levels": [{"exponent": 5}]}})")
                .find("specular.cutoff_epsilon"),
            std::string::npos);
  EXPECT_NE(SpecError(R"({"irradiance": {"profile": "phong"}})").find("irradiance.profile"),
            std::string::npos);
  // phong runs on OpenCL: without a device it is a device error naming the field.
  EXPECT_NE(SpecError(R"({"specular": {"lobe": "phong", "profile": "phong", "levels": [{"exponent": 5}]}})",
                      false)
                .find("specular.profile"),
            std::string::npos);
}

TEST(PhongSpec, DefaultsAndMirrorRule) {
  Job j = JobFromSpec(
      R"({"specular": {"lobe": "blinn", "size": 64,
          "levels": [{"shininess": 1}, {"shininess": 100}, {"shininess": 1e4}, {"shininess": 1e5}]}})");
  Job cpu = j;
  Resolve(j, 64, true);
  EXPECT_EQ(j.specular->profile, Profile::kPhong);
  EXPECT_EQ(*j.specular->cutoff_epsilon, kDefaultPhongCutoffEpsilon);
  // The fitted conversion, not s / 4 (s / p = 9.80 at s = 1, shininess.h).
  EXPECT_NEAR(j.specular->levels[0].kernel.exponent, 1.0 / 9.80, 0.01 / 9.8);
  EXPECT_EQ(j.specular->levels[0].kernel.exponent, FittedPhongExponentForBlinn(1.0));
  EXPECT_EQ(*j.specular->levels[0].kernel.shininess, 1.0);
  // s = 1e4 -> p = 2499 < 64^2 = 4096: filtered; s = 1e5 -> p = 24999 > 4096: the mirror rule.
  EXPECT_EQ(j.specular->levels[2].kernel.type, LevelKernel::Type::kPhong);
  EXPECT_EQ(j.specular->levels[3].kernel.type, LevelKernel::Type::kMirror);
  EXPECT_EQ(*j.specular->levels[3].size, 64);
  // The reference never takes the mirror rule (it is the definition).
  Resolve(cpu, 64, false);
  EXPECT_EQ(cpu.specular->profile, Profile::kReference);
  EXPECT_EQ(cpu.specular->levels[3].kernel.type, LevelKernel::Type::kPhong);
  EXPECT_FALSE(cpu.specular->cutoff_epsilon.has_value());
  // Box sizes: N = 2^round(log2 sqrt p).
  EXPECT_EQ(BoxLevelSizeForExponent(256, 128), 16);
  EXPECT_EQ(BoxLevelSizeForExponent(300, 128), 16);
  EXPECT_EQ(BoxLevelSizeForExponent(1, 128), 1);
  EXPECT_EQ(BoxLevelSizeForExponent(1e6, 128), 128);
}

TEST(PhongSpec, KeyHoldsEveryNewField) {
  EngineIdentity id;
  id.kernel_digest = std::string(64, 'a');
  const Job base = JobFromSpec(
      R"({"specular": {"lobe": "blinn", "levels": [{"shininess": 64}, {"shininess": 8}]}})");
  const std::string k0 = CanonicalKeyText(base, "d", id);
  std::set<std::string> keys{k0};
  for (Profile p : {Profile::kBentPhong, Profile::kBox, Profile::kGaussian, Profile::kReference}) {
    Job j = base;
    j.specular->profile = p;
    EXPECT_TRUE(keys.insert(CanonicalKeyText(j, "d", id)).second) << ProfileName(p);
  }
  for (EdgeFixup f : {EdgeFixup::kBlend, EdgeFixup::kBlend2, EdgeFixup::kBent, EdgeFixup::kWarp}) {
    Job j = base;
    j.specular->edge_fixup = f;
    EXPECT_TRUE(keys.insert(CanonicalKeyText(j, "d", id)).second) << EdgeFixupName(f);
  }
  Job eps = base;
  eps.specular->cutoff_epsilon = 1e-4;
  EXPECT_TRUE(keys.insert(CanonicalKeyText(eps, "d", id)).second) << "cutoff_epsilon";
  // The defaults spelled out leave the key; the cutoff cannot change a reference bake.
  Job spelled = base;
  spelled.specular->profile = Profile::kPhong;
  spelled.specular->cutoff_epsilon = kDefaultPhongCutoffEpsilon;
  EXPECT_EQ(CanonicalKeyText(spelled, "d", id), k0);
  Job ref = base, ref_eps = base;
  ref.specular->profile = ref_eps.specular->profile = Profile::kReference;
  ref_eps.specular->cutoff_epsilon = 1e-3;
  EXPECT_EQ(CanonicalKeyText(ref, "d", id), CanonicalKeyText(ref_eps, "d", id));
}

// The manifest's specular.lod: written from the fit, read back from its constants, it maps
// each level's exponent to that level (within the fit's own residual) for a Phong chain, the
// box chain's N_m^2 for box, and roughness for GGX.
TEST(PhongLod, ManifestRoundTrip) {
  const auto levels_of = [](const std::vector<double>& p, int top) {
    std::vector<SpecularLevelResult> out;
    for (std::size_t m = 0; m < p.size(); ++m) {
      SpecularLevelResult r;
      r.cube = CubeMap(top >> m);
      r.kernel.type = LevelKernel::Type::kPhong;
      r.kernel.exponent = p[m];
      out.push_back(std::move(r));
    }
    return out;
  };
  const std::vector<double> chain = PhongChainExponents(64, 7);
  for (Profile profile : {Profile::kPhong, Profile::kBox}) {
    SpecularJob spec;
    spec.lobe = Lobe::kPhong;
    spec.profile = profile;
    const nlohmann::json j = nlohmann::json::parse(
        SpecularLodManifest(spec, levels_of(chain, 64)).dump());  // through text
    ASSERT_TRUE(j.contains("formula") && j.contains("constants")) << j.dump();
    const auto& c = j["constants"];
    ResolutionMatchedLod lod;
    lod.top_size = c["top_size"];
    lod.level_count = c["level_count"];
    lod.slope = c["slope"];
    lod.offset = c["offset"];
    lod.max_residual = c["max_residual_levels"];
    const std::vector<double> held =
        profile == Profile::kBox ? BoxChainExponents(64, 7) : chain;
    for (int m = 0; m < 7; ++m) {
      // The fit regresses the L2-optimal level a*(p); at a node p_m the optimum is m itself, so
      // the stored mapping must land within its recorded residual (plus rounding) of m.
      EXPECT_NEAR(lod.LevelForExponent(held[m]), m, lod.max_residual + 1e-9)
          << ProfileName(profile) << " level " << m;
    }
    EXPECT_LT(lod.max_residual, 0.5) << ProfileName(profile);
  }
  // A level set that is not a halving chain: an explicit table.
  SpecularJob spec;
  spec.lobe = Lobe::kBlinn;
  spec.profile = Profile::kPhong;
  auto odd = levels_of({100, 10}, 64);
  odd[1].cube = CubeMap(64);
  odd[1].kernel.shininess = 40.0;
  const nlohmann::json t = SpecularLodManifest(spec, odd);
  ASSERT_EQ(t["constants"]["levels"].size(), 2u);
  EXPECT_EQ(t["constants"]["levels"][1]["exponent"], 10.0);
  EXPECT_EQ(t["constants"]["levels"][1]["shininess"], 40.0);
  // GGX: UE4's mapping, its constants read back.
  spec.lobe = Lobe::kGgx;
  const nlohmann::json g = SpecularLodManifest(spec, levels_of({1, 2, 3}, 8));
  GgxLod lod;
  lod.level_count = g["constants"]["level_count"];
  lod.roughest_level = g["constants"]["roughest_level"];
  lod.roughness_scale = g["constants"]["roughness_scale"];
  EXPECT_EQ(lod.level_count, 3);
  EXPECT_NEAR(lod.LevelForRoughness(lod.RoughnessForLevel(1.3)), 1.3, 1e-12);
}

// Smooth positive content with texel-scale noise, face 32.
CubeMap TestCube(int n) {
  CubeMap c(n);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.8f, 1.2f);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d = TexelDirection(f, i, j, n);
        for (int ch = 0; ch < 3; ++ch)
          c.Texel(f, i, j)[ch] =
              static_cast<float>((1.0 + 0.6 * d.x + 0.3 * d.y * d.y + 0.2 * ch * d.z) * u(rng));
      }
  return c;
}

double RelRms(const CubeMap& out, const SourceTexels& src, double p) {
  const auto dirs = CubeDirections(out.size);
  double e2 = 0, r2 = 0;
  for (std::size_t t = 0; t < dirs.size(); ++t) {
    const auto ref = ReferenceFilterAt(src, ReferenceLobe{ReferenceKernel::kPhong, p, 0.0}, dirs[t]);
    for (int c = 0; c < 3; ++c) {
      const double d = out.texels[t * 3 + c] - ref[c];
      e2 += d * d;
      r2 += ref[c] * ref[c];
    }
  }
  return std::sqrt(e2 / r2);
}

// Box and gaussian are the talk's cheap profiles: their error against the reference is what it
// is (docs/phong.md); the bound here is the documented one (0.5 relative RMS: the box chain's
// variance-matched level is a texel-wide box, i.e. on this content an error of the order of the
// content's own variation over a texel, ~0.2 x texel contrast), and gaussian must beat box at the
// same size where its blur is resolved (sigma >= 1 texel).
TEST(PhongProfiles, BoxAndGaussianAgainstReference) {
  const int n = 32;
  const CubeMap cube = TestCube(n);
  const SourceTexels src = MakeSourceTexels(cube);
  Executor executor(2);
  for (double p : {16.0, 64.0, 256.0}) {
    const int box_size = BoxLevelSizeForExponent(p, n);
    const CubeMap box = ReduceTo(cube, box_size);
    const double eb = RelRms(box, src, p);
    const int size = LevelSizeForExponent(p, n) / 2;
    const CubeMap g = GaussianProfileLevel(cube, p, size, executor);
    const double eg = RelRms(g, src, p);
    const CubeMap box_same = ReduceTo(cube, size);
    const double ebs = RelRms(box_same, src, p);
    std::printf("p %4g: box size %2d rel RMS %.3e; gaussian size %2d %.3e (box at that size %.3e)\n",
                p, box_size, eb, size, eg, ebs);
    EXPECT_LT(eb, kBoxProfileBound);
    EXPECT_LT(eg, kGaussianProfileBound);
    EXPECT_LT(eg, ebs) << "p " << p;
  }
  // Constant input stays exact in both.
  CubeMap k(16);
  for (float& v : k.texels) v = 0.25f;
  for (float v : GaussianProfileLevel(k, 10.0, 8, executor).texels) ASSERT_FLOAT_EQ(v, 0.25f);
}

// The seam metric falls none -> blend on the reference profile (blend sets the C0 jump of
// every paired texel to 0, so S0 is exactly 0 after it), and blend2 halves the slope jump.
TEST(PhongProfiles, ReferenceFixupSeamOrder) {
  const int n = 16;
  const CubeMap cube = TestCube(n);
  const SourceTexels src = MakeSourceTexels(cube);
  Executor executor(2);
  NullJobControl control;
  const ReferenceLobe lobe{ReferenceKernel::kPhong, 16.0, 0.0};
  SeamMetrics s[3];
  const EdgeFixup fixups[3] = {EdgeFixup::kNone, EdgeFixup::kBlend, EdgeFixup::kBlend2};
  for (int k = 0; k < 3; ++k) {
    const CubeMap out =
        ReferenceFilterCubeWithFixup(src, lobe, 8, fixups[k], {}, executor, control, "t", 1, 1);
    s[k] = MeasureSeams(out);
  }
  EXPECT_GT(s[0].s0, 0.0);
  EXPECT_EQ(s[1].s0_rms, 0.0);
  EXPECT_LT(s[2].s1_rms, s[1].s1_rms);
}

}  // namespace
}  // namespace probebake::engine
