// A single directional light through order-3 SH (nine coefficients) reproduces the closed form of
// docs/formulas.md 3.2: E(gamma) / E0 = 3/32 + cos(gamma) / 2 + 15/32 cos^2(gamma), peak 1.0625 at
// the light, minimum -19/480 = -0.0396 at acos(-8/15) = 122.2 degrees, +0.0625 at the antipode.
//
// The light is one texel of a fine cube baked through the real pipeline (engine::Bake), so its
// projection is exactly L_lm = L Omega Y_lm(omega) with E0 = L Omega; the reconstruction uses the
// independent SH basis (support/independent_reference.h), so a sign or ordering slip in the
// engine's basis breaks the closed form. Every step is float64 on O(1) quantities: the only
// error is rounding, ~20 eps relative to E0; 1e-12 leaves a wide margin while still catching any
// wrong constant (the smallest, 3/32 - 2/15 at the minimum, is 4e-2).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/base/executor.h"
#include "engine/image/probe.h"
#include "engine/math/sh.h"
#include "engine/pipeline/bake.h"
#include "support/independent_reference.h"

namespace probebake::engine {
namespace {

constexpr double kPi = std::numbers::pi;

double ClosedForm(double cos_gamma) {
  return 3.0 / 32.0 + 0.5 * cos_gamma + 15.0 / 32.0 * cos_gamma * cos_gamma;
}

struct Light {
  ShCoefficients sh;
  indep::Vec3 dir;
  double e0 = 0;
};

// One lit texel (face, i, j) of value `value` on a cube of face 32, baked to SH order 3.
Light BakeLight(int face, int i, int j, float value) {
  Probe probe;
  probe.cube = CubeMap(32);
  for (int c = 0; c < 3; ++c)
    probe.cube.Texel(face, i, j)[c] = value * (1.0f + static_cast<float>(c));
  probe.layout = Layout::kCubeStack;
  probe.width = 32;
  probe.height = 192;
  probe.digest = "sha256:light";
  Executor executor(2);
  EngineContext context{.executor = executor, .identity = EngineIdentity{}};
  NullJobControl control;
  Job job;
  job.sh = ShJob{};
  job.sh->order = 3;
  BakeResult r = Bake(probe, job, context, control);
  Light light;
  light.sh = *r.sh;
  light.dir = indep::TexelDirection(face, i, j, 32);
  light.e0 = value * indep::TexelSolidAngle(i, j, 32);
  return light;
}

// Irradiance E(n) = pi * (E/pi form reconstructed), using the independent basis.
double Irradiance(const ShCoefficients& radiance, const indep::Vec3& n, int channel) {
  const ShCoefficients irr = ShIrradianceForm(radiance);
  const auto y = indep::ShBasis(n, 3);
  double e = 0;
  for (int k = 0; k < 9; ++k) e += irr.c[k][channel] * y[k];
  return kPi * e;
}

// A unit vector at angle gamma from `axis`, turned by `azimuth` about it.
indep::Vec3 AtAngle(const indep::Vec3& axis, double gamma, double azimuth) {
  const indep::Vec3 helper = std::abs(axis.x) < 0.9 ? indep::Vec3{1, 0, 0} : indep::Vec3{0, 1, 0};
  const double d = indep::Dot(helper, axis);
  const indep::Vec3 u =
      indep::Normalize({helper.x - d * axis.x, helper.y - d * axis.y, helper.z - d * axis.z});
  const indep::Vec3 v{axis.y * u.z - axis.z * u.y, axis.z * u.x - axis.x * u.z,
                      axis.x * u.y - axis.y * u.x};
  const double c = std::cos(gamma), s = std::sin(gamma);
  const double ca = std::cos(azimuth), sa = std::sin(azimuth);
  return indep::Normalize({c * axis.x + s * (ca * u.x + sa * v.x),
                           c * axis.y + s * (ca * u.y + sa * v.y),
                           c * axis.z + s * (ca * u.z + sa * v.z)});
}

TEST(ShDirectionalLight, Order3ReproducesTheClosedForm) {
  // Off-axis texels on three different faces, so every one of the nine basis functions is lit.
  for (const auto& [face, i, j] :
       {std::tuple{4, 5, 22}, std::tuple{2, 27, 9}, std::tuple{1, 13, 30}}) {
    const Light light = BakeLight(face, i, j, 1000.0f);
    for (int c = 0; c < 3; ++c) {
      const double e0 = light.e0 * (1.0 + c);
      for (int step = 0; step <= 36; ++step) {
        const double gamma = kPi * step / 36;
        for (double azimuth : {0.0, 1.1, 2.9, 4.4}) {
          const indep::Vec3 n = AtAngle(light.dir, gamma, azimuth);
          EXPECT_NEAR(Irradiance(light.sh, n, c) / e0, ClosedForm(std::cos(gamma)), 1e-12)
              << "face " << face << " gamma " << gamma << " azimuth " << azimuth;
        }
      }
    }
  }
}

TEST(ShDirectionalLight, PeakMinimumAndAntipode) {
  const Light light = BakeLight(4, 5, 22, 1000.0f);
  EXPECT_NEAR(Irradiance(light.sh, light.dir, 0) / light.e0, 1.0625, 1e-12);
  const indep::Vec3 anti{-light.dir.x, -light.dir.y, -light.dir.z};
  EXPECT_NEAR(Irradiance(light.sh, anti, 0) / light.e0, 0.0625, 1e-12);
  // Scan gamma in 0.01 degree steps for the minimum.
  double best = 1e9, best_gamma = 0;
  for (int s = 0; s <= 18000; ++s) {
    const double gamma = kPi * s / 18000;
    const double e = Irradiance(light.sh, AtAngle(light.dir, gamma, 0.7), 0) / light.e0;
    if (e < best) {
      best = e;
      best_gamma = gamma;
    }
  }
  EXPECT_NEAR(best, -19.0 / 480.0, 1e-9);  // -0.0396
  EXPECT_NEAR(best, -0.0396, 5e-5);        // the published four digits
  // The scan's step is 0.01 degrees; the published angle has one decimal.
  EXPECT_NEAR(best_gamma * 180 / kPi, std::acos(-8.0 / 15.0) * 180 / kPi, 0.011);
  EXPECT_NEAR(best_gamma * 180 / kPi, 122.2, 0.05);
}

}  // namespace
}  // namespace probebake::engine
