// Lat-long mapping, lat-long <-> cube resampling and the cube layouts, against CONVENTIONS.md.
//
// Error model for the smooth-content tests. The content is f(d) = a + g.d + d^T Q d (a degree-2
// polynomial of the direction). Along any curve d(s) on the sphere with |d'| <= a1, |d''| <= a2,
// f'' = (g + 2Qd).d'' + 2 d'^T Q d', so |f''| <= G a2 + 2 |Q| a1^2 and |f'| <= G a1 with
// G = |g| + 2|Q| (|Q| the spectral norm). Lat-long coordinates (theta, phi in radians) have
// a1 = a2 = 1; cube face coordinates (s, t in [-1, 1]) trace great circles with speed
// sigma = sqrt(1+t^2)/(1+s^2+t^2) <= 1 and |sigma'| <= 3 sqrt(3)/8, so a1 = 1, a2 <= 1.2.
// Hence M2_ll = G + 2|Q| and M2_cube = 1.2 G + 2|Q| bound the second derivatives.
//  (1) A bilinear tap of the lat-long samples is within (dphi^2 + dtheta^2)/8 M2_ll of f, except in
//      the half-pixel rows at the poles, where latitude clamps: there G dtheta/2 more.
//  (2) A cube texel (face-coordinate square of side h = 2/S) is the Omega-weighted mean of taps
//      over its square: the weights vary by <= 1.5 h relative across it (|grad log Omega| =
//      3r/(1+r^2) <= 1.5), which moves the weighted centroid by <= 0.375 h^2, and the second-order
//      term is <= M2_cube h^2/4: |texel - f(centre)| <= (1) + h^2 (0.375 G + M2_cube / 4).
//  (3) A bilinear cube tap is within h^2 M2_cube/4 of f from the texel values, plus their error;
//      within half a texel of a face edge it clamps to the edge texel: G h/2 + h^2 M2_cube/8.
//  (4) CubeToLatLong averages 4 taps at +-1/4 pixel: first order cancels by symmetry, second
//      order <= M2_ll (dtheta/4)^2 (in each axis).
// Float32 storage adds 2^-24 relative per stored value (1e-6 absolute covers every f <= 4).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>
#include <tuple>

#include "engine/base/errors.h"
#include "engine/cubemap/cubemap.h"
#include "engine/image/probe.h"
#include "support/cube_images.h"
#include "support/independent_reference.h"
#include "support/test_files.h"

namespace probebake::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kEps = std::numeric_limits<double>::epsilon() / 2;

// f(d) = 2 + g.d + d^T Q d with g = (0.5, 0.3, -0.4), Q = [[.25, 0, .1], [0, -.25, 0], [.1, 0, 0]]
// (0.25 (x^2 - y^2) + 0.2 xz); |g| = 0.7071, |Q| = 0.2851 (eigenvalues of the xz block
// (0.25 +- sqrt(0.1025))/2 and -0.25).
struct Smooth {
  static double F(const glm::dvec3& d, int channel) {
    const double v =
        2 + 0.5 * d.x + 0.3 * d.y - 0.4 * d.z + 0.25 * (d.x * d.x - d.y * d.y) + 0.2 * d.x * d.z;
    return v * (1.0 + 0.25 * channel);  // channel scale <= 1.5
  }
  static constexpr double kScale = 1.5;
  static constexpr double kG = (0.70710678 + 2 * 0.28508) * kScale;
  static constexpr double kQ2 = 2 * 0.28508 * kScale;
  static constexpr double kM2ll = kG + kQ2;
  static constexpr double kM2cube = 1.2 * kG + kQ2;
};

Image LatLongOf(int width, int height, const auto& fn) {
  Image img;
  img.width = width;
  img.height = height;
  img.rgb.resize(static_cast<std::size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const indep::Vec3 d = indep::LatLongDirection(x, y, width, height);
      for (int c = 0; c < 3; ++c) img.Pixel(x, y)[c] = static_cast<float>(fn({d.x, d.y, d.z}, c));
    }
  return img;
}

