// Seam metrics (docs/formulas.md 7.4): bounds on smooth data, blend's exact C0 fix, and the
// ground-truth variant's view of clamped lookups versus warp. The DISABLED_ test at the end
// prints the seam table for a real probe (see its comment for the command).
#include "engine/filters/seams.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "engine/filters/edge_fixup.h"
#include "engine/filters/reference.h"
#include "engine/image/image.h"
#include "engine/image/probe.h"
#include "engine/job/job.h"

namespace probebake::engine {
namespace {

// f = 1 + 0.5 x + 0.3 y^2 + 0.2 z on the unit sphere (channels scaled 1, 1.1, 1.2).
// Bounds used below: f >= 1 - 0.5 - 0.2 = 0.3; |grad f| <= |(0.5, 0.6 y, 0.2)| <= 0.81, so
// along any arc of angle t, |df| <= 0.81 t.
constexpr double kFMin = 0.3, kGrad = 0.81;
double Smooth(const glm::dvec3& d) { return 1.0 + 0.5 * d.x + 0.3 * d.y * d.y + 0.2 * d.z; }
std::array<double, 3> SmoothRgb(const glm::dvec3& d) {
  const double v = Smooth(d);
  return {v, 1.1 * v, 1.2 * v};
}

// The smooth function sampled at each texel's filter direction (a "perfect filter" of it).
CubeMap SampleSmooth(int size, EdgeFixup fixup) {
  CubeMap c(size);
  const auto dirs = FixupFilterDirections(fixup, size);
  for (std::size_t t = 0; t < dirs.size(); ++t) {
    const auto v = SmoothRgb(dirs[t]);
    for (int k = 0; k < 3; ++k) c.texels[3 * t + k] = static_cast<float>(v[k]);
  }
  return c;
}

TEST(Seams, SmoothFunctionHasSmallSeams) {
  for (int size : {8, 16, 32}) {
    const SeamMetrics m = MeasureSeams(SampleSmooth(size, EdgeFixup::kNone));
    // A pair across an edge is at most 2/S apart (edge_fixup_test), so |a0 - b0| <= kGrad 2/S
    // relative to f >= kFMin. S1 adds two one-texel differences on either side (each <= 2/S
    // apart): it is O(1/S) too, because the lines of constant along-edge coordinate kink at the
    // edge (a texel metric of perfect data does not vanish).
    EXPECT_LE(m.s0, 2.0 * kGrad / (size * kFMin)) << size;
    EXPECT_LE(m.s1, 4.0 * kGrad / (size * kFMin)) << size;
    EXPECT_GT(m.s0, 0.0);
    EXPECT_TRUE(m.has_slope);
  }
  // First order in the texel size: halving the texel halves the jump (to 10 %).
  const double s16 = MeasureSeams(SampleSmooth(16, EdgeFixup::kNone)).s0;
  const double s32 = MeasureSeams(SampleSmooth(32, EdgeFixup::kNone)).s0;
  EXPECT_NEAR(s32 / s16, 0.5, 0.05);
}

TEST(Seams, BlendMakesS0ExactlyZero) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0.0f, 5.0f);
  for (int size : {1, 2, 3, 9, 16}) {
    CubeMap noise(size);
    for (float& v : noise.texels) v = u(rng);
    EXPECT_GT(MeasureSeams(noise).s0, 0.0);
    for (EdgeFixup f : {EdgeFixup::kBlend, EdgeFixup::kBlend2}) {
      for (Blend2Variant v : {Blend2Variant::kMirrorPair, Blend2Variant::kAverageLinear}) {
        CubeMap c = noise;
        ApplyEdgeFixup(c, f, {v, kBentModifiedCubeMapGen});
        EXPECT_EQ(MeasureSeams(c).s0, 0.0) << size;
      }
    }
  }
  // Warp gives paired edge texels the same filter direction: a filter that is a function of the
  // direction (here the smooth function) then gives equal values up to float rounding (1 ulp).
  EXPECT_LT(MeasureSeams(SampleSmooth(16, EdgeFixup::kWarp)).s0, 2.0 * 6e-8);
}

TEST(Seams, RuntimeLookupReturnsTexelsAtTheirPositions) {
  for (EdgeFixup f : {EdgeFixup::kNone, EdgeFixup::kWarp}) {
    const CubeMap c = SampleSmooth(8, f);
    const auto dirs = FixupFilterDirections(f, 8);
    for (std::size_t t = 0; t < dirs.size(); t += 7) {
      const auto v = SampleCubeRuntime(c, dirs[t], f);
      EXPECT_NEAR(v[0], c.texels[3 * t], 1e-6) << t;
    }
  }
}

