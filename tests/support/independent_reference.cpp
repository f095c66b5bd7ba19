#include "support/independent_reference.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace probebake::indep {

namespace {

constexpr double kPi = std::numbers::pi;

Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
Vec3 Sub(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 Scale(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double Length(const Vec3& a) { return std::sqrt(Dot(a, a)); }

// CONVENTIONS.md, "Cube maps": the direction (before normalising) of face coordinates sc, tc.
Vec3 FaceVector(int face, double sc, double tc) {
  switch (face) {
    case 0:
      return {1, -tc, -sc};  // +X
    case 1:
      return {-1, -tc, sc};  // -X
    case 2:
      return {sc, 1, tc};  // +Y
    case 3:
      return {sc, -1, -tc};  // -Y
    case 4:
      return {sc, -tc, 1};  // +Z
    case 5:
      return {-sc, -tc, -1};  // -Z
  }
  throw std::invalid_argument("face index out of range");
}

double CornerArea(double x, double y) { return std::atan2(x * y, std::sqrt(x * x + y * y + 1)); }

// Interior angle at vertex v of the spherical polygon with neighbours a and b: the angle between
// the great-circle tangents at v.
double InteriorAngle(const Vec3& v, const Vec3& a, const Vec3& b) {
  const Vec3 ta = Sub(a, Scale(v, Dot(a, v)));
  const Vec3 tb = Sub(b, Scale(v, Dot(b, v)));
  return std::atan2(Length(Cross(ta, tb)), Dot(ta, tb));
}

struct Source {
  std::vector<Vec3> dir;
  std::vector<double> omega;
  std::vector<Rgb> value;
};

Source Flatten(const Cube& c) {
  Source s;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < c.size; ++j)
      for (int i = 0; i < c.size; ++i) {
        s.dir.push_back(TexelDirection(f, i, j, c.size));
        s.omega.push_back(TexelSolidAngle(i, j, c.size));
        const double* v = c.At(f, i, j);
        s.value.push_back({v[0], v[1], v[2]});
      }
  return s;
}

double KernelValue(Kernel kernel, double param, const Vec3& r, const Vec3& l) {
  const double c = Dot(r, l);
  if (c <= 0) return 0.0;  // every kernel has the factor max(0, r.l)
  switch (kernel) {
    case Kernel::kIrradiance:
      return c / kPi;
    case Kernel::kPhong:
      return (param + 1) / (2 * kPi) * std::pow(c, param);
    case Kernel::kGgx: {
      const double a2 = param * param;
      const Vec3 h = Normalize({r.x + l.x, r.y + l.y, r.z + l.z});
      const double nh = Dot(r, h);
      const double q = nh * nh * (a2 - 1) + 1;
      return a2 / (kPi * q * q) * c;
    }
  }
  return 0.0;
}

Rgb FilterSource(const Source& s, Kernel kernel, double param, const Vec3& r) {
  double w_sum = 0;
  Rgb acc{0, 0, 0};
  for (std::size_t j = 0; j < s.dir.size(); ++j) {
    const double w = s.omega[j] * KernelValue(kernel, param, r, s.dir[j]);
    w_sum += w;
    for (int ch = 0; ch < 3; ++ch) acc[ch] += w * s.value[j][ch];
  }
  if (w_sum > 0) return {acc[0] / w_sum, acc[1] / w_sum, acc[2] / w_sum};
  std::size_t best = 0;
  for (std::size_t j = 1; j < s.dir.size(); ++j)
    if (Dot(r, s.dir[j]) > Dot(r, s.dir[best])) best = j;
  return s.value[best];
}

}  // namespace

double Dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 Normalize(const Vec3& v) { return Scale(v, 1.0 / Length(v)); }

Vec3 TexelDirection(int face, int i, int j, int size) {
  const double sc = 2.0 * (i + 0.5) / size - 1.0;
  const double tc = 2.0 * (j + 0.5) / size - 1.0;
  return Normalize(FaceVector(face, sc, tc));
}

double TexelSolidAngle(int i, int j, int size) {
  const double x0 = 2.0 * i / size - 1.0, x1 = 2.0 * (i + 1) / size - 1.0;
  const double y0 = 2.0 * j / size - 1.0, y1 = 2.0 * (j + 1) / size - 1.0;
  return CornerArea(x0, y0) - CornerArea(x0, y1) - CornerArea(x1, y0) + CornerArea(x1, y1);
}

double TexelSolidAngleGirard(int face, int i, int j, int size) {
  const double x0 = 2.0 * i / size - 1.0, x1 = 2.0 * (i + 1) / size - 1.0;
  const double y0 = 2.0 * j / size - 1.0, y1 = 2.0 * (j + 1) / size - 1.0;
  // Corners in order around the quadrilateral.
  const Vec3 c[4] = {Normalize(FaceVector(face, x0, y0)), Normalize(FaceVector(face, x1, y0)),
                     Normalize(FaceVector(face, x1, y1)), Normalize(FaceVector(face, x0, y1))};
  double angles = 0;
  for (int k = 0; k < 4; ++k) angles += InteriorAngle(c[k], c[(k + 3) % 4], c[(k + 1) % 4]);
  return angles - 2 * kPi;
}

Vec3 LatLongDirection(double x, double y, int width, int height) {
  const double phi = 2 * kPi * ((x + 0.5) / width - 0.5);
  const double theta = kPi * (y + 0.5) / height;
  return {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
}

std::vector<double> ShBasis(const Vec3& d, int order) {
  if (order < 1 || order > kMaxOrder) throw std::invalid_argument("ShBasis: order 1..4");
  const double x = d.x, y = d.y, z = d.z;
  const double all[16] = {
      // l = 0
      0.5 * std::sqrt(1 / kPi),
      // l = 1: m = -1, 0, 1
      std::sqrt(3 / (4 * kPi)) * y,
      std::sqrt(3 / (4 * kPi)) * z,
      std::sqrt(3 / (4 * kPi)) * x,
      // l = 2: m = -2 .. 2
      0.5 * std::sqrt(15 / kPi) * x * y,
      0.5 * std::sqrt(15 / kPi) * y * z,
      0.25 * std::sqrt(5 / kPi) * (3 * z * z - 1),
      0.5 * std::sqrt(15 / kPi) * x * z,
      0.25 * std::sqrt(15 / kPi) * (x * x - y * y),
      // l = 3: m = -3 .. 3
      0.25 * std::sqrt(35 / (2 * kPi)) * y * (3 * x * x - y * y),
      0.5 * std::sqrt(105 / kPi) * x * y * z,
      0.25 * std::sqrt(21 / (2 * kPi)) * y * (5 * z * z - 1),
      0.25 * std::sqrt(7 / kPi) * z * (5 * z * z - 3),
      0.25 * std::sqrt(21 / (2 * kPi)) * x * (5 * z * z - 1),
      0.25 * std::sqrt(105 / kPi) * z * (x * x - y * y),
      0.25 * std::sqrt(35 / (2 * kPi)) * x * (x * x - 3 * y * y),
  };
  return std::vector<double>(all, all + order * order);
}

double IrradianceBandFactor(int l) {
  static constexpr double kFactor[4] = {1.0, 2.0 / 3.0, 0.25, 0.0};
  if (l < 0 || l > 3) throw std::invalid_argument("IrradianceBandFactor: l 0..3");
  return kFactor[l];
}

std::vector<Rgb> ShProject(const Cube& src, int order) {
  std::vector<Rgb> out(static_cast<std::size_t>(order) * order, Rgb{0, 0, 0});
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < src.size; ++j)
      for (int i = 0; i < src.size; ++i) {
        const std::vector<double> y = ShBasis(TexelDirection(f, i, j, src.size), order);
        const double omega = TexelSolidAngle(i, j, src.size);
        const double* v = src.At(f, i, j);
        for (std::size_t k = 0; k < y.size(); ++k)
          for (int ch = 0; ch < 3; ++ch) out[k][ch] += v[ch] * y[k] * omega;
      }
  return out;
}

std::vector<Rgb> ShIrradianceForm(const std::vector<Rgb>& radiance) {
  std::vector<Rgb> out = radiance;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const int l = static_cast<int>(std::sqrt(static_cast<double>(k)));
    for (double& v : out[k]) v *= IrradianceBandFactor(l);
  }
  return out;
}