TEST(LatLongMapping, MatchesConventions) {
  const int w = 64, h = 32;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const glm::dvec3 e = LatLongDirection(x, y, w, h);
      const indep::Vec3 r = indep::LatLongDirection(x, y, w, h);
      ASSERT_NEAR(e.x, r.x, 4 * kEps);
      ASSERT_NEAR(e.y, r.y, 4 * kEps);
      ASSERT_NEAR(e.z, r.z, 4 * kEps);
      // Inverse: u W - 0.5 and v H - 0.5 give the pixel back (acos near the poles loses
      // ~sqrt(eps) in v; 1e-6 pixel is far below any addressing error).
      double u, v;
      DirectionToLatLong(e, &u, &v);
      ASSERT_NEAR(u * w - 0.5, x, 1e-6);
      ASSERT_NEAR(v * h - 0.5, y, 1e-6);
    }
  // The centre of the image looks along -Z, the right quarter along +X, the left quarter along
  // -X, the top row towards +Y and the bottom row towards -Y (continuous pixel coordinates of the
  // exact points: x + 0.5 = W/2, 3W/4, W/4; y + 0.5 = H/2).
  const auto at = [&](double u, double v) {
    return LatLongDirection(u * w - 0.5, v * h - 0.5, w, h);
  };
  EXPECT_NEAR(glm::dot(at(0.5, 0.5), glm::dvec3(0, 0, -1)), 1.0, 1e-15);
  EXPECT_NEAR(glm::dot(at(0.75, 0.5), glm::dvec3(1, 0, 0)), 1.0, 1e-15);
  EXPECT_NEAR(glm::dot(at(0.25, 0.5), glm::dvec3(-1, 0, 0)), 1.0, 1e-15);
  EXPECT_NEAR(glm::dot(at(0.0, 0.5), glm::dvec3(0, 0, 1)), 1.0, 1e-15);
  EXPECT_GT(LatLongDirection(10, 0, w, h).y, std::cos(kPi / h));
  EXPECT_LT(LatLongDirection(10, h - 1, w, h).y, -std::cos(kPi / h));
}

// Per-texel bound of steps (1) + (2) for a cube of face size s from a lat-long of height H.
double CubeTexelBound(const glm::dvec3& d, int s, int height) {
  const double dt = kPi / height, h = 2.0 / s;
  const double polar = std::acos(std::min(1.0, std::abs(d.y)));  // angle to the nearer pole
  const double pole = polar < dt / 2 + h ? Smooth::kG * dt / 2 : 0.0;
  return (2 * dt * dt) / 8 * Smooth::kM2ll + pole +
         h * h * (0.375 * Smooth::kG + Smooth::kM2cube / 4) + 1e-6;
}

// Lat-long -> cube through LoadProbe puts f(d) at every texel centre d of CONVENTIONS' table.
TEST(LatLongToCube, SmoothContentLandsAtTheConventionsDirections) {
  const int w = 512, h = 256, s = 64;
  const Image ll = LatLongOf(w, h, Smooth::F);
  const CubeMap cube = LatLongToCube(ll, s);
  double worst = 0;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i) {
        const indep::Vec3 r = indep::TexelDirection(f, i, j, s);
        const glm::dvec3 d{r.x, r.y, r.z};
        const double bound = CubeTexelBound(d, s, h);
        for (int c = 0; c < 3; ++c) {
          const double e = std::abs(cube.Texel(f, i, j)[c] - Smooth::F(d, c));
          worst = std::max(worst, e / bound);
          ASSERT_LE(e, bound) << "face " << f << " texel " << i << "," << j << " channel " << c;
        }
      }
  std::printf("  latlong->cube: worst error / bound = %.3f\n", worst);
}

