// Runtime LOD mappings: round trips, the kernel-space blend optimum against a numerical
// minimisation, the regression's optimality, and consistency with the engine's level sizing.
#include "engine/math/lod.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "engine/base/errors.h"
#include "engine/job/job.h"
#include "engine/math/shininess.h"

namespace probebake::engine {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Lod, PhongChainMatchesTheEngineSizeRule) {
  // p_m = (N_m / 4)^2 is the largest exponent LevelSizeForExponent gives face size N_m.
  const std::vector<double> p = PhongChainExponents(256, 9);
  for (int m = 0; m < 9; ++m) {
    const int n = 256 >> m;
    EXPECT_EQ(LevelSizeForExponent(p[m], 4096), n) << m;
    EXPECT_EQ(LevelSizeForExponent(p[m] * 1.01, 4096), 2 * n) << m;
  }
}

TEST(Lod, BlendOptimumMatchesNumericalMinimisation) {
  // |K_p - (1 - t) K_a - t K_b|^2 by a midpoint rule in theta (normalised lobes, integrated here
  // rather than with the closed-form inner product), minimised over t by golden section.
  auto lobe = [](double q, double t) { return (q + 1.0) / (2.0 * kPi) * std::pow(std::cos(t), q); };
  auto distance = [&](double p, double a, double b, double t) {
    const int n = 20000;
    const double h = 0.5 * kPi / n;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const double th = (i + 0.5) * h;
      const double d = lobe(p, th) - (1.0 - t) * lobe(a, th) - t * lobe(b, th);
      sum += d * d * 2.0 * kPi * std::sin(th) * h;
    }
    return sum;
  };
  const std::vector<double> chain = {1024.0, 256.0, 64.0, 16.0};
  for (double p : {700.0, 300.0, 100.0, 40.0, 20.0}) {
    const double level = OptimalLevelForExponent(chain, p);
    const int m = static_cast<int>(level);
    double lo = 0.0, hi = 1.0;
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    while (hi - lo > 1e-7) {
      const double t1 = hi - g * (hi - lo), t2 = lo + g * (hi - lo);
      if (distance(p, chain[m], chain[m + 1], t1) < distance(p, chain[m], chain[m + 1], t2)) {
        hi = t2;
      } else {
        lo = t1;
      }
    }
    // The distance is quadratic in t, so the search locates its minimum to its 1e-7 bracket; the
    // midpoint rule's relative error (~(h p)^2 ~ 1e-6 at p = 1024) moves it by less than 1e-4.
    EXPECT_NEAR(level - m, 0.5 * (lo + hi), 1e-4) << p;
  }
  // Exactly the node at every level's own exponent, clamped outside the chain.
  for (int m = 0; m < 4; ++m) EXPECT_DOUBLE_EQ(OptimalLevelForExponent(chain, chain[m]), m);
  EXPECT_DOUBLE_EQ(OptimalLevelForExponent(chain, 1e5), 0.0);
  EXPECT_DOUBLE_EQ(OptimalLevelForExponent(chain, 1.0), 3.0);
}

TEST(Lod, ResolutionMatchedFitIsTheLeastSquaresOptimum) {
  const int w = 128, levels = 8;
  const std::vector<double> p = PhongChainExponents(w, levels);
  const ResolutionMatchedLod lod = FitResolutionMatchedLod(w, p);
  std::vector<double> eff(p);
  for (int m = 0; m < levels; ++m) eff[m] = WithBilinearReconstruction(p[m], w >> m);
  // The same samples as the fit: perturbing either constant must not lower the squared error.
  auto sse = [&](double slope, double offset) {
    double sum = 0.0;
    for (int m = 0; m + 1 < levels; ++m)
      for (int k = 0; k < 32; ++k) {
        const double f = (k + 0.5) / 32;
        const double lp = std::log2(eff[m]) + f * (std::log2(eff[m + 1]) - std::log2(eff[m]));
        const double a = std::log2(w) - slope * lp + offset;
        const double d = a - OptimalLevelForExponent(eff, std::exp2(lp));
        sum += d * d;
      }
    return sum;
  };
  const double best = sse(lod.slope, lod.offset);
  for (double ds : {-1e-3, 1e-3}) EXPECT_GT(sse(lod.slope + ds, lod.offset), best);
  for (double dc : {-1e-3, 1e-3}) EXPECT_GT(sse(lod.slope, lod.offset + dc), best);
  // The fitted form holds (docs/formulas.md 4.4): slope close to 1/2, offset close to the size
  // rule's -2.
  EXPECT_NEAR(lod.slope, 0.5, 0.01);
  EXPECT_NEAR(lod.offset, -2.0, 0.1);
  // The stated residual is the real one on an independent grid.
  double worst = 0.0;
  for (int k = 0; k <= 2000; ++k) {
    const double lp =
        std::log2(eff[levels - 1]) + (std::log2(eff[0]) - std::log2(eff[levels - 1])) * k / 2000.0;
    const double a = std::log2(w) - lod.slope * lp + lod.offset;
    worst = std::max(worst, std::abs(a - OptimalLevelForExponent(eff, std::exp2(lp))));
  }
  EXPECT_LE(worst, lod.max_residual + 1e-3);  // the fit's grid is 1/256 level, this one ~1/286
  EXPECT_LT(lod.max_residual, 0.1);
}