Rgb FilterAt(const Cube& src, Kernel kernel, double param, const Vec3& r) {
  return FilterSource(Flatten(src), kernel, param, r);
}

Cube Filter(const Cube& src, Kernel kernel, double param, int size) {
  const Source s = Flatten(src);
  Cube out(size);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        const Rgb v = FilterSource(s, kernel, param, TexelDirection(f, i, j, size));
        for (int ch = 0; ch < 3; ++ch) out.At(f, i, j)[ch] = v[ch];
      }
  return out;
}

Cube Mirror(const Cube& src, int size) {
  if (size <= 0 || src.size % size != 0) throw std::invalid_argument("Mirror: size must divide");
  const int k = src.size / size;
  Cube out(size);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        double w_sum = 0;
        Rgb acc{0, 0, 0};
        for (int sj = j * k; sj < (j + 1) * k; ++sj)
          for (int si = i * k; si < (i + 1) * k; ++si) {
            const double w = TexelSolidAngle(si, sj, src.size);
            w_sum += w;
            for (int ch = 0; ch < 3; ++ch) acc[ch] += w * src.At(f, si, sj)[ch];
          }
        for (int ch = 0; ch < 3; ++ch) out.At(f, i, j)[ch] = acc[ch] / w_sum;
      }
  return out;
}

}  // namespace probebake::indep