// latlong -> cube -> latlong of smooth content: steps (1)-(4).
TEST(LatLongToCube, SmoothContentSurvivesTheRoundTrip) {
  const int w = 512, h = 256, s = 64;
  const Image ll = LatLongOf(w, h, Smooth::F);
  const CubeMap cube = LatLongToCube(ll, s);
  const Image back = CubeToLatLong(cube, w, h);
  ASSERT_EQ(back.width, w);
  ASSERT_EQ(back.height, h);
  const double dt = kPi / h, hc = 2.0 / s;
  double worst = 0, sq = 0, sq_ref = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      // Does any of the four taps of (4) fall within half a texel of a face edge?
      bool edge = false;
      for (double oy : {-0.25, 0.25})
        for (double ox : {-0.25, 0.25}) {
          const FaceCoords fc = VectorToFaceCoords(LatLongDirection(x + ox, y + oy, w, h));
          edge = edge || std::max(std::abs(fc.sc), std::abs(fc.tc)) > 1 - hc / 2;
        }
      const glm::dvec3 d = LatLongDirection(x, y, w, h);
      // The texels a tap reads lie within ~1.5 texels of d: take the worst texel bound near d
      // (the pole term applies within dt/2 + h of a pole; widen that by the tap radius).
      const double polar = std::acos(std::min(1.0, std::abs(d.y)));
      const double texel_bound =
          CubeTexelBound(polar < 2 * hc + dt ? glm::dvec3(0, 1, 0) : d, s, h);
      const double tap = edge ? Smooth::kG * hc / 2 + hc * hc * Smooth::kM2cube / 8
                              : hc * hc * Smooth::kM2cube / 4;
      const double bound = texel_bound + tap + 2 * Smooth::kM2ll * (dt / 4) * (dt / 4) + 1e-6;
      for (int c = 0; c < 3; ++c) {
        const double e = std::abs(back.Pixel(x, y)[c] - ll.Pixel(x, y)[c]);
        worst = std::max(worst, e / bound);
        sq += e * e;
        sq_ref += static_cast<double>(ll.Pixel(x, y)[c]) * ll.Pixel(x, y)[c];
        ASSERT_LE(e, bound) << "pixel " << x << "," << y << " channel " << c
                            << (edge ? " (edge)" : "");
      }
    }
  std::printf("  latlong->cube->latlong: relative RMS %.3g, worst error / bound = %.3f\n",
              std::sqrt(sq / sq_ref), worst);
}

// A one-pixel sun keeps its energy through the area-weighted resampler, at every latitude up to
// the polar row (one bilinear tap per texel would return 0 or ~Omega_texel / Omega_pixel = 13x
// the energy at the equator here; point taps without a longitude footprint lose or multiply suns
// near the poles, where a pixel is narrower than the sample spacing). Bound: in latitude the
// samples are at most half a pixel apart, and the supersampled integral of the bilinear tent of
// one pixel is a midpoint rule on a function with three kinks whose slope jumps sum to 4 (per
// pixel): relative error <= (1/2)^2 * 4 / 8 = 1/8. In longitude, where a sample is narrower than a
// pixel the same bound holds; where it is wider, the tap averages the row over the sample's own
// width, which is exact when the samples tile the latitude band and no worse than the 1/8 of the
// point-sampled case otherwise. So the ratio lies in [(7/8)^2, (9/8)^2] = [0.766, 1.266].
TEST(LatLongToCube, OnePixelSunKeepsItsEnergy) {
  const int w = 512, h = 256, s = 32;
  for (int py : {0, 1, 3, 8, 20, 128, 255}) {
    for (int px : {3, 257}) {
      Image ll;
      ll.width = w;
      ll.height = h;
      ll.rgb.assign(static_cast<std::size_t>(w) * h * 3, 0.0f);
      for (int c = 0; c < 3; ++c) ll.Pixel(px, py)[c] = 1e5f;
      const double pixel_omega =
          (2 * kPi / w) * (std::cos(kPi * py / h) - std::cos(kPi * (py + 1) / h));
      const CubeMap cube = LatLongToCube(ll, s);
      const auto omega = FaceSolidAngles(s);
      double energy = 0;
      for (int f = 0; f < 6; ++f)
        for (int j = 0; j < s; ++j)
          for (int i = 0; i < s; ++i)
            energy += omega[static_cast<std::size_t>(j) * s + i] * cube.Texel(f, i, j)[0];
      const double ratio = energy / (1e5 * pixel_omega);
      EXPECT_GE(ratio, 49.0 / 64.0) << "sun at pixel " << px << "," << py;
      EXPECT_LE(ratio, 81.0 / 64.0) << "sun at pixel " << px << "," << py;
    }
  }
}

