// Cube-map addressing against CONVENTIONS.md: the texel direction table, texel -> direction ->
// texel round trips, exact solid angles (sum 4 pi, Girard = atan2, docs/formulas.md 2's values),
// and the solid-angle-weighted mip pyramid.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>
#include <random>

#include "engine/cubemap/cubemap.h"
#include "support/independent_reference.h"

namespace probebake::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;  // unit roundoff 2^-53

// The engine's direction of every texel is the independent table's (CONVENTIONS' table typed in
// again): both normalise the same exact vector, so they agree to a few ulps (4 eps allows the
// square root, the division and the component rounding on each side).
TEST(CubeMapDirections, MatchTheConventionsTable) {
  for (int size : {1, 2, 3, 16, 64}) {
    for (int f = 0; f < kFaceCount; ++f)
      for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
          const glm::dvec3 e = TexelDirection(f, i, j, size);
          const indep::Vec3 r = indep::TexelDirection(f, i, j, size);
          ASSERT_NEAR(e.x, r.x, 4 * kEps) << "face " << f << " texel " << i << "," << j;
          ASSERT_NEAR(e.y, r.y, 4 * kEps) << "face " << f << " texel " << i << "," << j;
          ASSERT_NEAR(e.z, r.z, 4 * kEps) << "face " << f << " texel " << i << "," << j;
        }
  }
}

// Spot checks that read the orientation off CONVENTIONS directly: face centres on the axes, and
// the top-left texel of +Z (sc = tc = -1 corner) looks towards -x, +y.
TEST(CubeMapDirections, FaceCentresAndCorners) {
  const glm::dvec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int f = 0; f < 6; ++f) {
    const glm::dvec3 d = TexelDirection(f, 0, 0, 1);
    EXPECT_NEAR(glm::dot(d, axes[f]), 1.0, 4 * kEps) << "face " << f;
  }
  const glm::dvec3 tl = TexelDirection(kPosZ, 0, 0, 64);
  EXPECT_LT(tl.x, 0);
  EXPECT_GT(tl.y, 0);
  // +X: column index grows towards -z, row index towards -y.
  EXPECT_GT(TexelDirection(kPosX, 0, 32, 64).z, 0);
  EXPECT_LT(TexelDirection(kPosX, 63, 32, 64).z, 0);
  EXPECT_GT(TexelDirection(kPosX, 32, 0, 64).y, 0);
  // +Y: rows grow towards +z, so its bottom row borders +Z's top row.
  EXPECT_GT(TexelDirection(kPosY, 32, 63, 64).z, 0);
  EXPECT_LT(TexelDirection(kPosY, 32, 0, 64).z, 0);
}

// texel -> direction -> texel is the identity at every texel, from the engine's own directions and
// from the independent ones; the face coordinates come back to rounding (the division by the
// major component adds 2 eps to the direction's 4).
TEST(CubeMapDirections, TexelDirectionTexelRoundTrip) {
  for (int size : {1, 2, 3, 16, 64}) {
    for (int f = 0; f < kFaceCount; ++f)
      for (int j = 0; j < size; ++j)
        for (int i = 0; i < size; ++i) {
          const TexelAddress a = VectorToTexel(TexelDirection(f, i, j, size), size);
          ASSERT_EQ(a.face, f) << "size " << size << " texel " << i << "," << j;
          ASSERT_EQ(a.i, i) << "size " << size << " face " << f;
          ASSERT_EQ(a.j, j) << "size " << size << " face " << f;
          const indep::Vec3 r = indep::TexelDirection(f, i, j, size);
          const TexelAddress b = VectorToTexel({r.x, r.y, r.z}, size);
          ASSERT_TRUE(b.face == f && b.i == i && b.j == j) << "independent direction";
          const FaceCoords fc = VectorToFaceCoords({r.x, r.y, r.z});
          EXPECT_NEAR(fc.sc, 2.0 * (i + 0.5) / size - 1.0, 8 * kEps);
          EXPECT_NEAR(fc.tc, 2.0 * (j + 0.5) / size - 1.0, 8 * kEps);
        }
  }
}

// Sum over 6 N^2 texels of the exact solid angle is 4 pi. Rounding: each texel's four corner terms
// |A| <= pi/6 carry ~4 eps relative each (products, sqrt, atan2), so <= 16 eps pi/6 absolute per
// texel, and the n-term summation adds n eps 4 pi: |sum - 4 pi| <= n eps (16 pi/6 + 4 pi).
// (The centre-differential approximation, 0.02 % off per texel at N = 64 by docs/formulas.md 2,
// misses 4 pi by orders of magnitude more.)
TEST(SolidAngle, SumsToFourPiForEverySizeUpTo128) {
  for (int n = 1; n <= 128; ++n) {
    const std::vector<double> face = FaceSolidAngles(n);
    ASSERT_EQ(face.size(), static_cast<std::size_t>(n) * n);
    double sum = 0;
    for (int f = 0; f < 6; ++f)
      for (double w : face) sum += w;
    const double count = 6.0 * n * n;
    ASSERT_NEAR(sum, 4 * kPi, count * kEps * (16 * kPi / 6 + 4 * kPi)) << "N = " << n;
  }
}

