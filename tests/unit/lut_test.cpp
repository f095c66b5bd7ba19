// GGX DFG LUT and AmbientBRDF table: closed forms, the published reference values
// (docs/formulas.md 5.2 and 6.4), and an independent brute-force quadrature in l-space.
#include "engine/lut/lut.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/image/image.h"

namespace probebake::engine {
namespace {

constexpr double kPi = std::numbers::pi;

// The tables in docs/formulas.md 5.2 and 6.4 print 4 decimals (the exact roughness-0 row of 5.2
// excepted): a correct value is within half a unit of the last
// digit (5e-5) of the printed one, plus the error of the quadrature that made the table. That
// error is not stated; two cells (DFG UE4 r = 0.25, mu = 0.5: 0.902349; AmbientBRDF s = 100,
// F0 = 0.04, mu = 0.02: 0.0268505, both confirmed by the brute force below) sit within 6e-7 of a
// rounding boundary on the other side, so it is at least that: 2e-6 is allowed for it. The LUT's
// own quadrature error (< 1e-8, checked below) is negligible beside both.
constexpr double kTableTolerance = 5e-5 + 2e-6;

// ---- independent brute force: midpoint rule on a uniform (theta_l, phi_l) grid ----------------
// Integrates f(l) over the hemisphere n = +z, for v = (sqrt(1 - mu^2), 0, mu); f is even in
// phi, so phi covers [0, pi] and the sum is doubled. Nothing is shared with the engine's
// quadrature (no change of variables, no importance sampling, no splitting).
template <typename F>
std::array<double, 2> BruteForceHemisphere(double mu, int n_theta, F&& f) {
  const int n_phi = 2 * n_theta;
  const double dt = 0.5 * kPi / n_theta, dp = kPi / n_phi;
  const double sv = std::sqrt(1.0 - mu * mu);
  std::array<double, 2> sum = {0.0, 0.0};
  for (int it = 0; it < n_theta; ++it) {
    const double t = (it + 0.5) * dt;
    const double st = std::sin(t), ct = std::cos(t);
    for (int ip = 0; ip < n_phi; ++ip) {
      const double p = (ip + 0.5) * dp;
      const double lx = st * std::cos(p), ly = st * std::sin(p), lz = ct;
      double hx = lx + sv, hy = ly, hz = lz + mu;
      const double len = std::sqrt(hx * hx + hy * hy + hz * hz);
      hx /= len;
      hy /= len;
      hz /= len;
      const double v_dot_h = sv * hx + mu * hz;
      const std::array<double, 2> v = f(lz, hz, v_dot_h);
      const double w = 2.0 * st * dt * dp;
      sum[0] += w * v[0];
      sum[1] += w * v[1];
    }
  }
  return sum;
}

double Pow5(double x) { return x * x * x * x * x; }

// DFG integrand D V (1 - F_c) n.l and D V F_c n.l, height-correlated Smith.
std::array<double, 2> BruteForceDfg(double mu, double roughness, int n_theta) {
  const double alpha = roughness * roughness, a2 = alpha * alpha;
  return BruteForceHemisphere(mu, n_theta, [&](double n_dot_l, double n_dot_h, double v_dot_h) {
    const double d = a2 / (kPi * std::pow(n_dot_h * n_dot_h * (a2 - 1.0) + 1.0, 2));
    const double v = 0.5 / (mu * std::sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2) +
                            n_dot_l * std::sqrt(mu * mu * (1.0 - a2) + a2));
    const double fc = Pow5(1.0 - v_dot_h);
    return std::array<double, 2>{d * v * (1.0 - fc) * n_dot_l, d * v * fc * n_dot_l};
  });
}

// Gotanda's AmbientBRDF integrand at a given F0 (channel 0) and its F0 = 1 value (channel 1).
std::array<double, 2> BruteForceAmbient(double mu, double s, double f0, int n_theta) {
  const double k = (s + 2.0) / (4.0 * kPi * (2.0 - std::pow(2.0, -s / 2.0)));
  return BruteForceHemisphere(mu, n_theta, [&](double n_dot_l, double n_dot_h, double v_dot_h) {
    const double fc = Pow5(1.0 - v_dot_h);
    const double base = k * std::pow(n_dot_h, s) * n_dot_l / std::max(n_dot_l, mu);
    return std::array<double, 2>{base * (f0 + (1.0 - f0) * fc), base};
  });
}

// ---- DFG --------------------------------------------------------------------------------------

TEST(DfgLut, AlphaZeroIsClosedForm) {
  for (double mu : {1e-3, 0.1, 0.25, 0.5, 0.75, 1.0}) {
    for (auto vis : {SmithVisibility::kHeightCorrelated, SmithVisibility::kSchlickUe4}) {
      const DfgValue v = IntegrateDfg(mu, 0.0, vis);
      EXPECT_DOUBLE_EQ(v.a, 1.0 - Pow5(1.0 - mu)) << mu;
      EXPECT_DOUBLE_EQ(v.b, Pow5(1.0 - mu)) << mu;
    }
  }
}

TEST(DfgLut, SmallAlphaApproachesClosedForm) {
  // At roughness 0.02 (alpha = 4e-4) the lobe is 4e-4 rad wide: h moves off n by O(alpha), which
  // changes F_c and V by O(alpha) relative. A bound of 10 alpha allows a derivative of 10 w.r.t.
  // the angle, far above what (1 - v.h)^5 and V have away from grazing.
  const double r = 0.02, alpha = r * r;
  for (double mu : {0.1, 0.5, 1.0}) {
    const DfgValue v = IntegrateDfg(mu, r);
    EXPECT_NEAR(v.a, 1.0 - Pow5(1.0 - mu), 10 * alpha) << mu;
    EXPECT_NEAR(v.b, Pow5(1.0 - mu), 10 * alpha) << mu;
  }
}

TEST(DfgLut, QuadratureIsConverged) {
  // The default rule against one with twice the nodes in theta and phi and quarter panels:
  // their difference bounds the default's error (the fine rule converges faster).
  HemisphereQuadrature fine;
  fine.theta_order = 24;
  fine.phi_order = 24;
  fine.y_panel = 0.25;
  for (double mu : {0.0078125, 0.1, 0.5, 0.9}) {
    for (double r : {0.05, 0.25, 0.5, 0.8, 1.0}) {
      const DfgValue a = IntegrateDfg(mu, r), b = IntegrateDfg(mu, r, {}, fine);
      EXPECT_NEAR(a.a, b.a, 1e-8) << mu << " " << r;
      EXPECT_NEAR(a.b, b.b, 1e-8) << mu << " " << r;
    }
  }
}

TEST(DfgLut, MatchesReferenceTable) {
  // docs/formulas.md 5.2: (A, B) height-correlated [UE4 Schlick-Smith k = alpha/2].
  struct Cell {
    double r, mu, a, b, a_ue4, b_ue4;
  };
  // The cell r = 0.25, mu = 0.1 is not used here: docs/formulas.md 5.2 prints it as the brute
  // force in l-space gives it (AgreesWithBruteForceInLightSpace below; converged to 1e-6 at a
  // 2048 x 4096 grid: 0.505147 and 0.391268), not from the 4-decimal source table.
  const Cell cells[] = {
      {0.25, 1.0, 0.9957, 0.0, 0.9943, 0.0},      {0.25, 0.5, 0.9557, 0.0326, 0.9024, 0.0305},
      {0.5, 1.0, 0.9158, 0.0, 0.8950, 0.0},       {0.5, 0.5, 0.8349, 0.0223, 0.7285, 0.0185},
      {0.5, 0.1, 0.7519, 0.1397, 0.5902, 0.0984}, {1.0, 1.0, 0.3068, 0.0, 0.3068, 0.0},
      {1.0, 0.5, 0.4477, 0.0030, 0.4067, 0.0025}, {1.0, 0.1, 0.7363, 0.0239, 0.5444, 0.0136},
  };
  for (const Cell& c : cells) {
    const DfgValue hc = IntegrateDfg(c.mu, c.r, SmithVisibility::kHeightCorrelated);
    const DfgValue ue = IntegrateDfg(c.mu, c.r, SmithVisibility::kSchlickUe4);
    EXPECT_NEAR(hc.a, c.a, kTableTolerance) << c.r << " " << c.mu;
    EXPECT_NEAR(hc.b, c.b, kTableTolerance) << c.r << " " << c.mu;
    EXPECT_NEAR(ue.a, c.a_ue4, kTableTolerance) << c.r << " " << c.mu;
    EXPECT_NEAR(ue.b, c.b_ue4, kTableTolerance) << c.r << " " << c.mu;
  }
  const DfgValue grazing = IntegrateDfg(0.1, 0.25);
  const DfgValue grazing_ue4 = IntegrateDfg(0.1, 0.25, SmithVisibility::kSchlickUe4);
  EXPECT_NEAR(grazing.b, 0.3916, kTableTolerance);
  EXPECT_NEAR(grazing_ue4.b, 0.2911, kTableTolerance);
  EXPECT_NEAR(grazing.a, 0.505147, 1e-6);
  EXPECT_NEAR(grazing_ue4.a, 0.391268, 1e-6);
  // Row r = 0 of the table is the closed form.
  EXPECT_NEAR(IntegrateDfg(0.5, 0.0).a, 0.9687, kTableTolerance);
  EXPECT_NEAR(IntegrateDfg(0.1, 0.0).b, 0.5905, kTableTolerance);
}

TEST(DfgLut, AgreesWithBruteForceInLightSpace) {
  // Midpoint error falls as h^2 (the integrand is smooth inside the hemisphere and vanishes
  // linearly at its rim), so the error of the fine grid is about |I_N - I_2N| / 3: that
  // difference, a 3x margin over the estimate, is the tolerance (plus 1e-7 for rounding in the
  // 2M-term sums).
  struct Point {
    double mu, r;
  };
  for (const Point& p :
       {Point{0.5, 0.5}, Point{0.9, 1.0}, Point{0.2, 0.7}, Point{0.6, 0.35}, Point{0.1, 0.25}}) {
    const std::array<double, 2> coarse = BruteForceDfg(p.mu, p.r, 256);
    const std::array<double, 2> fine = BruteForceDfg(p.mu, p.r, 512);
    const DfgValue v = IntegrateDfg(p.mu, p.r);
    for (int c = 0; c < 2; ++c) {
      const double tol = std::abs(coarse[c] - fine[c]) + 1e-7;
      EXPECT_NEAR(c == 0 ? v.a : v.b, fine[c], tol) << "mu " << p.mu << " r " << p.r << " ch " << c;
    }
  }
}

TEST(DfgLut, EnergyBoundedAndFormsConsistent) {
  DfgLutOptions options;
  options.width = 24;
  options.height = 24;
  Executor executor(2);
  const DfgLut lut = BakeDfgLut(options, &executor);
  const std::vector<float> ss = lut.Rgb(DfgForm::kSingleScatter);
  const std::vector<float> ms = lut.Rgb(DfgForm::kMultiScatter);
  for (int j = 0; j < lut.height; ++j) {
    for (int i = 0; i < lut.width; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * lut.width + i;
      // E_ss = A + B is the white-furnace albedo of a single-scattering microfacet BRDF: <= 1
      // (up to the quadrature's 1e-8).
      EXPECT_LE(lut.a[k] + lut.b[k], 1.0 + 1e-8) << i << " " << j;
      EXPECT_GE(lut.a[k], 0.0);
      EXPECT_GE(lut.b[k], 0.0);
      EXPECT_EQ(ss[3 * k], static_cast<float>(lut.a[k]));
      EXPECT_EQ(ss[3 * k + 1], static_cast<float>(lut.b[k]));
      EXPECT_EQ(ms[3 * k], static_cast<float>(lut.b[k]));
      EXPECT_EQ(ms[3 * k + 1], static_cast<float>(lut.a[k] + lut.b[k]));
      EXPECT_EQ(ms[3 * k + 2], static_cast<float>(lut.e_avg[j]));
      // Fdez-Aguera's furnace: with F0 = 1 single + multi scattering is exactly 1.
      const MultiScatterWeights w = FdezAgueraMultiScatter(1.0, ms[3 * k], ms[3 * k + 1]);
      EXPECT_NEAR(w.single + w.multi, 1.0, 1e-6);
    }
  }
  // The lookup returns the stored values at texel centres.
  const DfgValue at = lut.Lookup(lut.Mu(3), lut.Roughness(7));
  EXPECT_DOUBLE_EQ(at.a, lut.a[7 * lut.width + 3]);
}

TEST(DfgLut, AverageAlbedoMatchesIndependentIntegral) {
  // E_avg = 2 int_0^1 E_ss(mu) mu dmu, here by composite Simpson in mu on 64 and 128 intervals
  // (plain, no substitution); Simpson's error falls by 16x per halving except where E_ss is
  // steep near mu = 0, so |S_64 - S_128| bounds the error of S_128 (plus 1e-8 quadrature).
  for (double r : {0.3, 0.6, 1.0}) {
    auto simpson = [&](int n) {
      double sum = 0.0;
      for (int k = 0; k <= n; ++k) {
        const double mu = std::max(1e-9, static_cast<double>(k) / n);
        const DfgValue v = IntegrateDfg(mu, r);
        const double w = (k == 0 || k == n) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
        sum += w * (v.a + v.b) * mu;
      }
      return 2.0 * sum / (3.0 * n);
    };
    const double s64 = simpson(64), s128 = simpson(128);
    EXPECT_NEAR(DfgAverageAlbedo(r), s128, std::abs(s64 - s128) + 1e-8) << r;
    // The roughest lobes lose the most energy: E_avg(1) = 0.409 (Kulla & Conty's figure 0.41 for
    // GGX alpha = 1 is read off a plot; this is just a sanity range).
    if (r == 1.0) {
      EXPECT_GT(DfgAverageAlbedo(r), 0.35);
      EXPECT_LT(DfgAverageAlbedo(r), 0.45);
    }
  }
}

TEST(DfgLut, ExrAndHeaderRoundTrip) {
  DfgLutOptions options;
  options.width = 8;
  options.height = 4;
  const DfgLut lut = BakeDfgLut(options);
  const std::string path = std::string(PROBEBAKE_BUILD_DIR) + "/lut_test_dfg.exr";
  engine::WriteFileBytes(path, EncodeDfgLutExr(lut, DfgForm::kMultiScatter, PixelType::kFloat));
  const Image img = ReadImageFile(path);
  ASSERT_EQ(img.width, 8);
  ASSERT_EQ(img.height, 4);
  EXPECT_EQ(img.rgb, lut.Rgb(DfgForm::kMultiScatter));

  const std::string header = DfgLutCHeader(lut, DfgForm::kSingleScatter, "dfg_lut");
  EXPECT_NE(header.find("static const float dfg_lut[4][8][2] = {"), std::string::npos);
  EXPECT_NE(header.find("#define DFG_LUT_WIDTH 8"), std::string::npos);
  // Every value parses back to the exact float.
  const std::size_t start = header.find("= {");
  const char* p = header.c_str() + start;
  std::vector<float> parsed;
  while (*p != '\0' && *p != ';') {
    if ((*p >= '0' && *p <= '9') || *p == '-') {
      char* end = nullptr;
      parsed.push_back(std::strtof(p, &end));
      p = end + 1;  // skip the 'f' suffix
    } else {
      ++p;
    }
  }
  const std::vector<float> rgb = lut.Rgb(DfgForm::kSingleScatter);
  ASSERT_EQ(parsed.size(), 8u * 4u * 2u);
  for (std::size_t k = 0; k < parsed.size() / 2; ++k) {
    EXPECT_EQ(parsed[2 * k], rgb[3 * k]);
    EXPECT_EQ(parsed[2 * k + 1], rgb[3 * k + 1]);
  }
  EXPECT_THROW(LutToCHeader("9bad", "", 1, 1, 1, rgb), EngineError);
  EXPECT_THROW(LutToCHeader("ok", "", 2, 2, 1, std::span<const float>(rgb.data(), 3)), EngineError);
}

// ---- AmbientBRDF ------------------------------------------------------------------------------

TEST(AmbientBrdf, ClosedFormAtNormalIncidence) {
  // docs/formulas.md 6.2: 0.5 at s = 0, 0.728 at 10, 0.9615 at 100, -> 1.
  EXPECT_NEAR(AmbientBrdfAlbedoAtNormal(0.0), 0.5, 1e-15);
  EXPECT_NEAR(AmbientBrdfAlbedoAtNormal(10.0), 0.7279, kTableTolerance);
  EXPECT_NEAR(AmbientBrdfAlbedoAtNormal(100.0), 0.9615, kTableTolerance);
  for (double s : {0.0, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5}) {
    EXPECT_NEAR(IntegrateAmbientBrdf(1.0, s).At(1.0), AmbientBrdfAlbedoAtNormal(s), 1e-9) << s;
  }
}

TEST(AmbientBrdf, NormalizationMatchesItsDefinition) {
  // 1/K(s) = integral_H (n.h)^s dl at v = n, by a 1D midpoint rule in theta_l (n.h = cos(theta/2)).
  for (double s : {0.0, 2.0, 10.0, 100.0}) {
    const int n = 200000;
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const double t = (i + 0.5) * 0.5 * kPi / n;
      sum += std::pow(std::cos(0.5 * t), s) * std::sin(t) * 2.0 * kPi * 0.5 * kPi / n;
    }
    EXPECT_NEAR(1.0 / GotandaNormalization(s), sum, 1e-8 * sum) << s;
  }
  // The published linear fit: -0.4 % at s = 10 (docs/formulas.md 6.2) and small above s = 100,
  // where its slope 0.0397436 against the exact 1/(8 pi) = 0.0397887 sets the limit -0.113 %.
  for (double s : {100.0, 1000.0, 1e4, 1e5}) {
    EXPECT_LT(std::abs(GotandaNormalizationFit(s) / GotandaNormalization(s) - 1.0), 1.2e-3) << s;
  }
  EXPECT_NEAR(GotandaNormalizationFit(1e6) / GotandaNormalization(1e6) - 1.0,
              0.0397436 * 8.0 * kPi - 1.0, 1e-5);
  EXPECT_NEAR(GotandaNormalizationFit(10.0) / GotandaNormalization(10.0) - 1.0, -0.004, 5e-4);
}

