// An independent float64 brute-force implementation of CONVENTIONS.md, written from that document
// alone: it includes no engine header and shares no code with server/engine/, so a test that
// compares the engine with it compares two readings of the contract. It favours the plainest
// form of every formula over speed or accuracy tricks: the direction table is CONVENTIONS' table
// typed in again, kernels are pow(max(0, c), p) and the GGX D of h = normalize(r + l), the SH basis
// is the explicit polynomial table for l <= 3.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace probebake::indep {

struct Vec3 {
  double x = 0, y = 0, z = 0;
};
double Dot(const Vec3& a, const Vec3& b);
Vec3 Normalize(const Vec3& v);

// A cube in float64: faces +X, -X, +Y, -Y, +Z, -Z, each row-major from the top row of the face
// image, RGB (the texel order of the canonical vertical stack).
struct Cube {
  int size = 0;
  std::vector<double> rgb;  // 6 * size * size * 3
  Cube() = default;
  explicit Cube(int s) : size(s), rgb(std::size_t{6} * s * s * 3, 0.0) {}
  std::size_t Offset(int face, int i, int j) const {
    return ((static_cast<std::size_t>(face) * size + j) * size + i) * 3;
  }
  double* At(int face, int i, int j) { return &rgb[Offset(face, i, j)]; }
  const double* At(int face, int i, int j) const { return &rgb[Offset(face, i, j)]; }
};

// The direction through the centre of texel (i, j) of `face` (CONVENTIONS' table), normalised.
Vec3 TexelDirection(int face, int i, int j, int size);

// Exact texel solid angle, corner form: A(x0,y0) - A(x0,y1) - A(x1,y0) + A(x1,y1),
// A(x, y) = atan2(xy, sqrt(x^2 + y^2 + 1)).
double TexelSolidAngle(int i, int j, int size);

// The same solid angle by Girard's theorem: the sum of the spherical quadrilateral's interior
// angles minus 2 pi, on the normalised corner directions of texel (i, j) of `face`.
double TexelSolidAngleGirard(int face, int i, int j, int size);

// The direction of pixel (x, y) of a W x H lat-long image, row 0 at the top: x and y are pixel
// indices (the +0.5 to the pixel centre is added inside; fractional values address sub-pixels).
Vec3 LatLongDirection(double x, double y, int width, int height);

// Real orthonormal SH without the Condon-Shortley phase, order <= 4 (l <= 3), written as the
// explicit polynomials of x, y, z; coefficient order 00, 1-1, 10, 11, 2-2, ...
inline constexpr int kMaxOrder = 4;
std::vector<double> ShBasis(const Vec3& d, int order);

// The factor that turns radiance coefficients of band l into the irradiance form E/pi:
// A_l / pi = 1, 2/3, 1/4, 0 for l = 0..3 (Ramamoorthi & Hanrahan 2001).
double IrradianceBandFactor(int l);

using Rgb = std::array<double, 3>;

// L_lm = sum_j L_j Y_lm(omega_j) Omega_j over every source texel.
std::vector<Rgb> ShProject(const Cube& src, int order);
// Each coefficient of band l times IrradianceBandFactor(l).
std::vector<Rgb> ShIrradianceForm(const std::vector<Rgb>& radiance);

enum class Kernel { kIrradiance, kPhong, kGgx };

// out(r) = sum_j L_j w_j / sum_j w_j, w_j = Omega_j K(r, omega_j), with
//   irradiance  K = (1/pi) max(0, r.l)
//   phong(p)    K = (p+1)/(2 pi) max(0, r.l)^p
//   ggx(alpha)  K = D(h) max(0, r.l), h = normalize(r + l), D =
//   alpha^2/(pi((r.h)^2(alpha^2-1)+1)^2)
// for every texel centre r of an output cube of face size `size`. If every weight is 0, the
// output is the source texel nearest to r. `param` is p (phong) or alpha (ggx).
Cube Filter(const Cube& src, Kernel kernel, double param, int size);
Rgb FilterAt(const Cube& src, Kernel kernel, double param, const Vec3& r);

// The mirror level at face size `size` (dividing the source size): each texel the solid-angle-
// weighted mean of the source texels it covers; at the source size, the source itself.
Cube Mirror(const Cube& src, int size);

}  // namespace probebake::indep