TEST(Seams, GroundTruthSeesTheClampAndWarpRemovesIt) {
  // Without seamless filtering a lookup between a face's border and its edge texel centres
  // returns the clamped edge value: an O(h) error near edges, against the O(h^2) error of
  // bilinear interpolation inside the face; warp's lookup never clamps (edge texels sit on the
  // edge), so its near-edge error is of interior size. Checked as ratios at S = 16 and 32.
  for (int size : {16, 32}) {
    const auto none = MeasureSeamsAgainstReference(SampleSmooth(size, EdgeFixup::kNone),
                                                   EdgeFixup::kNone, SmoothRgb);
    const auto warp = MeasureSeamsAgainstReference(SampleSmooth(size, EdgeFixup::kWarp),
                                                   EdgeFixup::kWarp, SmoothRgb);
    EXPECT_GT(none.near_max, 3.0 * none.interior_max) << size;
    EXPECT_LT(warp.near_max, 2.0 * warp.interior_max) << size;
    EXPECT_LT(warp.near_max, 0.5 * none.near_max) << size;
    EXPECT_GT(none.near_samples, 0u);
    EXPECT_GT(none.interior_samples, 0u);
    // The clamp error is at most half an edge texel times the gradient, relative to kFMin.
    EXPECT_LE(none.near_max, kGrad * (1.0 / size) / kFMin);
  }
}

// The seam table of the docs: none / blend / blend2 (both readings) / bent (25-50 % and
// 50-100 %) / warp on a real probe, GGX and Phong levels of 8, 16 and 32 texels, each filtered by
// the float64 reference at the fix-up's directions. Run with
//   probebake_unit_tests --gtest_also_run_disabled_tests --gtest_filter='SeamTable.*'
// (PROBEBAKE_SEAM_PROBE names the probe; default tests/data/sunset.exr).
TEST(SeamTable, DISABLED_RealProbe) {
  const char* env = std::getenv("PROBEBAKE_SEAM_PROBE");
  const std::string path = env ? env : std::string(PROBEBAKE_TEST_DATA) + "/sunset.exr";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found";
  const auto t0 = std::chrono::steady_clock::now();
  const Image img = ReadImageFile(path);
  const int source_size = 64;
  const CubeMap source = LatLongToCube(img, source_size);
  const SourceTexels src = MakeSourceTexels(source);
  Executor executor(2);
  std::printf("probe %s, source %d^2 x 6 (reference filter over every source texel)\n",
              path.c_str(), source_size);
  std::printf("%-6s %4s %-14s %8s %8s %8s %8s %8s %8s %8s\n", "lobe", "size", "fixup", "S0", "S1",
              "S0_rms", "S1_rms", "gt_near", "gt_int", "gt_nrms");
  struct Variant {
    const char* name;
    EdgeFixup fixup;
    EdgeFixupOptions options;
  };
  const Variant variants[] = {
      {"none", EdgeFixup::kNone, {}},
      {"blend", EdgeFixup::kBlend, {}},
      {"blend2_mirror", EdgeFixup::kBlend2, {Blend2Variant::kMirrorPair, {}}},
      {"blend2_avglin", EdgeFixup::kBlend2, {Blend2Variant::kAverageLinear, {}}},
      {"bent_25_50", EdgeFixup::kBent, {Blend2Variant::kMirrorPair, kBentModifiedCubeMapGen}},
      {"bent_50_100", EdgeFixup::kBent, {Blend2Variant::kMirrorPair, kBentTriAce}},
      {"warp", EdgeFixup::kWarp, {}},
  };
  for (int lobe_kind = 0; lobe_kind < 2; ++lobe_kind) {
    for (int size : {8, 16, 32}) {
      // The engine's size rule: p = (S/4)^2; GGX with the same equivalent Phong exponent
      // (job.h: p = (2/alpha^2 - 2)/4, so alpha = 1/sqrt(2p + 1)).
      const double p = (size / 4.0) * (size / 4.0);
      ReferenceLobe lobe;
      if (lobe_kind == 0) {
        lobe.kernel = ReferenceKernel::kGgx;
        lobe.alpha = 1.0 / std::sqrt(2.0 * p + 1.0);
      } else {
        lobe.kernel = ReferenceKernel::kPhong;
        lobe.exponent = p;
      }
      const ReferenceFunction reference = [&](const glm::dvec3& d) {
        return ReferenceFilterAt(src, lobe, d);
      };
      CubeMap centres;  // filtered at texel centres, shared by none / blend / blend2
      NullJobControl control;
      for (const Variant& v : variants) {
        const bool moved = v.fixup == EdgeFixup::kBent || v.fixup == EdgeFixup::kWarp;
        CubeMap level;
        if (moved) {
          level = ReferenceFilterCubeWithFixup(src, lobe, size, v.fixup, v.options, executor,
                                               control, "seams", 1, 1);
        } else {
          if (centres.size != size) {
            centres = ReferenceFilterCubeWithFixup(src, lobe, size, EdgeFixup::kNone, v.options,
                                                   executor, control, "seams", 1, 1);
          }
          level = centres;
          ApplyEdgeFixup(level, v.fixup, v.options);
        }
        const SeamMetrics m = MeasureSeams(level);
        GroundTruthSeamOptions gt;
        gt.along_stride = size >= 32 ? 2 : 1;
        const GroundTruthSeamError g =
            MeasureSeamsAgainstReference(level, v.fixup, reference, gt, &executor);
        std::printf("%-6s %4d %-14s %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f\n",
                    lobe_kind == 0 ? "ggx" : "phong", size, v.name, m.s0, m.s1, m.s0_rms, m.s1_rms,
                    g.near_max, g.interior_max, g.near_rms);
      }
    }
  }
  std::printf("(%.1f s)\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
}

}  // namespace
}  // namespace probebake::engine