// input.rotation_deg turns the probe about +Y, positive turning +Z towards +X (proto/spec.proto):
// content seen along +Z without rotation is seen along R(+Z) = (sin a, 0, cos a) with it, i.e.
// rotated(d) = original(R^-1 d). Checked for lat-long input (resampled) and cube input.
glm::dvec3 RotateY(const glm::dvec3& d, double deg) {
  const double a = deg * kPi / 180, c = std::cos(a), s = std::sin(a);
  return {c * d.x + s * d.z, d.y, -s * d.x + c * d.z};
}

TEST(Rotation, PositiveTurnsPlusZTowardsPlusX) {
  const int w = 512, h = 256, s = 32;
  const Image ll = LatLongOf(w, h, Smooth::F);
  testing::ScratchDir dir("rotation");
  const std::string file = dir.File("ll.exr");
  testing::WriteExr(file, testing::RgbImage{w, h, ll.rgb});
  const auto bytes = testing::ReadBytes(file);
  for (double deg : {90.0, -30.0}) {
    InputOptions options;
    options.face_size = s;
    options.rotation_deg = deg;
    const Probe probe = LoadProbe(bytes, options, {}, "ll.exr");
    ASSERT_EQ(probe.cube.size, s);
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < s; ++j)
        for (int i = 0; i < s; ++i) {
          const glm::dvec3 d = TexelDirection(f, i, j, s);
          const glm::dvec3 src = RotateY(d, -deg);  // R^-1 d
          // f is rotation-invariant in its bounds (G, |Q|), so the same per-texel bound holds
          // with the pole term taken where the source direction is near a pole (same |y|).
          const double bound = CubeTexelBound(src, s, h);
          for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(probe.cube.Texel(f, i, j)[c], Smooth::F(src, c), bound)
                << "rotation " << deg << " face " << f << " texel " << i << "," << j;
        }
  }
  // Cube input: rotation resamples the cube by 2x2 supersampled bilinear taps; a quarter turn
  // moves the +Z face's content onto +X exactly up to those taps' error (3) + (2)-like averaging.
  const int cs = 32;
  indep::Cube cube(cs);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < cs; ++j)
      for (int i = 0; i < cs; ++i) {
        const indep::Vec3 r = indep::TexelDirection(f, i, j, cs);
        for (int c = 0; c < 3; ++c) cube.At(f, i, j)[c] = Smooth::F({r.x, r.y, r.z}, c);
      }
  const std::string stack = dir.File("stack.exr");
  testing::WriteExr(stack, testing::StackImage(cube));
  InputOptions options;
  options.rotation_deg = 90;
  const Probe probe = LoadProbe(testing::ReadBytes(stack), options, {}, "stack.exr");
  const double hc = 2.0 / cs;
  const double bound = Smooth::kG * hc / 2 +
                       hc * hc * (Smooth::kM2cube / 4 + 0.375 * Smooth::kG + Smooth::kM2cube / 4) +
                       1e-6;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < cs; ++j)
      for (int i = 0; i < cs; ++i) {
        const glm::dvec3 src = RotateY(TexelDirection(f, i, j, cs), -90);
        for (int c = 0; c < 3; ++c)
          ASSERT_NEAR(probe.cube.Texel(f, i, j)[c], Smooth::F(src, c), bound)
              << "cube rotation, face " << f << " texel " << i << "," << j;
      }
}

// --- cube layouts ----------------------------------------------------------------------------
// The crosses unfold the cube so that every edge shared inside the image is continuous in
// CONVENTIONS' orientation: horizontal cross (4x3 faces) row 1 = -X +Z +X -Z, +Y above +Z,
// -Y below +Z; vertical cross (3x4) the same with -Z below -Y turned by 180 degrees.
struct Placement {
  int face, col, row;
  bool flip;
};
constexpr Placement kCrossH[6] = {{kPosX, 2, 1, false}, {kNegX, 0, 1, false}, {kPosY, 1, 0, false},
                                  {kNegY, 1, 2, false}, {kPosZ, 1, 1, false}, {kNegZ, 3, 1, false}};