TEST(AmbientBrdf, QuadratureIsConverged) {
  HemisphereQuadrature fine;
  fine.theta_order = 24;
  fine.phi_order = 24;
  fine.y_panel = 0.25;
  for (double mu : {0.0078125, 0.1, 0.5, 0.9}) {
    for (double s : {1.0, 5.0, 60.0, 1e3, 1e5}) {
      const AmbientBrdfValue a = IntegrateAmbientBrdf(mu, s), b = IntegrateAmbientBrdf(mu, s, fine);
      EXPECT_NEAR(a.a, b.a, 1e-8) << mu << " " << s;
      EXPECT_NEAR(a.b, b.b, 1e-8) << mu << " " << s;
    }
  }
}

TEST(AmbientBrdf, MatchesReferenceTable) {
  // docs/formulas.md 6.4, A(mu, s, F0) for mu = 1, 0.75, 0.5, 0.25, 0.1, 0.02.
  const double mus[6] = {1.0, 0.75, 0.5, 0.25, 0.1, 0.02};
  struct Row {
    double s, f0, a[6];
  };
  const Row rows[] = {
      {10, 0.04, {0.0291, 0.0244, 0.0233, 0.0292, 0.0323, 0.0303}},
      {10, 1.0, {0.7279, 0.5798, 0.4134, 0.2607, 0.1772, 0.1352}},
      {100, 0.04, {0.0385, 0.0286, 0.0303, 0.0441, 0.0394, 0.0268}},
      {100, 1.0, {0.9615, 0.6906, 0.4396, 0.2103, 0.0976, 0.0501}},
      {1000, 1.0, {0.9960, 0.7325, 0.4788, 0.2290, 0.0851, 0.0237}},
      {10000, 1.0, {0.9996, 0.7446, 0.4931, 0.2426, 0.0930, 0.0171}},
  };
  for (const Row& row : rows) {
    for (int k = 0; k < 6; ++k) {
      EXPECT_NEAR(IntegrateAmbientBrdf(mus[k], row.s).At(row.f0), row.a[k], kTableTolerance)
          << "s " << row.s << " F0 " << row.f0 << " mu " << mus[k];
    }
  }
}

