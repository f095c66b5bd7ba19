// Cube-map addressing: texel <-> direction and exact texel solid angles (CONVENTIONS.md, "Cube
// maps"). A CubeMap owns six square RGB float faces stored one after another in face order
// +X, -X, +Y, -Y, +Z, -Z, each row-major from the top row of the face image - exactly the canonical
// vertical stack file, so a CubeMap's texel array is that image's pixel array.
#pragma once

#include <array>
#include <cstddef>
#include <glm/vec3.hpp>
#include <span>
#include <vector>

namespace probebake::engine {

inline constexpr int kFaceCount = 6;
enum Face : int { kPosX = 0, kNegX = 1, kPosY = 2, kNegY = 3, kPosZ = 4, kNegZ = 5 };

struct CubeMap {
  int size = 0;               // face size S in texels
  std::vector<float> texels;  // 6 * S * S * 3 floats

  CubeMap() = default;
  explicit CubeMap(int face_size);

  std::size_t TexelCount() const { return std::size_t{6} * size * size; }
  std::size_t Index(int face, int i, int j) const {
    return ((static_cast<std::size_t>(face) * size + j) * size + i) * 3;
  }
  float* Texel(int face, int i, int j) { return &texels[Index(face, i, j)]; }
  const float* Texel(int face, int i, int j) const { return &texels[Index(face, i, j)]; }
};

// Direction (not normalised) of face coordinates sc, tc in [-1, 1] (CONVENTIONS' table).
glm::dvec3 FaceCoordsToVector(int face, double sc, double tc);

// Unit direction through the centre of texel (i, j) of a face of size S.
glm::dvec3 TexelDirection(int face, int i, int j, int size);

// The face a direction falls on and its face coordinates sc, tc in [-1, 1]. Ties between faces
// go to the first face in face order whose major axis wins (x, then y, then z).
struct FaceCoords {
  int face;
  double sc;
  double tc;
};
FaceCoords VectorToFaceCoords(const glm::dvec3& d);

// The texel of a face of size S that contains a direction (clamped to the face).
struct TexelAddress {
  int face;
  int i;
  int j;
};
TexelAddress VectorToTexel(const glm::dvec3& d, int size);

// A cube of face size `size` whose every texel copies the texel of `src` that contains
// `map(direction of its centre)` (nearest texel: no filtering). With the identity map and an
// integer ratio of sizes this replicates texels exactly; with a signed axis permutation (which
// maps texel centres onto texel centres) it re-orients a cube without resampling.
template <typename DirectionMap>
CubeMap GatherNearestTexels(const CubeMap& src, int size, DirectionMap map) {
  CubeMap out(size);
  for (int f = 0; f < kFaceCount; ++f) {
    for (int j = 0; j < size; ++j) {
      for (int i = 0; i < size; ++i) {
        const TexelAddress a = VectorToTexel(map(TexelDirection(f, i, j, size)), src.size);
        const float* s = src.Texel(a.face, a.i, a.j);
        float* d = out.Texel(f, i, j);
        d[0] = s[0];
        d[1] = s[1];
        d[2] = s[2];
      }
    }
  }
  return out;
}

// Exact solid angle of texel (i, j) of a face of size S (the same on every face):
// Omega = A(x0,y0) - A(x0,y1) - A(x1,y0) + A(x1,y1), A(x,y) = atan2(xy, sqrt(x^2+y^2+1)).
double TexelSolidAngle(int i, int j, int size);

// Solid angles of one face, row-major (S * S values); every face has the same table.
std::vector<double> FaceSolidAngles(int size);

// Unit directions of every texel of the cube, texel order of CubeMap (6 * S * S).
std::vector<glm::dvec3> CubeDirections(int size);

// A seamless bilinear lookup: per-face bilinear between texel centres, where a neighbour texel
// lies beyond the face edge it is the texel of the adjacent face containing the direction of that
// virtual texel centre (what seamless cube filtering fetches).
std::array<double, 3> SampleCubeSeamless(const CubeMap& level, const glm::dvec3& d);

// Solid-angle-weighted 2x2 reduction: each output texel is the Omega-weighted mean of its four
// children, so the integral of the map over every output texel is preserved. Needs an even size.
CubeMap DownsampleSolidAngle(const CubeMap& src);

// Solid-angle-weighted reduction to any face size that divides the source size.
CubeMap ReduceTo(const CubeMap& src, int size);

// The source mip pyramid: level 0 is the source, each next level is DownsampleSolidAngle of the
// previous one, down to 1x1 or to the first odd size.
std::vector<CubeMap> BuildMipPyramid(const CubeMap& src);

}  // namespace probebake::engine
