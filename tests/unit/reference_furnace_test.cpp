// White furnace: a constant probe c must come out as c from every filtered output, at every size,
// and as L00 = c sqrt(4 pi) with every other SH coefficient ~0 (docs/formulas.md 10.8, item 1).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "engine/base/executor.h"
#include "engine/image/probe.h"
#include "engine/pipeline/bake.h"
#include "support/independent_reference.h"

namespace probebake::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;  // unit roundoff 2^-53
// Three channel values that are floats exactly (so the stored texels are exactly c).
constexpr float kC[3] = {0.7f, 1.3f, 2.5f};

Probe ConstantProbe(int size) {
  Probe p;
  p.cube = CubeMap(size);
  for (std::size_t t = 0; t < p.cube.TexelCount(); ++t)
    for (int c = 0; c < 3; ++c) p.cube.texels[t * 3 + c] = kC[c];
  p.layout = Layout::kCubeStack;
  p.width = size;
  p.height = 6 * size;
  p.digest = "sha256:furnace";
  return p;
}

SpecularJob Levels(Lobe lobe, std::initializer_list<double> params, int size) {
  SpecularJob s;
  s.lobe = lobe;
  s.profile = Profile::kReference;
  for (double v : params) {
    SpecularLevelJob l;
    if (lobe == Lobe::kGgx) l.roughness = v;
    if (lobe == Lobe::kPhong) l.exponent = v;
    if (lobe == Lobe::kBlinn) l.shininess = v;
    l.size = size;
    s.levels.push_back(l);
  }
  return s;
}

// Every value of the output equals c exactly. Why exact: each output is
// sum_j w_j c / sum_j w_j in float64; with n terms the ratio is c (1 + d), |d| <= (2n + 2) eps
// (3.4e-13 at n = 1536), far below half a float ulp (>= 2^-25 c = 3e-8 c); c being a float, the
// rounding to float32 returns c itself.
void ExpectConstant(const CubeMap& cube, int size, const std::string& what) {
  ASSERT_EQ(cube.size, size) << what;
  for (std::size_t t = 0; t < cube.TexelCount(); ++t)
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(cube.texels[t * 3 + c], kC[c]) << what << ": texel " << t << " channel " << c;
}

constexpr int kSourceSizes[] = {1, 2, 4, 16};

TEST(Furnace, EveryFilteredOutputIsTheConstant) {
  for (const int src_size : kSourceSizes) {
    const Probe probe = ConstantProbe(src_size);
    Executor executor(2);
    EngineContext context{.executor = executor, .identity = EngineIdentity{}};
    NullJobControl control;
    for (int out_size : {1, 2, 4, 16}) {
      for (const SpecularJob& spec : {Levels(Lobe::kGgx, {0.05, 0.25, 0.5, 1.0}, out_size),
                                      Levels(Lobe::kPhong, {0.0, 1.0, 8.0, 64.0, 1000.0}, out_size),
                                      Levels(Lobe::kBlinn, {32.0}, out_size)}) {
        Job job;
        job.irradiance = IrradianceJob{out_size, Profile::kReference, {}};
        job.specular = spec;
        const BakeResult r = Bake(probe, job, context, control);
        const std::string what = "source " + std::to_string(src_size) + ", output " +
                                 std::to_string(out_size) + ", lobe " +
                                 std::string(LobeName(spec.lobe));
        ASSERT_TRUE(r.irradiance);
        ExpectConstant(*r.irradiance, out_size, what + ", irradiance");
        ASSERT_EQ(r.specular.size(), spec.levels.size());
        for (std::size_t i = 0; i < r.specular.size(); ++i)
          ExpectConstant(r.specular[i].cube, out_size, what + ", level " + std::to_string(i));
      }
      // The mirror level is the source reduced by solid-angle-weighted means: also exact.
      if (src_size % out_size == 0) {
        Job job;
        job.specular = Levels(Lobe::kGgx, {0.0}, out_size);
        const BakeResult r = Bake(probe, job, context, control);
        ASSERT_EQ(r.specular.size(), 1u);
        EXPECT_EQ(r.specular[0].kernel.type, LevelKernel::Type::kMirror);
        ExpectConstant(r.specular[0].cube, out_size, "mirror " + std::to_string(out_size));
      }
    }
  }
}