constexpr Placement kCrossV[6] = {{kPosX, 2, 1, false}, {kNegX, 0, 1, false}, {kPosY, 1, 0, false},
                                  {kNegY, 1, 2, false}, {kPosZ, 1, 1, false}, {kNegZ, 1, 3, true}};

struct CrossImage {
  testing::RgbImage img;
  std::vector<int> face_of;  // per pixel, -1 where empty
  std::vector<glm::dvec3> dir;
};

CrossImage BuildCross(const indep::Cube& cube, const Placement (&layout)[6], int cols, int rows) {
  const int s = cube.size;
  CrossImage c;
  c.img = {cols * s, rows * s,
           std::vector<float>(static_cast<std::size_t>(cols * s) * rows * s * 3, 0.0f)};
  c.face_of.assign(static_cast<std::size_t>(cols * s) * rows * s, -1);
  c.dir.resize(c.face_of.size());
  for (const Placement& p : layout)
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i) {
        const int fi = p.flip ? s - 1 - i : i, fj = p.flip ? s - 1 - j : j;
        const int x = p.col * s + i, y = p.row * s + j;
        for (int ch = 0; ch < 3; ++ch)
          c.img.Pixel(x, y)[ch] = static_cast<float>(cube.At(p.face, fi, fj)[ch]);
        const std::size_t k = static_cast<std::size_t>(y) * cols * s + x;
        c.face_of[k] = p.face;
        const indep::Vec3 d = indep::TexelDirection(p.face, fi, fj, s);
        c.dir[k] = {d.x, d.y, d.z};
      }
  return c;
}

// The cross builders themselves are continuous: any two neighbouring filled pixels look in
// directions at most one texel apart (<= h = 2/S radians; a misplaced or mis-turned face puts
// neighbours ~1 radian apart).
void ExpectContinuous(const CrossImage& c, int s) {
  const int w = c.img.width, hgt = c.img.height;
  for (int y = 0; y < hgt; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * w + x;
      if (c.face_of[k] < 0) continue;
      for (const auto& [nx, ny] : {std::pair{x + 1, y}, std::pair{x, y + 1}}) {
        if (nx >= w || ny >= hgt) continue;
        const std::size_t n = static_cast<std::size_t>(ny) * w + nx;
        if (c.face_of[n] < 0) continue;
        ASSERT_LE(std::acos(std::min(1.0, glm::dot(c.dir[k], c.dir[n]))), 2.0 / s)
            << "pixels " << x << "," << y << " and " << nx << "," << ny;
      }
    }
}

void ExpectSameCube(const CubeMap& a, const CubeMap& b, const std::string& what) {
  ASSERT_EQ(a.size, b.size) << what;
  ASSERT_EQ(a.texels.size(), b.texels.size()) << what;
  for (std::size_t k = 0; k < a.texels.size(); ++k)
    ASSERT_EQ(a.texels[k], b.texels[k]) << what << ": value " << k;
}

