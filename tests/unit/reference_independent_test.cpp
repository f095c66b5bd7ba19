// The engine's reference bake against the independent float64 implementation of CONVENTIONS.md
// (tests/support/independent_reference.h), output kind by output kind, through the real path:
// a probe file on disk -> `probebaked bake` (in-process, CPU only, so every output including the
// SH is the float64 reference) -> manifest.json and EXR files read back.
//
// Tolerances. Both sides read the same float32 texels, so input rounding is common to both and
// cancels. Each output value is a weighted mean computed in float64 by both; the two differ only by
//   - summation order (the engine vectorises and chunks): every weight and value is non-negative,
//     so each sum differs by at most n eps (n = source texels, eps = 2^-53): 6144 * 1.1e-16 =
//     6.8e-13 for the largest source here;
//   - kernel rearrangements (the engine's 1 - c = |r - l|^2 / 2, exp(p log1p(-(1 - c))) and the
//     closed form of (r.h)^2 against pow() and normalize() here): a few eps per weight, times p for
//     Phong (64 * 4e-16 = 3e-14), and 4 eps / alpha^2 for GGX's denominator (1e-13 at alpha^2 =
//     0.0039);
// so the float64 values agree to ~1e-12. The engine then stores float32, which rounds to within
// 2^-24 = 6e-8 relative. Hence every value must agree to kPerValue = 2^-23 (twice the storage
// rounding, the 1e-12 being invisible at that scale), and the relative RMS over every value of an
// output to the 1e-5 relative RMS the reference is held to (which the per-value bound implies).
// SH coefficients are stored as float64 in the manifest (17 significant digits round-trip
// exactly), and they are sums of mixed-sign terms: each coefficient k must agree to
// (2n + 20) eps sum_j |L_j Y_k(omega_j) Omega_j| (two n-term summations in different orders,
// plus ~10 eps per basis value from the engine's recurrence against the polynomials here).
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "engine/image/image.h"
#include "engine/image/probe.h"
#include "engine/job/job.h"
#include "support/cube_images.h"
#include "support/independent_reference.h"
#include "support/test_files.h"

namespace probebake {
namespace {

using testing::ImageDiff;
using testing::ScratchDir;

constexpr double kPerValue = 1.0 / (1 << 23);
constexpr double kRelRms = 1e-5;
constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;

// Compares one output cube file against the independent result; on failure leaves the images.
void ExpectCubeMatches(const std::string& file, const indep::Cube& ref, const std::string& what) {
  SCOPED_TRACE(what + " (" + file + ")");
  const testing::RgbImage img = testing::ReadExr(file);
  ASSERT_EQ(img.width, ref.size);
  ASSERT_EQ(img.height, 6 * ref.size);
  const indep::Cube out = testing::CubeFromStack(img);
  // Every value is a weighted mean of non-negative inputs; a reference value of 0 (all its inputs
  // 0, possible on the real probe's sanitised texels) must come out exactly 0, so the relative
  // measure needs only a floor that avoids 0/0.
  const ImageDiff d = testing::Compare(out.rgb, ref.rgb, 1e-30);
  EXPECT_LE(d.max_rel, kPerValue) << what << ": max relative " << d.max_rel;
  EXPECT_LE(d.rel_rms, kRelRms) << what << ": relative RMS " << d.rel_rms;
  std::printf("  %-28s size %3d  rel RMS %.3g  max rel %.3g\n", what.c_str(), ref.size, d.rel_rms,
              d.max_rel);
  if (d.max_rel > kPerValue || d.rel_rms > kRelRms) {
    std::string name = what;
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    testing::WriteFailureImages("reference_independent_" + name, ref.size, 6 * ref.size, out.rgb,
                                ref.rgb);
  }
}

std::vector<indep::Rgb> ShFromJson(const nlohmann::json& arr) {
  std::vector<indep::Rgb> v;
  for (const auto& c : arr)
    v.push_back({c[0].get<double>(), c[1].get<double>(), c[2].get<double>()});
  return v;
}

// sum_j |L_j Y_k(omega_j) Omega_j| per coefficient and channel: the scale of the rounding bound.
std::vector<indep::Rgb> ShAbsSums(const indep::Cube& src, int order) {
  std::vector<indep::Rgb> out(static_cast<std::size_t>(order) * order, indep::Rgb{0, 0, 0});
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < src.size; ++j)
      for (int i = 0; i < src.size; ++i) {
        const auto y = indep::ShBasis(indep::TexelDirection(f, i, j, src.size), order);
        const double omega = indep::TexelSolidAngle(i, j, src.size);
        for (std::size_t k = 0; k < y.size(); ++k)
          for (int c = 0; c < 3; ++c) out[k][c] += std::abs(src.At(f, i, j)[c] * y[k] * omega);
      }
  return out;
}

void ExpectShMatches(const nlohmann::json& sh, const indep::Cube& src, int order) {
  ASSERT_EQ(sh["order"].get<int>(), order);
  const auto radiance = ShFromJson(sh["radiance"]);
  const auto irradiance = ShFromJson(sh["irradiance"]);
  const auto ref = indep::ShProject(src, order);
  const auto ref_irr = indep::ShIrradianceForm(ref);
  const auto abs_sums = ShAbsSums(src, order);
  ASSERT_EQ(radiance.size(), ref.size());
  ASSERT_EQ(irradiance.size(), ref.size());
  const double n = 6.0 * src.size * src.size;
  double num = 0, den = 0, num_irr = 0, den_irr = 0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const int l = static_cast<int>(std::sqrt(static_cast<double>(k)));
    for (int c = 0; c < 3; ++c) {
      const double bound = (2 * n + 20) * kEps * abs_sums[k][c];
      EXPECT_NEAR(radiance[k][c], ref[k][c], bound)
          << "radiance coefficient " << k << " channel " << c;
      EXPECT_NEAR(irradiance[k][c], ref_irr[k][c], bound * indep::IrradianceBandFactor(l))
          << "irradiance coefficient " << k << " channel " << c;
      num += std::pow(radiance[k][c] - ref[k][c], 2);
      den += std::pow(ref[k][c], 2);
      num_irr += std::pow(irradiance[k][c] - ref_irr[k][c], 2);
      den_irr += std::pow(ref_irr[k][c], 2);
    }
  }
  EXPECT_LE(std::sqrt(num / den), kRelRms);
  EXPECT_LE(std::sqrt(num_irr / den_irr), kRelRms);
  std::printf("  SH order %d                   rel RMS radiance %.3g, irradiance %.3g\n", order,
              std::sqrt(num / den), std::sqrt(num_irr / den_irr));
}

