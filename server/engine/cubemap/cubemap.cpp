#include "engine/cubemap/cubemap.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <stdexcept>

namespace probebake::engine {

CubeMap::CubeMap(int face_size)
    : size(face_size), texels(std::size_t{6} * face_size * face_size * 3, 0.0f) {}

glm::dvec3 FaceCoordsToVector(int face, double sc, double tc) {
  switch (face) {
    case kPosX:
      return {1.0, -tc, -sc};
    case kNegX:
      return {-1.0, -tc, sc};
    case kPosY:
      return {sc, 1.0, tc};
    case kNegY:
      return {sc, -1.0, -tc};
    case kPosZ:
      return {sc, -tc, 1.0};
    default:
      return {-sc, -tc, -1.0};
  }
}

glm::dvec3 TexelDirection(int face, int i, int j, int size) {
  const double sc = 2.0 * (i + 0.5) / size - 1.0;
  const double tc = 2.0 * (j + 0.5) / size - 1.0;
  return glm::normalize(FaceCoordsToVector(face, sc, tc));
}

FaceCoords VectorToFaceCoords(const glm::dvec3& d) {
  const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  // Inverse of the table in FaceCoordsToVector: divide by the major component.
  if (ax >= ay && ax >= az) {
    if (d.x >= 0) return {kPosX, -d.z / ax, -d.y / ax};
    return {kNegX, d.z / ax, -d.y / ax};
  }
  if (ay >= az) {
    if (d.y >= 0) return {kPosY, d.x / ay, d.z / ay};
    return {kNegY, d.x / ay, -d.z / ay};
  }
  if (d.z >= 0) return {kPosZ, d.x / az, -d.y / az};
  return {kNegZ, -d.x / az, -d.y / az};
}

TexelAddress VectorToTexel(const glm::dvec3& d, int size) {
  const FaceCoords fc = VectorToFaceCoords(d);
  const int i = std::clamp(static_cast<int>(std::floor((fc.sc + 1.0) * 0.5 * size)), 0, size - 1);
  const int j = std::clamp(static_cast<int>(std::floor((fc.tc + 1.0) * 0.5 * size)), 0, size - 1);
  return {fc.face, i, j};
}

namespace {
double AreaElement(double x, double y) { return std::atan2(x * y, std::sqrt(x * x + y * y + 1.0)); }
}  // namespace

double TexelSolidAngle(int i, int j, int size) {
  const double x0 = -1.0 + 2.0 * i / size, x1 = -1.0 + 2.0 * (i + 1) / size;
  const double y0 = -1.0 + 2.0 * j / size, y1 = -1.0 + 2.0 * (j + 1) / size;
  return AreaElement(x0, y0) - AreaElement(x0, y1) - AreaElement(x1, y0) + AreaElement(x1, y1);
}

std::vector<double> FaceSolidAngles(int size) {
  // TexelSolidAngle from the (size + 1)^2 corner terms, each computed once (the same values in
  // the same order, so the same bits).
  const std::size_t w = static_cast<std::size_t>(size) + 1;
  std::vector<double> corner(w * w);
  for (int j = 0; j <= size; ++j)
    for (int i = 0; i <= size; ++i)
      corner[j * w + i] = AreaElement(-1.0 + 2.0 * i / size, -1.0 + 2.0 * j / size);
  std::vector<double> table(static_cast<std::size_t>(size) * size);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const double* a = &corner[j * w + i];
      table[static_cast<std::size_t>(j) * size + i] = a[0] - a[w] - a[1] + a[w + 1];
    }
  return table;
}

std::vector<glm::dvec3> CubeDirections(int size) {
  std::vector<glm::dvec3> dirs;
  dirs.reserve(std::size_t{6} * size * size);
  for (int f = 0; f < kFaceCount; ++f)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) dirs.push_back(TexelDirection(f, i, j, size));
  return dirs;
}

CubeMap ReduceTo(const CubeMap& src, int size) {
  if (size <= 0 || src.size % size != 0) {
    throw std::invalid_argument("ReduceTo: face size must divide the source face size");
  }
  if (size == src.size) return src;
  const int k = src.size / size;
  const std::vector<double> omega = FaceSolidAngles(src.size);
  CubeMap out(size);
  for (int f = 0; f < kFaceCount; ++f) {
    for (int j = 0; j < size; ++j) {
      for (int i = 0; i < size; ++i) {
        double acc[3] = {0, 0, 0}, wsum = 0;
        for (int dj = 0; dj < k; ++dj) {
          for (int di = 0; di < k; ++di) {
            const int si = i * k + di, sj = j * k + dj;
            const double w = omega[static_cast<std::size_t>(sj) * src.size + si];
            const float* t = src.Texel(f, si, sj);
            for (int c = 0; c < 3; ++c) acc[c] += w * t[c];
            wsum += w;
          }
        }
        float* o = out.Texel(f, i, j);
        for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(acc[c] / wsum);
      }
    }
  }
  return out;
}

CubeMap DownsampleSolidAngle(const CubeMap& src) {
  if (src.size < 2 || src.size % 2 != 0) {
    throw std::invalid_argument("DownsampleSolidAngle: face size must be even");
  }
  return ReduceTo(src, src.size / 2);
}

std::vector<CubeMap> BuildMipPyramid(const CubeMap& src) {
  std::vector<CubeMap> levels;
  levels.push_back(src);
  while (levels.back().size > 1 && levels.back().size % 2 == 0) {
    levels.push_back(DownsampleSolidAngle(levels.back()));
  }
  return levels;
}

std::array<double, 3> SampleCubeSeamless(const CubeMap& level, const glm::dvec3& d) {
  const int s = level.size;
  const FaceCoords fc = VectorToFaceCoords(d);
  const double x = (fc.sc + 1.0) * 0.5 * s - 0.5;
  const double y = (fc.tc + 1.0) * 0.5 * s - 0.5;
  const int i0 = static_cast<int>(std::floor(x)), j0 = static_cast<int>(std::floor(y));
  const double fx = x - i0, fy = y - j0;
  std::array<double, 3> out{0.0, 0.0, 0.0};
  for (int dj = 0; dj <= 1; ++dj) {
    for (int di = 0; di <= 1; ++di) {
      const double w = (di ? fx : 1.0 - fx) * (dj ? fy : 1.0 - fy);
      if (w == 0.0) continue;
      const int i = i0 + di, j = j0 + dj;
      const float* texel;
      if (i >= 0 && i < s && j >= 0 && j < s) {
        texel = level.Texel(fc.face, i, j);
      } else {
        // The virtual texel centre beyond the edge, on the adjacent face.
        const glm::dvec3 v =
            FaceCoordsToVector(fc.face, 2.0 * (i + 0.5) / s - 1.0, 2.0 * (j + 0.5) / s - 1.0);
        const TexelAddress a = VectorToTexel(v, s);
        texel = level.Texel(a.face, a.i, a.j);
      }
      for (int c = 0; c < 3; ++c) out[c] += w * texel[c];
    }
  }
  return out;
}

}  // namespace probebake::engine
