// Real spherical harmonics (CONVENTIONS.md, "SH"): orthonormal, positive sign (no Condon-Shortley
// phase), index k = l(l+1) + m, so the order is 00, 1-1, 10, 11, 2-2, ... with Y1-1 ~ y, Y10 ~ z,
// Y11 ~ x. `order` counts bands: order 3 has l <= 2 and 9 coefficients.
#pragma once

#include <array>
#include <glm/vec3.hpp>
#include <span>
#include <vector>

namespace probebake::engine {

inline constexpr int kMaxShOrder = 8;

inline constexpr int ShCount(int order) { return order * order; }

// Evaluates Y_k(d) for every k < order^2 into out (d must be unit length). Stable recurrences on
// the associated Legendre functions in z and on (x + iy)^m, so no angle is ever computed.
void EvalShBasis(const glm::dvec3& d, int order, std::span<double> out);

// Cosine-lobe convolution factor A_l = 2 pi * integral of max(0,cos) P_l (Ramamoorthi & Hanrahan
// 2001): A0 = pi, A1 = 2pi/3, A2 = pi/4, A3 = 0, A4 = -pi/24, odd l > 1: 0.
double CosineLobeBandFactor(int l);

// Per-band ringing windows (Sloan 2008, "Stupid SH Tricks"), width W in bands:
// hanning w_l = (1 + cos(pi l / W)) / 2 for l < W else 0; lanczos w_l = sinc(pi l / W) for l < W.
enum class ShWindow { kNone, kHanning, kLanczos };
double ShWindowFactor(ShWindow window, double width, int l);

// RGB coefficients, ShCount(order) triples.
struct ShCoefficients {
  int order = 0;
  std::vector<std::array<double, 3>> c;
};

// The irradiance form E/pi: coefficient (l, m) times A_l / pi (a white Lambertian surface's
// radiance when reconstructed with the same basis).
ShCoefficients ShIrradianceForm(const ShCoefficients& radiance);

// Reconstructs sum_k c_k Y_k(d).
std::array<double, 3> EvalSh(const ShCoefficients& sh, const glm::dvec3& d);

}  // namespace probebake::engine