// The independent result for level `i` of the spec, with the kernel derived from the spec itself
// (CONVENTIONS: alpha = roughness^2, roughness 0 = the mirror level; Blinn shininess s -> the
// engine's documented Phong exponent), after checking the manifest says the same.
indep::Cube IndependentLevel(const indep::Cube& src, const nlohmann::json& spec_specular,
                             std::size_t i, const nlohmann::json& level) {
  const std::string lobe = spec_specular["lobe"].get<std::string>();
  const nlohmann::json& given = spec_specular["levels"][i];
  const nlohmann::json& k = level["kernel"];
  const int size = level["size"].get<int>();
  if (given.contains("size")) {
    EXPECT_EQ(size, given["size"].get<int>());
  }
  if (lobe == "ggx") {
    const double roughness = given["roughness"].get<double>();
    const double alpha = roughness * roughness;
    EXPECT_EQ(k["roughness"].get<double>(), roughness);
    EXPECT_EQ(k["alpha"].get<double>(), alpha);
    if (alpha == 0) {
      EXPECT_EQ(k["type"], "mirror");
      return indep::Mirror(src, size);
    }
    EXPECT_EQ(k["type"], "ggx");
    return indep::Filter(src, indep::Kernel::kGgx, alpha, size);
  }
  double exponent = 0;
  if (lobe == "phong") {
    exponent = given["exponent"].get<double>();
  } else {
    EXPECT_EQ(lobe, "blinn");
    const double shininess = given["shininess"].get<double>();
    EXPECT_EQ(k["shininess"].get<double>(), shininess);
    // The conversion is the engine's documented choice (CONVENTIONS: "p ~ s/4 or a documented
    // better fit"): the manifest must record that function's value, and it must be near s / 4.
    exponent = engine::BlinnToPhongExponent(shininess);
    EXPECT_GT(exponent, shininess / 8);
    EXPECT_LT(exponent, shininess / 2);
  }
  EXPECT_EQ(k["type"], "phong");
  EXPECT_EQ(k["exponent"].get<double>(), exponent);
  return indep::Filter(src, indep::Kernel::kPhong, exponent, size);
}