// Girard's theorem on the corner directions equals the engine's atan2 corner form on random
// texels. Girard's error: each interior angle comes from tangent vectors of length >= ~1/(3N)
// (a texel's side seen at a cube corner), computed to ~eps absolute, so ~6 eps N relative, times
// pi for the angle: four angles give <= 4 * 6 pi eps N absolute; the atan2 form is far better.
TEST(SolidAngle, GirardEqualsAtan2OnRandomTexels) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 128);
    const int f = static_cast<int>(rng() % 6);
    const int i = static_cast<int>(rng() % n), j = static_cast<int>(rng() % n);
    const double girard = indep::TexelSolidAngleGirard(f, i, j, n);
    ASSERT_NEAR(TexelSolidAngle(i, j, n), girard, 24 * kPi * kEps * n + 16 * kEps)
        << "N " << n << " texel " << i << "," << j;
    ASSERT_NEAR(TexelSolidAngle(i, j, n), indep::TexelSolidAngle(i, j, n), 4 * kEps);
  }
}

// docs/formulas.md 2: the N = 8 corner texel is 0.0155686078666 (both forms; 12 digits given, so
// 5e-13), and at N = 2 every texel is pi/6 (a quarter of a face of 4 pi / 6).
TEST(SolidAngle, PublishedValues) {
  EXPECT_NEAR(TexelSolidAngle(0, 0, 8), 0.0155686078666, 5e-13);
  EXPECT_NEAR(TexelSolidAngle(7, 7, 8), 0.0155686078666, 5e-13);
  EXPECT_NEAR(indep::TexelSolidAngleGirard(3, 0, 7, 8), 0.0155686078666, 5e-12);
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(TexelSolidAngle(i, j, 2), kPi / 6, 4 * kEps);
  EXPECT_NEAR(TexelSolidAngle(0, 0, 1), 4 * kPi / 6, 8 * kEps);
  // The max/min ratio at N = 64 (docs/formulas.md 2's table: 5.03).
  const auto w = FaceSolidAngles(64);
  const auto [lo, hi] = std::minmax_element(w.begin(), w.end());
  EXPECT_NEAR(*hi / *lo, 5.03, 0.005);
}

// The 2x2 reduction keeps the integral over every parent texel: the parent's exact solid angle is
// the sum of its children's (exactly, in real arithmetic), and its value the Omega-weighted mean.
// Each computed Omega is off by <= 16 eps pi/6 absolute (four corner terms |A| <= pi/6 at ~4 eps
// each), so parent and children sums agree to kOmegaErr = 5 * 16 eps pi/6. Per parent:
// |Omega_p L_p - sum Omega_c L_c| <= 2^-24 |Omega_p L_p| (float32 storage of L_p)
// + kOmegaErr max L + 16 eps sum Omega_c L_c; over k levels the total drifts by <= k 2^-24.
TEST(MipPyramid, SolidAngleWeightedReductionKeepsTheIntegral) {
  const int size = 16;
  CubeMap cube(size);
  std::mt19937 rng(11);
  for (float& v : cube.texels) v = 0.1f + static_cast<float>(rng() % 10000) * 1e-3f;
  const std::vector<CubeMap> levels = BuildMipPyramid(cube);
  ASSERT_EQ(levels.size(), 5u);  // 16, 8, 4, 2, 1
  const auto integral = [](const CubeMap& c) {
    std::array<double, 3> s{0, 0, 0};
    const auto w = FaceSolidAngles(c.size);
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < c.size; ++j)
        for (int i = 0; i < c.size; ++i)
          for (int ch = 0; ch < 3; ++ch)
            s[ch] += w[static_cast<std::size_t>(j) * c.size + i] * c.Texel(f, i, j)[ch];
    return s;
  };
  const auto total = integral(cube);
  for (std::size_t k = 1; k < levels.size(); ++k) {
    const CubeMap& parent = levels[k];
    const CubeMap& child = levels[k - 1];
    ASSERT_EQ(parent.size, size >> k);
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < parent.size; ++j)
        for (int i = 0; i < parent.size; ++i) {
          const double wp = TexelSolidAngle(i, j, parent.size);
          double wc_sum = 0;
          std::array<double, 3> child_int{0, 0, 0};
          for (int dj = 0; dj < 2; ++dj)
            for (int di = 0; di < 2; ++di) {
              const double wc = TexelSolidAngle(2 * i + di, 2 * j + dj, child.size);
              wc_sum += wc;
              for (int ch = 0; ch < 3; ++ch)
                child_int[ch] += wc * child.Texel(f, 2 * i + di, 2 * j + dj)[ch];
            }
          constexpr double kOmegaErr = 5 * 16 * kEps * kPi / 6;
          constexpr double kMaxL = 10.1;  // the largest texel value above
          ASSERT_NEAR(wp, wc_sum, kOmegaErr);
          for (int ch = 0; ch < 3; ++ch) {
            const double p_int = wp * parent.Texel(f, i, j)[ch];
            ASSERT_NEAR(p_int, child_int[ch],
                        std::ldexp(p_int, -24) + kOmegaErr * kMaxL + 16 * kEps * child_int[ch]);
          }
        }
    const auto t = integral(parent);
    for (int ch = 0; ch < 3; ++ch)
      EXPECT_NEAR(t[ch], total[ch], static_cast<double>(k) * std::ldexp(total[ch], -24));
  }
}

}  // namespace
}  // namespace probebake::engine