TEST(Lod, ResolutionMatchedRoundTrips) {
  const ResolutionMatchedLod lod = FitResolutionMatchedLod(256, PhongChainExponents(256, 9));
  for (double a = 0.0; a <= 8.0; a += 0.125) {
    EXPECT_NEAR(lod.LevelForExponent(lod.ExponentForLevel(a)), a, 1e-12) << a;
    EXPECT_NEAR(lod.LevelForShininess(lod.ShininessForLevel(a)), a, 1e-9) << a;
  }
  for (double p : {1.0, 10.0, 100.0, 1000.0}) {
    EXPECT_NEAR(lod.ExponentForLevel(lod.LevelForExponent(p)), p, 1e-10 * p) << p;
  }
  EXPECT_DOUBLE_EQ(lod.LevelForExponent(1e9), 0.0);  // sharper than the top level: clamped
  EXPECT_DOUBLE_EQ(lod.LevelForExponent(1e-3), 8.0);
  const nlohmann::json j = lod.ToManifest();
  ASSERT_TRUE(j.contains("formula"));
  EXPECT_DOUBLE_EQ(j["constants"]["slope"].get<double>(), lod.slope);
  EXPECT_DOUBLE_EQ(j["constants"]["offset"].get<double>(), lod.offset);
  EXPECT_EQ(j["constants"]["level_count"].get<int>(), 9);
}

TEST(Lod, GlossChainRoundTripsAndDefaults) {
  GlossChainLod lod;
  lod.level_count = 8;
  // Defaults GS = 10, GB = 1 give p in [2, 2048] (docs/formulas.md 4.4).
  EXPECT_DOUBLE_EQ(lod.ValueForLevel(0), 2048.0);
  EXPECT_DOUBLE_EQ(lod.ValueForLevel(7), 2.0);
  EXPECT_NEAR(lod.ValueForLevel(3), 105.0, 0.5);  // docs/formulas.md 4.4 table: 105
  for (double a = 0.0; a <= 7.0; a += 0.25) {
    EXPECT_NEAR(lod.LevelForValue(lod.ValueForLevel(a)), a, 1e-12) << a;
  }
  for (double x : {3.0, 50.0, 1500.0}) {
    EXPECT_NEAR(lod.ValueForLevel(lod.LevelForValue(x)), x, 1e-10 * x) << x;
  }
  EXPECT_DOUBLE_EQ(lod.LevelForValue(1e6), 0.0);
  lod.blinn_indexed = true;
  EXPECT_DOUBLE_EQ(lod.PhongExponentForLevel(2), FittedPhongExponentForBlinn(lod.ValueForLevel(2)));
  EXPECT_EQ(lod.ToManifest()["constants"]["indexed_by"], "blinn_shininess");
}

TEST(Lod, GgxUe4MappingRoundTrips) {
  GgxLod lod;
  lod.level_count = 8;                                // 128 ... 1
  EXPECT_DOUBLE_EQ(lod.LevelForRoughness(1.0), 6.0);  // roughness 1 -> the 2x2 level
  for (double a = 0.0; a <= 7.0; a += 0.25) {
    const double r = lod.RoughnessForLevel(a);
    if (r < 0.001) continue;  // below UE4's floor the mapping clamps
    EXPECT_NEAR(lod.LevelForRoughness(r), a, 1e-12) << a;
  }
  for (double r : {0.05, 0.2, 0.5, 0.9, 1.0}) {
    EXPECT_NEAR(lod.RoughnessForLevel(lod.LevelForRoughness(r)), r, 1e-12) << r;
  }
  EXPECT_DOUBLE_EQ(lod.LevelForRoughness(0.0), 0.0);
  EXPECT_EQ(lod.ToManifest()["constants"]["roughness_scale"].get<double>(), 1.2);
}

TEST(Lod, RejectsBadChains) {
  const std::vector<double> increasing = {1.0, 2.0, 3.0};
  EXPECT_THROW(FitResolutionMatchedLod(64, increasing), EngineError);
  const std::vector<double> one = {4.0};
  EXPECT_THROW(FitResolutionMatchedLod(64, one), EngineError);
  EXPECT_THROW(PhongChainExponents(4, 4), EngineError);  // 4, 2, 1, then nothing
}

}  // namespace
}  // namespace probebake::engine