// Bakes `probe_file` with each spec and compares every output it names with the independent
// implementation run on `src` (the texels the engine bakes from).
void BakeAndCompare(const std::string& probe_file, const indep::Cube& src,
                    const std::vector<std::string>& specs, const ScratchDir& dir) {
  int index = 0;
  for (const std::string& spec : specs) {
    const nlohmann::json given = nlohmann::json::parse(spec);
    const std::string out = dir.File("out" + std::to_string(index++));
    ASSERT_EQ(testing::RunBakeInProcess(probe_file, spec, out), 0) << spec;
    const nlohmann::json m = testing::ReadJson(out + "/manifest.json");
    EXPECT_EQ(m["probe"]["face_size"].get<int>(), src.size);
    ASSERT_EQ(m.contains("irradiance"), given.contains("irradiance"));
    ASSERT_EQ(m.contains("sh"), given.contains("sh"));
    ASSERT_EQ(m.contains("specular"), given.contains("specular"));
    if (given.contains("irradiance")) {
      EXPECT_EQ(m["irradiance"]["profile"], "reference");
      const int size = m["irradiance"]["size"].get<int>();
      EXPECT_EQ(size, given["irradiance"]["size"].get<int>());
      ExpectCubeMatches(out + "/" + m["irradiance"]["file"].get<std::string>(),
                        indep::Filter(src, indep::Kernel::kIrradiance, 0, size), "irradiance");
    }
    if (given.contains("sh")) {
      EXPECT_FALSE(m["sh"].contains("error_estimate")) << "not the reference projection";
      ExpectShMatches(m["sh"], src, given["sh"]["order"].get<int>());
    }
    if (given.contains("specular")) {
      EXPECT_EQ(m["specular"]["profile"], "reference");
      EXPECT_EQ(m["specular"]["lobe"], given["specular"]["lobe"]);
      const auto& levels = m["specular"]["levels"];
      ASSERT_EQ(levels.size(), given["specular"]["levels"].size());
      for (std::size_t i = 0; i < levels.size(); ++i) {
        const indep::Cube ref = IndependentLevel(src, given["specular"], i, levels[i]);
        ExpectCubeMatches(
            out + "/" + levels[i]["file"].get<std::string>(), ref,
            m["specular"]["lobe"].get<std::string>() + " " + levels[i]["kernel"].dump());
      }
    }
  }
}

TEST(ReferenceIndependent, SixFaceStackEveryOutputKind) {
  ScratchDir dir("stack");
  // Face 16: smooth content times per-value noise, and a hot texel (1000, on +Y off-centre).
  const indep::Cube src = testing::SyntheticCube(16, 20240611u, 1000.0, 2, 5, 9);
  const std::string probe = dir.File("probe_stack.exr");
  testing::WriteExr(probe, testing::StackImage(src));
  const std::vector<std::string> specs = {
      R"({"input": {"layout": "cube_stack"},
          "irradiance": {"size": 16, "profile": "reference"},
          "sh": {"order": 4},
          "specular": {"lobe": "ggx", "profile": "reference",
                       "levels": [{"roughness": 0.0}, {"roughness": 0.0, "size": 8},
                                  {"roughness": 0.25, "size": 16}, {"roughness": 0.5, "size": 8},
                                  {"roughness": 1.0, "size": 8}]}})",
      R"({"specular": {"lobe": "phong", "profile": "reference",
                       "levels": [{"exponent": 8, "size": 8}, {"exponent": 64, "size": 16}]}})",
      R"({"specular": {"lobe": "blinn", "profile": "reference",
                       "levels": [{"shininess": 32, "size": 16}]}})",
  };
  BakeAndCompare(probe, src, specs, dir);
}

// A real lat-long probe: the engine resamples it to a cube, and that cube (written as a six-face
// stack) is the common input of the engine's bake and of the independent implementation.
TEST(ReferenceIndependent, RealProbeThroughTheEnginesCube) {
  ScratchDir dir("real");
  const auto bytes = testing::ReadBytes(std::string(PROBEBAKE_TEST_DATA) + "/studio.exr");
  engine::InputOptions options;
  options.face_size = 32;
  const engine::Probe probe = engine::LoadProbe(bytes, options, {}, "studio.exr");
  ASSERT_EQ(probe.cube.size, 32);
  testing::RgbImage stack{32, 6 * 32, probe.cube.texels};
  const std::string file = dir.File("studio_cube32.exr");
  testing::WriteExr(file, stack);
  const indep::Cube src = testing::CubeFromStack(stack);
  const std::vector<std::string> specs = {
      R"({"irradiance": {"size": 8, "profile": "reference"}, "sh": {"order": 4},
          "specular": {"lobe": "ggx", "profile": "reference",
                       "levels": [{"roughness": 0.0, "size": 16}, {"roughness": 0.5, "size": 16}]}})",
      R"({"specular": {"lobe": "phong", "profile": "reference",
                       "levels": [{"exponent": 64, "size": 8}]}})",
  };
  BakeAndCompare(file, src, specs, dir);
}

}  // namespace
}  // namespace probebake
