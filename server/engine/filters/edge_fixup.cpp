#include "engine/filters/edge_fixup.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <stdexcept>

#include "engine/base/errors.h"

namespace probebake::engine {

namespace {

// Face coordinates (sc, tc) of a point on `side` at along-edge coordinate u in [-1, 1],
// pushed `out` beyond the face border (out = 0: on the border).
void SidePoint(EdgeSide side, double u, double out, double* sc, double* tc) {
  switch (side) {
    case EdgeSide::kTop:
      *sc = u, *tc = -1.0 - out;
      break;
    case EdgeSide::kBottom:
      *sc = u, *tc = 1.0 + out;
      break;
    case EdgeSide::kLeft:
      *sc = -1.0 - out, *tc = u;
      break;
    case EdgeSide::kRight:
      *sc = 1.0 + out, *tc = u;
      break;
  }
}

// The side of a face nearest to face coordinates (sc, tc), and the along-edge coordinate there.
EdgeSide NearestSide(double sc, double tc, double* along) {
  const double d_top = tc + 1.0, d_bottom = 1.0 - tc, d_left = sc + 1.0, d_right = 1.0 - sc;
  const double m = std::min({d_top, d_bottom, d_left, d_right});
  if (m == d_top || m == d_bottom) {
    *along = sc;
    return m == d_top ? EdgeSide::kTop : EdgeSide::kBottom;
  }
  *along = tc;
  return m == d_left ? EdgeSide::kLeft : EdgeSide::kRight;
}

glm::dvec3 FaceAxis(int face) { return FaceCoordsToVector(face, 0.0, 0.0); }

void CheckSize(int size) {
  if (size < 1) throw EngineError(ErrorCode::kInternal, "edge fix-up: face size must be >= 1");
}

}  // namespace

std::array<CubeEdge, 12> BuildCubeEdges() {
  std::array<CubeEdge, 12> edges{};
  std::size_t n = 0;
  constexpr double kOut = 1e-6;
  for (int face = 0; face < kFaceCount; ++face) {
    for (int s = 0; s < 4; ++s) {
      const EdgeSide side = static_cast<EdgeSide>(s);
      // Two points just outside the side, at along-edge coordinates -1/2 and +1/2.
      double sc, tc, along0, along1;
      SidePoint(side, -0.5, kOut, &sc, &tc);
      const FaceCoords p0 = VectorToFaceCoords(FaceCoordsToVector(face, sc, tc));
      SidePoint(side, 0.5, kOut, &sc, &tc);
      const FaceCoords p1 = VectorToFaceCoords(FaceCoordsToVector(face, sc, tc));
      if (p0.face != p1.face || p0.face == face) {
        throw EngineError(ErrorCode::kInternal, "cube edge derivation: inconsistent face table");
      }
      const EdgeSide side_b = NearestSide(p0.sc, p0.tc, &along0);
      double unused;
      if (NearestSide(p1.sc, p1.tc, &unused) != side_b) {
        throw EngineError(ErrorCode::kInternal, "cube edge derivation: inconsistent sides");
      }
      NearestSide(p1.sc, p1.tc, &along1);
      if (p0.face < face) continue;  // found from the other face already
      CubeEdge e;
      e.face_a = face;
      e.side_a = side;
      e.face_b = p0.face;
      e.side_b = side_b;
      e.reversed = along1 < along0;
      if (n >= edges.size()) throw EngineError(ErrorCode::kInternal, "cube edge derivation: > 12");
      edges[n++] = e;
    }
  }
  if (n != edges.size()) throw EngineError(ErrorCode::kInternal, "cube edge derivation: < 12");
  return edges;
}

TexelAddress EdgeTexel(int face, EdgeSide side, int k, int depth, int size) {
  switch (side) {
    case EdgeSide::kTop:
      return {face, k, depth};
    case EdgeSide::kBottom:
      return {face, k, size - 1 - depth};
    case EdgeSide::kLeft:
      return {face, depth, k};
    case EdgeSide::kRight:
      return {face, size - 1 - depth, k};
  }
  return {face, 0, 0};
}

EdgeTexelPair PairAcrossEdge(const CubeEdge& edge, int k, int depth, int size) {
  return {EdgeTexel(edge.face_a, edge.side_a, k, depth, size),
          EdgeTexel(edge.face_b, edge.side_b, edge.reversed ? size - 1 - k : k, depth, size)};
}

std::array<std::array<FaceCorner, 3>, 8> BuildCubeCorners() {
  // Group the 24 face corners by the sign pattern of their direction (the cube corner).
  std::array<std::array<FaceCorner, 3>, 8> corners{};
  std::array<int, 8> count{};
  for (int face = 0; face < kFaceCount; ++face)
    for (int cj = 0; cj < 2; ++cj)
      for (int ci = 0; ci < 2; ++ci) {
        const glm::dvec3 d = FaceCoordsToVector(face, ci ? 1.0 : -1.0, cj ? 1.0 : -1.0);
        const int key = (d.x > 0 ? 1 : 0) | (d.y > 0 ? 2 : 0) | (d.z > 0 ? 4 : 0);
        if (count[key] >= 3) throw EngineError(ErrorCode::kInternal, "cube corner derivation");
        corners[key][count[key]++] = {face, ci, cj};
      }
  for (int c : count)
    if (c != 3) throw EngineError(ErrorCode::kInternal, "cube corner derivation");
  return corners;
}

// ----------------------------------- value-space fix-ups -----------------------------------

void ApplyEdgeFixup(CubeMap& level, EdgeFixup fixup, const EdgeFixupOptions& options) {
  if (fixup == EdgeFixup::kNone) return;
  const int s = level.size;
  CheckSize(s);
  if (s == 1) {
    double mean[3] = {0, 0, 0};
    for (int f = 0; f < kFaceCount; ++f)
      for (int c = 0; c < 3; ++c) mean[c] += level.Texel(f, 0, 0)[c] / 6.0;
    for (int f = 0; f < kFaceCount; ++f)
      for (int c = 0; c < 3; ++c) level.Texel(f, 0, 0)[c] = static_cast<float>(mean[c]);
    return;
  }
  if (fixup != EdgeFixup::kBlend && fixup != EdgeFixup::kBlend2) return;

  const CubeMap original = level;
  auto orig = [&](const TexelAddress& t, int c) {
    return static_cast<double>(original.Texel(t.face, t.i, t.j)[c]);
  };
  // Changes are accumulated from the original values, then added once.
  std::vector<double> delta(level.texels.size(), 0.0);
  auto add = [&](const TexelAddress& t, int c, double v) {
    delta[level.Index(t.face, t.i, t.j) + c] += v;
  };
  const std::array<CubeEdge, 12> edges = BuildCubeEdges();
  for (const CubeEdge& e : edges) {
    for (int k = 1; k + 1 < s; ++k) {
      const EdgeTexelPair p0 = PairAcrossEdge(e, k, 0, s);
      for (int c = 0; c < 3; ++c) {
        const double a0 = orig(p0.a, c), b0 = orig(p0.b, c), avg = 0.5 * (a0 + b0);
        add(p0.a, c, avg - a0);
        add(p0.b, c, avg - b0);
        // Depth 1 only where the texel has a single partner across an edge (k = 2 .. S-3); the
        // texels diagonally next to a cube corner (k = 1, S-2) lie on two edges and are kept.
        if (fixup == EdgeFixup::kBlend2 && k >= 2 && k + 2 < s) {
          const EdgeTexelPair p1 = PairAcrossEdge(e, k, 1, s);
          const double a1 = orig(p1.a, c), b1 = orig(p1.b, c);
          if (options.blend2 == Blend2Variant::kMirrorPair) {
            add(p1.a, c, 0.25 * (b1 - a1));
            add(p1.b, c, 0.25 * (a1 - b1));
          } else {
            add(p1.a, c, 0.5 * (avg - a1));
            add(p1.b, c, 0.5 * (avg - b1));
          }
        }
      }
    }
  }
  for (const auto& corner : BuildCubeCorners()) {
    for (int c = 0; c < 3; ++c) {
      double mean = 0.0;
      for (const FaceCorner& fc : corner) {
        mean += orig({fc.face, fc.ci * (s - 1), fc.cj * (s - 1)}, c) / 3.0;
      }
      for (const FaceCorner& fc : corner) {
        const TexelAddress t{fc.face, fc.ci * (s - 1), fc.cj * (s - 1)};
        add(t, c, mean - orig(t, c));
      }
    }
  }
  for (std::size_t k = 0; k < level.texels.size(); ++k) {
    level.texels[k] = static_cast<float>(static_cast<double>(original.texels[k]) + delta[k]);
  }
}

// ----------------------------------- bent ---------------------------------------------------

double CornerTexelAngle(int size) {
  CheckSize(size);
  const double u = 1.0 - 1.0 / size;
  const glm::dvec3 texel = glm::normalize(glm::dvec3(u, u, 1.0));
  const glm::dvec3 corner = glm::normalize(glm::dvec3(1.0, 1.0, 1.0));
  // atan2(|a x b|, a.b): accurate for small angles, unlike acos.
  return std::atan2(glm::length(glm::cross(texel, corner)), glm::dot(texel, corner));
}

double BentFraction(int size, const BentOptions& options) {
  CheckSize(size);
  const double w =
      std::clamp(1.0 - (std::log2(static_cast<double>(std::min(size, 128))) - 1.0) / 6.0, 0.0, 1.0);
  return options.fraction_small_radius +
         (options.fraction_large_radius - options.fraction_small_radius) * w;
}

double BentMaxAngle(int size, const BentOptions& options) {
  return BentFraction(size, options) * 2.0 * CornerTexelAngle(size);
}

glm::dvec3 BentTexelDirection(int face, int i, int j, int size, const BentOptions& options) {
  const glm::dvec3 d = TexelDirection(face, i, j, size);
  if (size < 2) return d;
  const double ti = std::abs(2.0 * i / (size - 1) - 1.0), tj = std::abs(2.0 * j / (size - 1) - 1.0);
  const double beta = std::max(ti, tj) * BentMaxAngle(size, options);
  const glm::dvec3 axis = FaceAxis(face);
  const glm::dvec3 perp = d - glm::dot(d, axis) * axis;
  const double len = glm::length(perp);
  if (!(len > 1e-12) || beta == 0.0) return d;  // the face centre (odd sizes): nothing to bend
  const glm::dvec3 e = perp / len;
  const double theta = std::atan2(len, glm::dot(d, axis)) + beta;
  return std::cos(theta) * axis + std::sin(theta) * e;
}

// ----------------------------------- warp ---------------------------------------------------

double WarpCoefficient(int size) {
  if (size < 2) throw EngineError(ErrorCode::kInternal, "warp: face size must be >= 2");
  const double n = size;
  return n * n / ((n - 1.0) * (n - 1.0) * (n - 1.0));
}

double WarpForward(double u, int size) { return WarpCoefficient(size) * u * u * u + u; }

double WarpInverse(double x, int size, int newton_steps) {
  const double a = WarpCoefficient(size);
  double u = x * (1.0 - 1.0 / size);
  const int steps = newton_steps < 0 ? 30 : newton_steps;
  for (int k = 0; k < steps; ++k) {
    const double du = (a * u * u * u + u - x) / (3.0 * a * u * u + 1.0);
    u -= du;
    if (newton_steps < 0 && std::abs(du) < 1e-15) break;
  }
  return u;
}

glm::dvec3 WarpTexelDirection(int face, int i, int j, int size) {
  if (size < 2) return TexelDirection(face, i, j, size);
  const double sc = 2.0 * (i + 0.5) / size - 1.0, tc = 2.0 * (j + 0.5) / size - 1.0;
  return glm::normalize(FaceCoordsToVector(face, WarpForward(sc, size), WarpForward(tc, size)));
}

std::vector<glm::dvec3> FixupFilterDirections(EdgeFixup fixup, int size,
                                              const EdgeFixupOptions& options) {
  CheckSize(size);
  if (fixup != EdgeFixup::kBent && fixup != EdgeFixup::kWarp) return CubeDirections(size);
  std::vector<glm::dvec3> dirs;
  dirs.reserve(std::size_t{6} * size * size);
  for (int f = 0; f < kFaceCount; ++f)
    for (int j = 0; j < size; ++j)
      for (int i = 0; i < size; ++i) {
        dirs.push_back(fixup == EdgeFixup::kBent ? BentTexelDirection(f, i, j, size, options.bent)
                                                 : WarpTexelDirection(f, i, j, size));
      }
  return dirs;
}

CubeMap ReferenceFilterCubeWithFixup(const SourceTexels& src, const ReferenceLobe& lobe, int size,
                                     EdgeFixup fixup, const EdgeFixupOptions& options,
                                     Executor& executor, JobControl& control,
                                     std::string_view stage_name, int stage, int stages) {
  CubeMap out(size);
  const std::vector<glm::dvec3> dirs = FixupFilterDirections(fixup, size, options);
  const std::size_t n = dirs.size();
  const std::size_t batches = std::min<std::size_t>(n, 64);
  for (std::size_t b = 0; b < batches; ++b) {
    control.Check();
    control.Progress(stage_name, stage, stages,
                     static_cast<double>(b) / static_cast<double>(batches));
    const std::size_t begin = n * b / batches, end = n * (b + 1) / batches;
    executor.ParallelFor(end - begin, 16, [&](std::size_t lo, std::size_t hi) {
      for (std::size_t t = begin + lo; t < begin + hi; ++t) {
        const auto v = ReferenceFilterAt(src, lobe, dirs[t]);
        for (int c = 0; c < 3; ++c) out.texels[t * 3 + c] = static_cast<float>(v[c]);
      }
    });
  }
  control.Check();
  ApplyEdgeFixup(out, fixup, options);
  return out;
}

FaceCoords FixupLookupCoords(EdgeFixup fixup, const glm::dvec3& d, int size, int newton_steps) {
  FaceCoords fc = VectorToFaceCoords(d);
  if (fixup == EdgeFixup::kWarp && size >= 2) {
    fc.sc = WarpInverse(fc.sc, size, newton_steps);
    fc.tc = WarpInverse(fc.tc, size, newton_steps);
  }
  return fc;
}

}  // namespace probebake::engine
