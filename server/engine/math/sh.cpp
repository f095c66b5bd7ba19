#include "engine/math/sh.h"

#include <cmath>
#include <numbers>

namespace probebake::engine {

// Y_lm = N_lm * P_l^|m|(z) * { sqrt2 cos(m phi) (m > 0), 1 (m = 0), sqrt2 sin(|m| phi) (m < 0) }
// with N_lm = sqrt((2l+1)/(4pi) * (l-|m|)!/(l+|m|)!) and P_l^m without the (-1)^m phase.
// sin^m(theta) cos(m phi) = Re (x + iy)^m and sin^m(theta) sin(m phi) = Im (x + iy)^m, so we
// evaluate the "reduced" Legendre functions Q_l^m(z) = P_l^m(z) / sin^m(theta):
//   Q_m^m = (2m-1)!!,  Q_{m+1}^m = (2m+1) z Q_m^m,
//   Q_l^m = ((2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m) / (l-m).
void EvalShBasis(const glm::dvec3& d, int order, std::span<double> out) {
  const double x = d.x, y = d.y, z = d.z;
  double q[kMaxShOrder + 1][kMaxShOrder + 1];
  for (int m = 0; m < order; ++m) {
    double qmm = 1.0;
    for (int k = 1; k <= m; ++k) qmm *= (2.0 * k - 1.0);
    q[m][m] = qmm;
    if (m + 1 < order) q[m + 1][m] = (2.0 * m + 1.0) * z * qmm;
    for (int l = m + 2; l < order; ++l) {
      q[l][m] = ((2.0 * l - 1.0) * z * q[l - 1][m] - (l + m - 1.0) * q[l - 2][m]) / (l - m);
    }
  }
  double re[kMaxShOrder + 1], im[kMaxShOrder + 1];
  re[0] = 1.0;
  im[0] = 0.0;
  for (int m = 1; m < order; ++m) {
    re[m] = re[m - 1] * x - im[m - 1] * y;
    im[m] = re[m - 1] * y + im[m - 1] * x;
  }
  for (int l = 0; l < order; ++l) {
    for (int m = 0; m <= l; ++m) {
      double ratio = 1.0;  // (l-m)!/(l+m)!
      for (int k = l - m + 1; k <= l + m; ++k) ratio /= k;
      const double n = std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi) * ratio);
      if (m == 0) {
        out[l * (l + 1)] = n * q[l][0];
      } else {
        out[l * (l + 1) + m] = std::numbers::sqrt2 * n * q[l][m] * re[m];
        out[l * (l + 1) - m] = std::numbers::sqrt2 * n * q[l][m] * im[m];
      }
    }
  }
}

double CosineLobeBandFactor(int l) {
  const double pi = std::numbers::pi;
  if (l == 0) return pi;
  if (l == 1) return 2.0 * pi / 3.0;
  if (l % 2 == 1) return 0.0;
  // A_l = 2pi (-1)^(l/2 - 1) / ((l+2)(l-1)) * l! / (2^l ((l/2)!)^2)
  double binom = 1.0;  // l! / ((l/2)!)^2 / 2^l, computed as a product to stay in range
  for (int k = 1; k <= l / 2; ++k) binom *= static_cast<double>(l / 2 + k) / k / 4.0;
  const double sign = ((l / 2 - 1) % 2 == 0) ? 1.0 : -1.0;
  return 2.0 * pi * sign / ((l + 2.0) * (l - 1.0)) * binom;
}

double ShWindowFactor(ShWindow window, double width, int l) {
  if (window == ShWindow::kNone || l == 0) return 1.0;
  if (l >= width) return 0.0;
  const double t = std::numbers::pi * l / width;
  if (window == ShWindow::kHanning) return 0.5 * (1.0 + std::cos(t));
  return std::sin(t) / t;
}

ShCoefficients ShIrradianceForm(const ShCoefficients& radiance) {
  ShCoefficients out = radiance;
  for (int l = 0; l < radiance.order; ++l) {
    const double f = CosineLobeBandFactor(l) / std::numbers::pi;
    for (int m = -l; m <= l; ++m)
      for (double& v : out.c[l * (l + 1) + m]) v *= f;
  }
  return out;
}

std::array<double, 3> EvalSh(const ShCoefficients& sh, const glm::dvec3& d) {
  double basis[ShCount(kMaxShOrder)];
  EvalShBasis(d, sh.order, basis);
  std::array<double, 3> r{0, 0, 0};
  for (int k = 0; k < ShCount(sh.order); ++k)
    for (int c = 0; c < 3; ++c) r[c] += sh.c[k][c] * basis[k];
  return r;
}

}  // namespace probebake::engine