TEST(CubeLayouts, CrossesAndFacesGiveTheStacksCube) {
  const int s = 8;
  const indep::Cube cube = testing::SyntheticCube(s, 99u, 50.0, 5, 1, 6);
  testing::ScratchDir dir("layouts");
  const std::string stack_file = dir.File("stack.exr");
  testing::WriteExr(stack_file, testing::StackImage(cube));
  const Probe stack = LoadProbe(testing::ReadBytes(stack_file), {}, {}, "stack.exr");
  EXPECT_EQ(stack.layout, Layout::kCubeStack);
  // The stack itself is the cube (every value as stored).
  ASSERT_EQ(stack.cube.size, s);
  for (std::size_t k = 0; k < cube.rgb.size(); ++k)
    ASSERT_EQ(stack.cube.texels[k], static_cast<float>(cube.rgb[k]));

  const CrossImage h = BuildCross(cube, kCrossH, 4, 3);
  const CrossImage v = BuildCross(cube, kCrossV, 3, 4);
  ExpectContinuous(h, s);
  ExpectContinuous(v, s);
  for (const auto& [name, cross, layout] :
       {std::tuple{"cross_h", &h, Layout::kCrossH}, std::tuple{"cross_v", &v, Layout::kCrossV}}) {
    const std::string file = dir.File(std::string(name) + ".exr");
    testing::WriteExr(file, cross->img);
    const auto bytes = testing::ReadBytes(file);
    const Probe detected = LoadProbe(bytes, {}, {}, file);  // auto: from the aspect ratio
    EXPECT_EQ(detected.layout, layout) << name;
    ExpectSameCube(detected.cube, stack.cube, std::string(name) + " (auto)");
    InputOptions named;
    named.layout = layout;
    ExpectSameCube(LoadProbe(bytes, named, {}, file).cube, stack.cube, name);
  }

  // Six face files, and the same through the command line's folder form.
  std::array<std::vector<std::byte>, 6> faces;
  const char* names[6] = {"px", "nx", "py", "ny", "pz", "nz"};
  const std::string folder = dir.File("faces");
  std::filesystem::create_directories(folder);
  for (int f = 0; f < 6; ++f) {
    testing::RgbImage img{s, s, std::vector<float>(static_cast<std::size_t>(s) * s * 3)};
    for (int j = 0; j < s; ++j)
      for (int i = 0; i < s; ++i)
        for (int c = 0; c < 3; ++c) img.Pixel(i, j)[c] = static_cast<float>(cube.At(f, i, j)[c]);
    const std::string file = folder + "/" + names[f] + ".exr";
    testing::WriteExr(file, img);
    faces[f] = testing::ReadBytes(file);
  }
  InputOptions opt;
  opt.layout = Layout::kFaces;
  const Probe from_faces = LoadProbeFaces(faces, opt, {}, folder);
  EXPECT_EQ(from_faces.layout, Layout::kFaces);
  ExpectSameCube(from_faces.cube, stack.cube, "faces");

  const std::string spec = R"({"sh": {"order": 3}, "irradiance": {"size": 4}})";
  ASSERT_EQ(testing::RunBakeInProcess(folder, spec, dir.File("out_faces")), 0);
  ASSERT_EQ(testing::RunBakeInProcess(stack_file, spec, dir.File("out_stack")), 0);
  const auto mf = testing::ReadJson(dir.File("out_faces/manifest.json"));
  const auto ms = testing::ReadJson(dir.File("out_stack/manifest.json"));
  EXPECT_EQ(mf["probe"]["layout"], "faces");
  EXPECT_EQ(ms["probe"]["layout"], "cube_stack");
  EXPECT_EQ(mf["sh"]["radiance"], ms["sh"]["radiance"]);
  const auto ia = testing::ReadExr(dir.File("out_faces/irradiance.exr"));
  const auto ib = testing::ReadExr(dir.File("out_stack/irradiance.exr"));
  EXPECT_EQ(ia.rgb, ib.rgb);
}

TEST(CubeLayouts, AutoRefusesAnUnknownAspectRatio) {
  try {
    DetectLayout(100, 70, "odd.exr");
    FAIL() << "expected EngineError";
  } catch (const EngineError& e) {
    EXPECT_EQ(e.code(), ErrorCode::kUnsupportedFormat);
    EXPECT_NE(std::string(e.what()).find("odd.exr"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("input.layout"), std::string::npos);
  }
  EXPECT_EQ(DetectLayout(1024, 512, "a"), Layout::kLatLong);
  EXPECT_EQ(DetectLayout(16, 96, "a"), Layout::kCubeStack);
  EXPECT_EQ(DetectLayout(64, 48, "a"), Layout::kCrossH);
  EXPECT_EQ(DetectLayout(48, 64, "a"), Layout::kCrossV);
}

// The documented default face size for lat-long input: the power of two nearest to width / 4.
TEST(LatLongToCube, DefaultFaceSize) {
  EXPECT_EQ(DefaultLatLongFaceSize(1024), 256);
  EXPECT_EQ(DefaultLatLongFaceSize(2048), 512);
  EXPECT_EQ(DefaultLatLongFaceSize(1000), 256);
  EXPECT_EQ(DefaultLatLongFaceSize(600), 128);
  EXPECT_EQ(DefaultLatLongFaceSize(4), 1);
}

}  // namespace
}  // namespace probebake::engine
