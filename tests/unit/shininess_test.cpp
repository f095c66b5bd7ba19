// Blinn shininess -> Phong exponent: the engine's closed-form L2 distance and optimum against an
// independent brute-force optimisation done here, and the fitted function against both.
#include "engine/math/shininess.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

namespace probebake::engine {
namespace {

constexpr double kPi = std::numbers::pi;

// E(s, p) by a midpoint rule in theta over [0, theta_max] on the hemisphere, every integral
// (normalisations included) computed numerically: nothing is shared with the engine's closed
// forms. theta_max = min(pi/2, 40 / sqrt(s)) holds both lobes down to exp(-200) of their peaks
// (cos^s(theta/2) ~ exp(-s theta^2/8), and the optimum has p ~ s/4).
double BruteForceDistance2(double s, double p, int n, bool unit_peak) {
  const double theta_max = std::min(0.5 * kPi, 40.0 / std::sqrt(s));
  const double h = theta_max / n;
  double nb = 0, nq = 0, bb = 0, qq = 0, bq = 0;
  for (int i = 0; i < n; ++i) {
    const double t = (i + 0.5) * h;
    const double w = 2.0 * kPi * std::sin(t) * h;
    const double b = std::pow(std::cos(0.5 * t), s), q = std::pow(std::cos(t), p);
    nb += w * b;
    nq += w * q;
    bb += w * b * b;
    qq += w * q * q;
    bq += w * b * q;
  }
  if (unit_peak) return bb + qq - 2.0 * bq;
  return bb / (nb * nb) + qq / (nq * nq) - 2.0 * bq / (nb * nq);
}

// Brent-free golden-section search on log p over [s/64, 4s + 1], to 1e-9 in log p.
double BruteForceOptimum(double s, int n, bool unit_peak = false) {
  double lo = std::log(s / 64.0), hi = std::log(4.0 * s + 1.0);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  while (hi - lo > 1e-9) {
    const double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    if (BruteForceDistance2(s, std::exp(x1), n, unit_peak) <
        BruteForceDistance2(s, std::exp(x2), n, unit_peak)) {
      hi = x2;
    } else {
      lo = x1;
    }
  }
  return std::exp(0.5 * (lo + hi));
}

TEST(Shininess, ClosedFormDistanceMatchesBruteForce) {
  for (double s : {1.0, 10.0, 300.0, 1e4}) {
    for (double ratio : {3.0, 4.0, 6.0}) {
      const double p = s / ratio;
      const double coarse = BruteForceDistance2(s, p, 4000, false);
      const double fine = BruteForceDistance2(s, p, 8000, false);
      // Midpoint h^2 error: |coarse - fine| is 3x the error of `fine`. E is a difference of
      // terms of size ~ s/(16 pi); 1e-12 of that covers the rounding in the sums.
      const double tol = std::abs(coarse - fine) + 1e-12 * (s + 2.0);
      EXPECT_NEAR(BlinnPhongLobeDistance2(s, p), fine, tol) << s << " " << p;
    }
  }
}

TEST(Shininess, OptimumMatchesIndependentOptimisation) {
  for (double s : {1.0, 3.0, 10.0, 100.0, 1000.0, 1e5}) {
    const double coarse = BruteForceOptimum(s, 2000), fine = BruteForceOptimum(s, 4000);
    // The located optimum moves with the grid as E does; the change between the grids bounds the
    // error of the fine one. Beyond that, E is flat at its minimum: a rounding error delta in E
    // moves the located minimum by sqrt(2 delta / E''). With delta ~ 1e-15 of E's terms (sums of
    // thousands of terms that cancel to E) and p^2 E'' of the order of those terms, that is
    // ~5e-8 relative for each of the two searches: 3e-7 covers both.
    const double tol = std::abs(coarse - fine) + 3e-7 * fine;
    EXPECT_NEAR(OptimalPhongExponentForBlinn(s), fine, tol) << s;
  }
}

TEST(Shininess, UnitPeakCriterionReproducesPublishedColumn) {
  // docs/formulas.md 4.3, "least-squares shape": s/p = 5.40, 4.69, 4.06, 4.006 at s = 5, 10, 100,
  // 1000 (printed to half a unit of the last digit).
  const double s[4] = {5, 10, 100, 1000}, ratio[4] = {5.40, 4.69, 4.06, 4.006},
               half_unit[4] = {0.005, 0.005, 0.005, 0.0005};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(s[k] / OptimalPhongExponentForBlinn(s[k], LobeNormalization::kUnitPeak), ratio[k],
                half_unit[k])
        << s[k];
  }
}

TEST(Shininess, FitResidualWithinStatedBound) {
  // The fit against this file's own optimisation on 41 log-spaced s over [1, 1e5].
  double worst = 0.0;
  for (int k = 0; k <= 40; ++k) {
    const double s = std::pow(10.0, 5.0 * k / 40.0);
    const double p = BruteForceOptimum(s, 3000);
    worst = std::max(worst, std::abs(FittedPhongExponentForBlinn(s) / p - 1.0));
  }
  // The brute-force optimum is good to ~1e-6 relative (previous test), far below the bound.
  EXPECT_LE(worst, kFitMaxRelativeError);
  // And the bound is not slack: the measured minimax residual is 1.41e-3.
  EXPECT_GE(worst, 0.5 * kFitMaxRelativeError);
}

TEST(Shininess, RatioTendsToFourAndFitInverts) {
  // The optimum tends to p = s/4 - 5/8, i.e. s/p = 4 + 10/s + O(1/s^2).
  for (double s : {100.0, 1000.0, 1e4}) {
    EXPECT_NEAR(OptimalPhongExponentForBlinn(s), 0.25 * s - 0.625, 3e-3) << s;
  }
  EXPECT_NEAR(FittedBlinnToPhongRatio(1e5), 4.0, 1e-4);
  EXPECT_NEAR(FittedBlinnToPhongRatio(1e9), 4.0, 1e-8);
  double last = 0.0;
  for (int k = 0; k <= 200; ++k) {
    const double s = std::pow(10.0, -1.0 + 7.0 * k / 200.0);
    const double p = FittedPhongExponentForBlinn(s);
    EXPECT_GT(p, last) << s;  // increasing, so the inverse exists
    last = p;
    EXPECT_NEAR(FittedBlinnForPhongExponent(p), s, 1e-9 * s) << s;
  }
}

}  // namespace
}  // namespace probebake::engine