// SH of the constant: L00 = c Y00 sum(Omega) = c sqrt(4 pi); for l = 1..3 the coefficients vanish
// exactly in real arithmetic (the cube's texel set is invariant under the octahedral group, which
// leaves no function of bands 1-3 invariant; band 4 has one, x^4 + y^4 + z^4 - 3/5, so beyond
// order 4 the discrete sums are quadrature errors, not rounding, and are not tested here).
// Rounding bounds, n = 6 N^2 texels, c the channel value:
//   sum(Omega): each texel's four corner terms |A| <= pi/6 carry ~1 eps each, so sum(Omega) is
//     within n eps (4 pi/6 + 4 pi) of 4 pi (corner rounding plus the n-term summation);
//   L00: c Y00 times that, plus (n + 20) eps c sqrt(4 pi) for the products and the summation;
//   l >= 1: the same two sources with |Y_lm| <= sqrt((2l+1)/(4 pi)) (addition theorem):
//     c eps sqrt((2l+1)/(4 pi)) [(n + 20) 4 pi + n (4 pi/6 + 4 pi)].
TEST(Furnace, ShIsTheConstantInL00Only) {
  for (const int src_size : kSourceSizes) {
    SCOPED_TRACE("source face " + std::to_string(src_size));
    const Probe probe = ConstantProbe(src_size);
    Executor executor(2);
    EngineContext context{.executor = executor, .identity = EngineIdentity{}};
    NullJobControl control;
    Job job;
    job.sh = ShJob{};
    job.sh->order = 4;
    const BakeResult r = Bake(probe, job, context, control);
    ASSERT_TRUE(r.sh);
    ASSERT_EQ(r.sh->c.size(), 16u);
    const ShCoefficients irr = ShIrradianceForm(*r.sh);
    const double n = 6.0 * src_size * src_size;
    const double omega_err = n * kEps * (4 * kPi / 6 + 4 * kPi);
    for (int c = 0; c < 3; ++c) {
      const double l00 = kC[c] * std::sqrt(4 * kPi);
      const double b00 = kC[c] * (0.5 / std::sqrt(kPi)) * omega_err + (n + 20) * kEps * l00;
      EXPECT_NEAR(r.sh->c[0][c], l00, b00) << "L00 channel " << c;
      EXPECT_NEAR(irr.c[0][c], l00, b00) << "irradiance form L00 (A0/pi = 1), channel " << c;
      for (int k = 1; k < 16; ++k) {
        const int l = static_cast<int>(std::sqrt(static_cast<double>(k)));
        const double ymax = std::sqrt((2 * l + 1) / (4 * kPi));
        const double bound = kC[c] * kEps * ymax * ((n + 20) * 4 * kPi + omega_err / kEps);
        EXPECT_LE(std::abs(r.sh->c[k][c]), bound) << "coefficient " << k << " channel " << c;
        EXPECT_LE(std::abs(irr.c[k][c]), bound) << "irradiance coefficient " << k;
      }
    }
    // Reconstructing the irradiance form (E / pi) anywhere gives c: e - c = Y00 (L00 - c sqrt(4
    // pi))
    // + sum_k L_k Y_k(d), bounded by the coefficient bounds above times |Y| <= sqrt((2l+1)/(4 pi))
    // (evaluated with the independent basis).
    for (const indep::Vec3 d :
         {indep::Vec3{0, 0, 1}, indep::Normalize({0.3, -0.8, 0.5}), indep::Normalize({-1, 1, 1})}) {
      const auto y = indep::ShBasis(d, 4);
      for (int c = 0; c < 3; ++c) {
        const double l00 = kC[c] * std::sqrt(4 * kPi);
        double e = 0;
        double bound = (0.5 / std::sqrt(kPi)) *
                       (kC[c] * (0.5 / std::sqrt(kPi)) * omega_err + (n + 20) * kEps * l00);
        for (int k = 0; k < 16; ++k) {
          e += irr.c[k][c] * y[k];
          const int l = static_cast<int>(std::sqrt(static_cast<double>(k)));
          const double ymax = std::sqrt((2 * l + 1) / (4 * kPi));
          if (k > 0) bound += ymax * kC[c] * kEps * ymax * ((n + 20) * 4 * kPi + omega_err / kEps);
        }
        EXPECT_NEAR(e, kC[c], bound + 20 * kEps * kC[c]) << "E/pi channel " << c;
      }
    }
  }
}

}  // namespace
}  // namespace probebake::engine
