// Edge fix-ups: the derived cube topology, the value blends, and the bent / warp directions.
#include "engine/filters/edge_fixup.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <numbers>
#include <random>
#include <set>

namespace probebake::engine {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double Angle(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

glm::dvec3 Dir(const TexelAddress& t, int size) { return TexelDirection(t.face, t.i, t.j, size); }

CubeMap RandomCube(int size, unsigned seed) {
  CubeMap cube(size);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.1f, 2.0f);
  for (float& v : cube.texels) v = u(rng);
  return cube;
}

TEST(CubeTopology, TwelveEdgesCoverEveryFaceSideOnce) {
  const auto edges = BuildCubeEdges();
  std::set<std::pair<int, int>> sides;
  for (const CubeEdge& e : edges) {
    EXPECT_LT(e.face_a, e.face_b);
    EXPECT_TRUE(sides.insert({e.face_a, static_cast<int>(e.side_a)}).second);
    EXPECT_TRUE(sides.insert({e.face_b, static_cast<int>(e.side_b)}).second);
    // Opposite faces (+X/-X, ...) never share an edge.
    EXPECT_NE(e.face_a / 2, e.face_b / 2);
  }
  EXPECT_EQ(sides.size(), 24u);
}

TEST(CubeTopology, PairedTexelsAreMutualNearestNeighbours) {
  // A texel centre lies half a texel from the border and a texel spans at most 2/S radians (at
  // the face centre), so a correct pair is at most 2/S apart; and b must be the texel of face B
  // closest to a (and vice versa), which a wrong orientation or reversal would break.
  for (int size : {1, 2, 3, 5, 16}) {
    for (const CubeEdge& e : BuildCubeEdges()) {
      for (int k = 0; k < size; ++k) {
        const EdgeTexelPair p = PairAcrossEdge(e, k, 0, size);
        const glm::dvec3 da = Dir(p.a, size), db = Dir(p.b, size);
        EXPECT_LE(Angle(da, db), 2.0 / size + 1e-12);
        for (int j = 0; j < size; ++j)
          for (int i = 0; i < size; ++i) {
            if (!(i == p.b.i && j == p.b.j)) {
              EXPECT_LT(Angle(da, db), Angle(da, TexelDirection(p.b.face, i, j, size)) + 1e-12);
            }
            if (!(i == p.a.i && j == p.a.j)) {
              EXPECT_LT(Angle(db, da), Angle(db, TexelDirection(p.a.face, i, j, size)) + 1e-12);
            }
          }
        if (size >= 2) {
          // Depth 1 mirrors depth 0: both texels equally far from the shared edge, so the
          // pair's directions are symmetric about the edge plane and equidistant from the pair
          // at depth 0.
          const EdgeTexelPair q = PairAcrossEdge(e, k, 1, size);
          EXPECT_NEAR(Angle(Dir(q.a, size), da), Angle(Dir(q.b, size), db), 1e-12);
        }
      }
    }
  }
}

TEST(CubeTopology, CornersGroupThreeTexelsAroundEachCubeCorner) {
  const int size = 4;
  for (const auto& corner : BuildCubeCorners()) {
    std::set<int> faces;
    glm::dvec3 mean(0.0);
    for (const FaceCorner& fc : corner) {
      faces.insert(fc.face);
      mean += Dir({fc.face, fc.ci * (size - 1), fc.cj * (size - 1)}, size);
    }
    EXPECT_EQ(faces.size(), 3u);
    // All three lie within A_c of the cube corner (the corner texel's angle to it).
    const glm::dvec3 c = glm::normalize(mean);
    for (const FaceCorner& fc : corner) {
      EXPECT_NEAR(Angle(Dir({fc.face, fc.ci * (size - 1), fc.cj * (size - 1)}, size), c),
                  CornerTexelAngle(size), 1e-12);
    }
  }
}

TEST(EdgeFixup, BlendMakesPairsEqualAndKeepsInterior) {
  for (int size : {2, 3, 8}) {
    const CubeMap before = RandomCube(size, 7);
    CubeMap after = before;
    ApplyEdgeFixup(after, EdgeFixup::kBlend);
    for (const CubeEdge& e : BuildCubeEdges())
      for (int k = 0; k < size; ++k) {
        const EdgeTexelPair p = PairAcrossEdge(e, k, 0, size);
        for (int c = 0; c < 3; ++c) {
          EXPECT_EQ(after.Texel(p.a.face, p.a.i, p.a.j)[c], after.Texel(p.b.face, p.b.i, p.b.j)[c]);
          if (k > 0 && k + 1 < size) {  // pair mean kept (corners: the 3-texel mean, below)
            const double mean = 0.5 * (before.Texel(p.a.face, p.a.i, p.a.j)[c] +
                                       before.Texel(p.b.face, p.b.i, p.b.j)[c]);
            EXPECT_NEAR(after.Texel(p.a.face, p.a.i, p.a.j)[c], mean, 1e-6);
          }
        }
      }
    for (const auto& corner : BuildCubeCorners())
      for (int c = 0; c < 3; ++c) {
        double mean = 0;
        for (const FaceCorner& fc : corner)
          mean += before.Texel(fc.face, fc.ci * (size - 1), fc.cj * (size - 1))[c] / 3.0;
        for (const FaceCorner& fc : corner)
          EXPECT_NEAR(after.Texel(fc.face, fc.ci * (size - 1), fc.cj * (size - 1))[c], mean, 1e-6);
      }
    for (int f = 0; f < 6; ++f)
      for (int j = 1; j + 1 < size; ++j)
        for (int i = 1; i + 1 < size; ++i)
          for (int c = 0; c < 3; ++c) EXPECT_EQ(after.Texel(f, i, j)[c], before.Texel(f, i, j)[c]);
  }
}

TEST(EdgeFixup, OneByOneAveragesSixFacesAndConstantsStayExact) {
  CubeMap one = RandomCube(1, 3);
  double mean = 0;
  for (int f = 0; f < 6; ++f) mean += one.Texel(f, 0, 0)[1] / 6.0;
  ApplyEdgeFixup(one, EdgeFixup::kWarp);
  for (int f = 0; f < 6; ++f) EXPECT_NEAR(one.Texel(f, 0, 0)[1], mean, 1e-6);
  for (EdgeFixup fix : {EdgeFixup::kBlend, EdgeFixup::kBlend2}) {
    for (Blend2Variant v : {Blend2Variant::kMirrorPair, Blend2Variant::kAverageLinear}) {
      CubeMap c(6);
      std::fill(c.texels.begin(), c.texels.end(), 0.7f);
      ApplyEdgeFixup(c, fix, {v, kBentModifiedCubeMapGen});
      for (float t : c.texels) EXPECT_EQ(t, 0.7f);
    }
  }
}

TEST(EdgeFixup, Blend2DepthOneWeights) {
  const int size = 8, k = 4;  // away from the corners: one edge touches the depth-1 texel
  const CubeMap before = RandomCube(size, 11);
  const CubeEdge e = BuildCubeEdges()[5];
  const EdgeTexelPair p0 = PairAcrossEdge(e, k, 0, size), p1 = PairAcrossEdge(e, k, 1, size);
  auto v = [&](const CubeMap& m, const TexelAddress& t) { return m.Texel(t.face, t.i, t.j)[0]; };
  CubeMap mirror = before, linear = before;
  ApplyEdgeFixup(mirror, EdgeFixup::kBlend2, {Blend2Variant::kMirrorPair, {}});
  ApplyEdgeFixup(linear, EdgeFixup::kBlend2, {Blend2Variant::kAverageLinear, {}});
  EXPECT_NEAR(v(mirror, p1.a), 0.75 * v(before, p1.a) + 0.25 * v(before, p1.b), 1e-6);
  EXPECT_NEAR(v(mirror, p1.b), 0.75 * v(before, p1.b) + 0.25 * v(before, p1.a), 1e-6);
  EXPECT_NEAR(v(linear, p1.a),
              0.5 * v(before, p1.a) + 0.25 * v(before, p0.a) + 0.25 * v(before, p0.b), 1e-6);
  EXPECT_EQ(v(mirror, p0.a), v(mirror, p0.b));
  // Below 4 texels blend2 is blend (width min(2, S/2)).
  for (int small : {2, 3}) {
    CubeMap a = RandomCube(small, 5), b = a;
    ApplyEdgeFixup(a, EdgeFixup::kBlend2);
    ApplyEdgeFixup(b, EdgeFixup::kBlend);
    EXPECT_EQ(a.texels, b.texels);
  }
}

TEST(EdgeFixup, Blend2SlopeJumpIdentities) {
  // (a0' - a1') - (b1' - b0') = a0' + b0' - a1' - b1' at positions with one partner: unchanged
  // by blend and by the mirror pair (which keep a0 + b0 and a1 + b1), halved by AVERAGE_LINEAR.
  const int size = 10;
  const CubeMap before = RandomCube(size, 21);
  CubeMap blend = before, mirror = before, linear = before;
  ApplyEdgeFixup(blend, EdgeFixup::kBlend);
  ApplyEdgeFixup(mirror, EdgeFixup::kBlend2, {Blend2Variant::kMirrorPair, {}});
  ApplyEdgeFixup(linear, EdgeFixup::kBlend2, {Blend2Variant::kAverageLinear, {}});
  auto jump = [&](const CubeMap& m, const CubeEdge& e, int k) {
    const EdgeTexelPair p0 = PairAcrossEdge(e, k, 0, size), p1 = PairAcrossEdge(e, k, 1, size);
    auto v = [&](const TexelAddress& t) {
      return static_cast<double>(m.Texel(t.face, t.i, t.j)[2]);
    };
    return (v(p0.a) - v(p1.a)) - (v(p1.b) - v(p0.b));
  };
  for (const CubeEdge& e : BuildCubeEdges())
    for (int k = 2; k + 2 < size; ++k) {
      const double j = jump(before, e, k);
      EXPECT_NEAR(jump(blend, e, k), j, 1e-5);
      EXPECT_NEAR(jump(mirror, e, k), j, 1e-5);
      EXPECT_NEAR(jump(linear, e, k), 0.5 * j, 1e-5);
    }
}

TEST(EdgeFixup, BentAnglesMatchModifiedCubeMapGen) {
  // docs/formulas.md 7.2 table: A_c and ModifiedCubeMapGen's max beta (degrees, printed to 3-4
  // significant digits; half a unit of the last digit allowed).
  struct Row {
    int n;
    double a_c, beta, tol;
  };
  for (const Row& r : {Row{128, 0.212, 0.106, 5e-4}, Row{16, 1.761, 1.321, 5e-4},
                       Row{8, 3.678, 3.065, 5e-4}, Row{2, 19.47, 19.47, 5e-3}}) {
    EXPECT_NEAR(CornerTexelAngle(r.n) / kDeg, r.a_c, r.tol) << r.n;
    EXPECT_NEAR(BentMaxAngle(r.n, kBentModifiedCubeMapGen) / kDeg, r.beta, r.tol) << r.n;
    EXPECT_NEAR(BentMaxAngle(r.n, kBentTriAce), 2.0 * BentMaxAngle(r.n, kBentModifiedCubeMapGen),
                1e-15);
  }
}

TEST(EdgeFixup, BentDirections) {
  // 50 % of the target angle 2 A_c is A_c: the corner texel lands exactly on the cube corner
  // (tri-Ace's preset at S >= 128, ModifiedCubeMapGen's at S = 2).
  const glm::dvec3 corner = glm::normalize(FaceCoordsToVector(kPosZ, 1.0, 1.0));
  EXPECT_NEAR(Angle(BentTexelDirection(kPosZ, 127, 127, 128, kBentTriAce), corner), 0.0, 1e-12);
  EXPECT_NEAR(Angle(BentTexelDirection(kPosZ, 1, 1, 2, kBentModifiedCubeMapGen), corner), 0.0,
              1e-12);
  // The centre texel of an odd face is not moved; an edge texel moves by beta_max, away from the
  // axis, staying on its great circle through the axis.
  EXPECT_EQ(BentTexelDirection(kNegY, 3, 3, 7, kBentTriAce), TexelDirection(kNegY, 3, 3, 7));
  const glm::dvec3 axis = FaceCoordsToVector(kNegY, 0, 0);
  const glm::dvec3 d = TexelDirection(kNegY, 6, 2, 7),
                   b = BentTexelDirection(kNegY, 6, 2, 7, kBentTriAce);
  EXPECT_NEAR(Angle(b, axis) - Angle(d, axis), BentMaxAngle(7, kBentTriAce), 1e-12);
  EXPECT_NEAR(glm::dot(glm::cross(axis, d), b), 0.0, 1e-12);
  // The bend is proportional to t: texel (3, 4) of a 7-texel face has t = |2*4/6 - 1| = 1/3.
  const glm::dvec3 d2 = TexelDirection(kNegY, 3, 4, 7);
  const glm::dvec3 b2 = BentTexelDirection(kNegY, 3, 4, 7, kBentTriAce);
  EXPECT_NEAR(Angle(b2, axis) - Angle(d2, axis), BentMaxAngle(7, kBentTriAce) / 3.0, 1e-12);
}

TEST(EdgeFixup, WarpMapsEdgeTexelsOntoTheEdge) {
  for (int size = 2; size <= 64; ++size) {
    EXPECT_NEAR(WarpForward(1.0 - 1.0 / size, size), 1.0, 1e-12) << size;
    EXPECT_NEAR(WarpForward(-(1.0 - 1.0 / size), size), -1.0, 1e-12) << size;
  }
  // So paired edge texels get the same direction (up to rounding) and filter to the same value.
  for (int size : {2, 5, 16}) {
    for (const CubeEdge& e : BuildCubeEdges())
      for (int k = 0; k < size; ++k) {
        const EdgeTexelPair p = PairAcrossEdge(e, k, 0, size);
        EXPECT_NEAR(Angle(WarpTexelDirection(p.a.face, p.a.i, p.a.j, size),
                          WarpTexelDirection(p.b.face, p.b.i, p.b.j, size)),
                    0.0, 1e-12);  // the same point of the edge, up to rounding
      }
  }
}

TEST(EdgeFixup, WarpLookupInvertsTheWarp) {
  for (int size : {2, 8, 64}) {
    for (double u : {-0.99, -0.5, 0.0, 0.3, 1.0 - 1.0 / size}) {
      EXPECT_NEAR(WarpInverse(WarpForward(u, size), size), u, 1e-14) << size << " " << u;
    }
    // The lookup of a warped texel direction lands on that texel's centre.
    const glm::dvec3 d = WarpTexelDirection(kPosX, size - 1, 0, size);
    const FaceCoords fc = FixupLookupCoords(EdgeFixup::kWarp, d, size);
    EXPECT_NEAR((fc.sc + 1.0) * 0.5 * size - 0.5, size - 1, 1e-9);
    EXPECT_NEAR((fc.tc + 1.0) * 0.5 * size - 0.5, 0, 1e-9);
  }
  // What a shader with a fixed number of Newton steps from u0 = x (1 - 1/S) gets, in texels, over
  // x in [-1, 1] (measured: 1 step 1.8e-3 at S = 8, 4.9e-4 at 16, 1.7e-2 at S = 2; 2 steps
  // 2.1e-7 at S = 8, 5.1e-4 at S = 2). The bounds are those figures rounded up.
  auto worst = [](int size, int steps) {
    double w = 0;
    for (int k = 0; k <= 4000; ++k) {
      const double x = -1.0 + 2.0 * k / 4000;
      w = std::max(w, std::abs(WarpInverse(x, size, steps) - WarpInverse(x, size)) * 0.5 * size);
    }
    return w;
  };
  EXPECT_LT(worst(8, 1), 2e-3);
  EXPECT_LT(worst(16, 1), 5e-4);
  EXPECT_LT(worst(8, 2), 3e-7);
  EXPECT_LT(worst(2, 2), 6e-4);
}

TEST(EdgeFixup, ReferenceFilterWithFixup) {
  CubeMap source = RandomCube(8, 17);
  const SourceTexels src = MakeSourceTexels(source);
  ReferenceLobe lobe;
  lobe.kernel = ReferenceKernel::kPhong;
  lobe.exponent = 6.0;
  Executor executor(2);
  NullJobControl control;
  const CubeMap plain = ReferenceFilterCube(src, lobe, 4, executor, control, "t", 1, 1);
  const CubeMap none = ReferenceFilterCubeWithFixup(src, lobe, 4, EdgeFixup::kNone, {}, executor,
                                                    control, "t", 1, 1);
  EXPECT_EQ(none.texels, plain.texels);
  const CubeMap warp = ReferenceFilterCubeWithFixup(src, lobe, 4, EdgeFixup::kWarp, {}, executor,
                                                    control, "t", 1, 1);
  // Texel (0, 0) of +X is filtered at its warped direction (the cube corner region).
  const auto at = ReferenceFilterAt(src, lobe, WarpTexelDirection(kPosX, 0, 0, 4));
  EXPECT_EQ(warp.Texel(kPosX, 0, 0)[1], static_cast<float>(at[1]));
  // A constant environment stays exactly constant through every fix-up (normalised filter).
  std::fill(source.texels.begin(), source.texels.end(), 2.5f);
  const SourceTexels flat = MakeSourceTexels(source);
  for (EdgeFixup f : {EdgeFixup::kBlend, EdgeFixup::kBlend2, EdgeFixup::kBent, EdgeFixup::kWarp}) {
    const CubeMap c =
        ReferenceFilterCubeWithFixup(flat, lobe, 4, f, {}, executor, control, "t", 1, 1);
    for (float v : c.texels) EXPECT_NEAR(v, 2.5f, 2.5e-6f);
  }
}

TEST(EdgeFixup, FilterDirectionsAreUnitAndCentresWithoutTransform) {
  for (EdgeFixup f : {EdgeFixup::kNone, EdgeFixup::kBlend, EdgeFixup::kBlend2, EdgeFixup::kBent,
                      EdgeFixup::kWarp}) {
    const auto dirs = FixupFilterDirections(f, 4);
    ASSERT_EQ(dirs.size(), 96u);
    for (const auto& d : dirs) EXPECT_NEAR(glm::length(d), 1.0, 1e-14);
    if (f == EdgeFixup::kNone || f == EdgeFixup::kBlend || f == EdgeFixup::kBlend2) {
      EXPECT_EQ(dirs, CubeDirections(4));
    }
  }
  EXPECT_EQ(FixupFilterDirections(EdgeFixup::kWarp, 1), CubeDirections(1));
  EXPECT_EQ(FixupFilterDirections(EdgeFixup::kBent, 1), CubeDirections(1));
}

}  // namespace
}  // namespace probebake::engine