TEST(AmbientBrdf, AgreesWithBruteForceAndIsLinearInF0) {
  // The brute force evaluates Fresnel at the given F0 directly, so agreement at F0 = 0.04, 0.5
  // and 1 checks A = F0 a + b independently. Tolerance as in the DFG brute-force test: the
  // midpoint rule's h^2 error is about |I_N - I_2N| / 3 (the 1/max kink is along a curve, which
  // keeps the error O(h^2)).
  struct Point {
    double mu, s;
  };
  for (const Point& p :
       {Point{0.5, 10.0}, Point{0.9, 100.0}, Point{0.15, 30.0}, Point{1.0, 50.0}}) {
    const AmbientBrdfValue v = IntegrateAmbientBrdf(p.mu, p.s);
    for (double f0 : {0.04, 0.5, 1.0}) {
      const double coarse = BruteForceAmbient(p.mu, p.s, f0, 192)[0];
      const double fine = BruteForceAmbient(p.mu, p.s, f0, 384)[0];
      EXPECT_NEAR(v.At(f0), fine, std::abs(coarse - fine) + 1e-7)
          << "mu " << p.mu << " s " << p.s << " F0 " << f0;
    }
  }
}

TEST(AmbientBrdf, TableBoundedVolumeExactAndWritable) {
  AmbientBrdfAxes axes;
  axes.mu_size = 16;
  axes.shininess_size = 12;
  Executor executor(2);
  const AmbientBrdfTable t = BakeAmbientBrdf(axes, {}, &executor);
  for (std::size_t k = 0; k < t.a.size(); ++k) {
    // Energy: A <= 1 for every F0 in [0, 1] iff a + b <= 1 and b <= 1 (affine in F0); both
    // channels are non-negative integrals.
    EXPECT_LE(t.a[k] + t.b[k], 1.0 + 1e-8);
    EXPECT_GE(t.a[k], 0.0);
    EXPECT_GE(t.b[k], 0.0);
  }
  // Row 5, column 7: the stored value is the integral at that texel's centre.
  const AmbientBrdfValue direct = IntegrateAmbientBrdf(t.Mu(7), t.Shininess(5));
  EXPECT_NEAR(t.Lookup(t.Mu(7), t.Shininess(5), 0.3), direct.At(0.3), 1e-12);
  EXPECT_NEAR(std::log2(t.Shininess(0)), 17.0 * 0.5 / 12, 1e-12);

  // The two-slice volume: linear interpolation between the F0 = 0 and F0 = 1 slices is exact.
  const std::vector<float> slices = t.VolumeSlices();
  const std::size_t n = t.a.size(), k = 5 * 16 + 7;
  for (double f0 : {0.0, 0.04, 0.5, 1.0}) {
    const double lerp = (1.0 - f0) * slices[k] + f0 * slices[n + k];
    EXPECT_NEAR(lerp, f0 * t.a[k] + t.b[k], 1e-6) << f0;  // float storage: ~6e-8 relative
  }

  const std::string path = std::string(PROBEBAKE_BUILD_DIR) + "/lut_test_ambient.exr";
  engine::WriteFileBytes(
      path, EncodeAmbientBrdfExr(t, AmbientBrdfLayout::kVolumeSlices, PixelType::kFloat));
  const Image img = ReadImageFile(path);
  ASSERT_EQ(img.width, 16);
  ASSERT_EQ(img.height, 24);
  EXPECT_EQ(img.Pixel(7, 5)[0], slices[k]);
  EXPECT_EQ(img.Pixel(7, 12 + 5)[1], slices[n + k]);
}

// A context's memo hands out exactly the table a fresh bake gives, once per size: later calls for
// the same size return the stored table (equal bytes), another size is a table of its own.
TEST(LutMemo, ServesTheBakedTablePerSize) {
  LutMemo memo;
  DfgLutOptions options;
  options.width = 8;
  options.height = 4;
  const DfgLut fresh = BakeDfgLut(options);
  for (int round = 0; round < 2; ++round) {
    const DfgLut memoized = memo.Dfg(8, 4, nullptr);
    ASSERT_EQ(memoized.width, 8);
    ASSERT_EQ(memoized.height, 4);
    EXPECT_EQ(memoized.a, fresh.a);
    EXPECT_EQ(memoized.b, fresh.b);
    EXPECT_EQ(memoized.e_avg, fresh.e_avg);
  }
  const DfgLut other = memo.Dfg(4, 8, nullptr);
  EXPECT_EQ(other.width, 4);
  EXPECT_EQ(other.height, 8);
  EXPECT_NE(other.a, fresh.a);
}

}  // namespace
}  // namespace probebake::engine
