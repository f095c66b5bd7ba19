// Image outputs (engine/containers/image_outputs.h, README "Images"): the RGBM, RGBD and RGBE
// encoders against bounds derived from their 8-bit steps, the equirect and octahedral mappings
// against formulas written here from their sources (CONVENTIONS.md; three.js's equirectUv;
// Cigolle et al. 2014's oct encoding), and a bake whose files are decoded by readers that are not
// ours: three.js's RGBELoader and RGBMLoader under node (tests/validators/check_images.mjs) and
// OpenImageIO (RGBD PNG, .hdr), compared with the float levels of the same bake.
#include <gtest/gtest.h>

// clang-format off
// Protobuf (through spec_convert.h) before OpenImageIO: OIIO's farmhash.h #undefs the bswap_32 /
// bswap_64 of <byteswap.h>, whose include guard then keeps protobuf's port.h from seeing them.
#include "service/spec_convert.h"
#include <OpenImageIO/imageio.h>
// clang-format on

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/containers/containers.h"
#include "engine/containers/image_outputs.h"
#include "engine/cubemap/cubemap.h"
#include "support/test_files.h"

namespace probebake {
namespace {

namespace fs = std::filesystem;
using engine::CubeMap;
using engine::FloatImage;
using engine::ImageLayout;

constexpr double kPi = std::numbers::pi;

glm::dvec3 RandomDirection(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  glm::dvec3 d(n(rng), n(rng), n(rng));
  return d / std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
}

// --- encoders ---

// RGBM: rgb' = round(255 c / (a R)) / 255, so each channel is within half a step a R / 510 of
// c, and a <= max / R + 1 / 255 (the ceiling on the 8-bit grid): |err| <= (max + R / 255) / 510.
TEST(ImageEncodings, RgbmWithinHalfAStepOfItsScale) {
  std::mt19937 rng(7);
  for (const double range : {7.0, 16.0, 1.0}) {
    std::uniform_real_distribution<double> u(0.0, range);
    for (int t = 0; t < 20000; ++t) {
      const float v[3] = {static_cast<float>(u(rng)), static_cast<float>(u(rng) * 0.1),
                          static_cast<float>(u(rng) * u(rng) / range)};
      std::int64_t clamped = 0;
      const auto q = engine::EncodeRgbm(v, range, clamped);
      const auto d = engine::DecodeRgbm(q.data(), range);
      const double m = std::max({v[0], v[1], v[2]});
      const double bound = (m + range / 255.0) / 510.0 + 1e-6 * m;
      for (int c = 0; c < 3; ++c) ASSERT_LE(std::abs(d[c] - v[c]), bound) << range << " " << v[c];
      ASSERT_EQ(clamped, 0);
    }
  }
  // Above the range: clamped to R (counted), the hue kept.
  const float bright[3] = {70.0f, 7.0f, 0.0f};
  std::int64_t clamped = 0;
  const auto q = engine::EncodeRgbm(bright, 7.0, clamped);
  EXPECT_EQ(clamped, 1);
  EXPECT_EQ(q[3], 255);
  EXPECT_NEAR(engine::DecodeRgbm(q.data(), 7.0)[0], 7.0, 1e-6);
}

// RGBD (Babylon.js): x = (c D)^(1/2.2) is rounded to 8 bits, so |x' - x| <= 1/510, and
// c = x^2.2 / D has |dc/dx| = 2.2 x^1.2 / D <= 2.2 (x + 1/510)^1.2 / D.
TEST(ImageEncodings, RgbdWithinItsGammaStep) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 20000; ++t) {
    const double scale = std::pow(10.0, 4.0 * u(rng) - 2.0);  // 0.01 .. 100
    const float v[3] = {static_cast<float>(scale * u(rng)), static_cast<float>(scale * u(rng)),
                        static_cast<float>(scale * u(rng))};
    std::int64_t clamped = 0;
    const auto q = engine::EncodeRgbd(v, clamped);
    const auto d = engine::DecodeRgbd(q.data());
    const double dd = q[3] / 255.0;
    for (int c = 0; c < 3; ++c) {
      const double x = std::pow(v[c] * dd, 1.0 / 2.2);
      const double bound = 2.2 * std::pow(std::min(1.0, x + 1.0 / 510.0), 1.2) / 510.0 / dd;
      ASSERT_LE(std::abs(d[c] - v[c]), bound * (1 + 1e-5) + 1e-7) << v[c];
    }
  }
}

// RGBE (Radiance): with max = f 2^e, f in [0.5, 1), each channel is floor(256 c / 2^e) and
// decodes to the middle of its step: |err| <= 2^e / 512 <= max / 256.
TEST(ImageEncodings, RgbeWithinHalfAStepOfTheSharedExponent) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 20000; ++t) {
    const double scale = std::pow(10.0, 12.0 * u(rng) - 6.0);
    const float v[3] = {static_cast<float>(scale * u(rng)), static_cast<float>(scale * u(rng)),
                        static_cast<float>(scale * u(rng) * u(rng))};
    std::int64_t clamped = 0;
    const auto q = engine::EncodeRgbe(v, clamped);
    const auto d = engine::DecodeRgbe(q.data());
    const double m = std::max({v[0], v[1], v[2]});
    for (int c = 0; c < 3; ++c) ASSERT_LE(std::abs(d[c] - v[c]), m / 256.0 * (1 + 1e-6)) << v[c];
  }
  const float zero[3] = {0, 0, 0};
  std::int64_t clamped = 0;
  EXPECT_EQ(engine::DecodeRgbe(engine::EncodeRgbe(zero, clamped).data())[0], 0.0f);
}

// The run-length encoding of a scanline, decoded here as the Radiance format defines it: per
// component, a count byte > 128 is a run of (count - 128) copies of the next byte, else that many
// literal bytes. Rows narrower than 8 pixels are flat.
std::vector<std::uint8_t> DecodeHdrPixels(const std::string& file, int& w, int& h) {
  const std::size_t header_end = file.find("\n\n");
  const std::size_t dims = file.find('\n', header_end + 2);
  std::sscanf(file.c_str() + header_end + 2, "-Y %d +X %d", &h, &w);
  std::size_t p = dims + 1;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 4);
  const auto byte = [&](std::size_t at) { return static_cast<std::uint8_t>(file[at]); };
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = px.data() + static_cast<std::size_t>(y) * w * 4;
    if (w < 8) {
      for (int k = 0; k < w * 4; ++k) row[k] = byte(p++);
      continue;
    }
    EXPECT_EQ(byte(p), 2);
    EXPECT_EQ(byte(p + 1), 2);
    EXPECT_EQ((byte(p + 2) << 8) | byte(p + 3), w);
    p += 4;
    for (int k = 0; k < 4; ++k) {
      int x = 0;
      while (x < w) {
        const int n = byte(p++);
        if (n > 128) {
          const std::uint8_t v = byte(p++);
          for (int r = 0; r < n - 128; ++r) row[(x++) * 4 + k] = v;
        } else {
          EXPECT_GT(n, 0);
          for (int r = 0; r < n; ++r) row[(x++) * 4 + k] = byte(p++);
        }
      }
      EXPECT_EQ(x, w);
    }
  }
  EXPECT_EQ(p, file.size());
  return px;
}

TEST(ImageEncodings, HdrScanlinesRoundTripThroughTheRunLengthCode) {
  std::mt19937 rng(10);
  for (const int w : {3, 8, 9, 200, 300}) {
    const int h = 5;
    std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 4);
    // Runs of every length (constant stretches) mixed with noise.
    for (std::size_t i = 0; i < px.size(); ++i)
      px[i] = (i / 4) % 37 < 20 ? static_cast<std::uint8_t>((i / 4 / 37) * 7 + i % 4)
                                : static_cast<std::uint8_t>(rng());
    const std::string file = engine::EncodeHdr(w, h, px);
    EXPECT_EQ(file.rfind("#?RADIANCE\n", 0), 0u);
    EXPECT_NE(file.find("FORMAT=32-bit_rle_rgbe\n"), std::string::npos);
    int dw = 0, dh = 0;
    EXPECT_EQ(DecodeHdrPixels(file, dw, dh), px) << "width " << w;
    EXPECT_EQ(dw, w);
    EXPECT_EQ(dh, h);
    if (w >= 200) {
      EXPECT_LT(file.size(), px.size());  // the runs were compressed
    }
  }
}

// --- layouts ---

// CONVENTIONS.md: u = 0.5 + atan2(x, -z) / 2 pi, v = acos(y) / pi. three.js (0.166,
// ShaderChunk common: equirectUv) reads u3 = atan2(z, x) / 2 pi + 0.5, v3 = asin(y) / pi + 0.5
// with v3 up (its loaders set flipY): the same image turned a quarter: u3 = u - 0.25 (mod 1).
TEST(ImageLayouts, EquirectIsConventionsLatLongAndThreejsAQuarterTurnAway) {
  std::mt19937 rng(11);
  const int w = 64, h = 32;
  for (int t = 0; t < 5000; ++t) {
    const glm::dvec3 d = RandomDirection(rng);
    const auto [x, y] = engine::LayoutImageCoords(ImageLayout::kEquirect, d, w, h);
    EXPECT_NEAR(x / w, 0.5 + std::atan2(d.x, -d.z) / (2 * kPi), 1e-12);
    EXPECT_NEAR(y / h, std::acos(d.y) / kPi, 1e-12);
    const double u3 = std::atan2(d.z, d.x) / (2 * kPi) + 0.5;
    const double v3 = std::asin(d.y) / kPi + 0.5;
    const double du = std::remainder(u3 - (x / w - 0.25), 1.0);
    EXPECT_NEAR(du, 0.0, 1e-12);
    EXPECT_NEAR(1.0 - v3, y / h, 1e-12);
  }
}

// Cigolle et al. 2014 (JCGT 3(2), listing 1, float32x3_to_oct) with its pole on z; ours is the
// same map with the pole on +Y: (x, y, z) of theirs = (x, z, y) of ours, image x right, y down.
std::array<double, 2> CigolleOct(const glm::dvec3& v) {
  const double l1 = std::abs(v.x) + std::abs(v.y) + std::abs(v.z);
  double px = v.x / l1, py = v.y / l1;
  if (v.z <= 0) {
    const double sx = px >= 0 ? 1.0 : -1.0, sy = py >= 0 ? 1.0 : -1.0;
    const double nx = (1.0 - std::abs(py)) * sx, ny = (1.0 - std::abs(px)) * sy;
    px = nx;
    py = ny;
  }
  return {px, py};
}

TEST(ImageLayouts, OctahedralIsCigolleOctWithThePoleOnY) {
  std::mt19937 rng(12);
  const int n = 64;
  for (int t = 0; t < 5000; ++t) {
    const glm::dvec3 d = RandomDirection(rng);
    const auto [x, y] = engine::LayoutImageCoords(ImageLayout::kOctahedral, d, n, n);
    const auto oct = CigolleOct({d.x, d.z, d.y});
    EXPECT_NEAR(2 * x / n - 1, oct[0], 1e-12);
    EXPECT_NEAR(2 * y / n - 1, oct[1], 1e-12);
  }
  // Pixel centres round-trip: direction of (x, y) maps back to (x + 0.5, y + 0.5).
  for (const ImageLayout l : {ImageLayout::kOctahedral, ImageLayout::kEquirect}) {
    const auto [w, h] = engine::LayoutSize(l, 16);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const auto c =
            engine::LayoutImageCoords(l, engine::LayoutPixelDirection(l, x, y, w, h), w, h);
        ASSERT_NEAR(c[0], x + 0.5, 1e-9) << x << "," << y;
        ASSERT_NEAR(c[1], y + 0.5, 1e-9) << x << "," << y;
      }
  }
  // The centre is +Y, the corners -Y, the right edge's middle +X, the bottom edge's middle +Z.
  const auto dir = [&](double x, double y) {
    return engine::LayoutPixelDirection(ImageLayout::kOctahedral, x - 0.5, y - 0.5, n, n);
  };
  EXPECT_NEAR(dir(n / 2.0, n / 2.0).y, 1.0, 1e-12);
  EXPECT_NEAR(dir(0, 0).y, -1.0, 1e-12);
  EXPECT_NEAR(dir(n, n / 2.0).x, 1.0, 1e-12);
  EXPECT_NEAR(dir(n / 2.0, n).z, 1.0, 1e-12);
}

// The pixel solid angles integrate the sphere: equirect exactly (a sum of exact bands); the
// octahedral midpoint rule of du dv / |p|^3 converges to 4 pi. The integrand is smooth inside
// each octant's triangle and symmetric about the pixel grid, so the midpoint rule's odd error
// terms cancel and it converges as O(h^4): the error must drop by about 16 from side 32 to 64
// (a wrong Jacobian converges to another value than 4 pi, or slower) and be under 2e-7 relative
// at side 32 (measured 1.2e-7; 7.5e-9 at 64).
TEST(ImageLayouts, PixelSolidAnglesSumToTheSphere) {
  const auto sum = [](ImageLayout l, int s) {
    const auto [w, h] = engine::LayoutSize(l, s);
    double total = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) total += engine::LayoutPixelSolidAngle(l, x, y, w, h);
    return total;
  };
  EXPECT_NEAR(sum(ImageLayout::kEquirect, 8), 4 * kPi, 1e-12);
  const double e32 = std::abs(sum(ImageLayout::kOctahedral, 16) - 4 * kPi);
  const double e64 = std::abs(sum(ImageLayout::kOctahedral, 32) - 4 * kPi);
  EXPECT_LT(e32 / (4 * kPi), 2e-7);
  EXPECT_GT(e32 / e64, 12.0);
  EXPECT_LT(e32 / e64, 20.0);
}

// The bilinear lookup continues across the borders as the sphere does: halfway between the first
// column's centre and the border, the octahedral lookup mixes pixel (0, y) with the pixel the
// fold puts beyond it, (0, h-1-y), with weights 3/4 and 1/4; equirect crosses the pole to the
// opposite meridian the same way.
TEST(ImageLayouts, LookupsContinueAcrossTheBorders) {
  const int n = 8;
  FloatImage img{n, n, std::vector<float>(n * n * 3)};
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) img.Pixel(x, y)[0] = static_cast<float>(y * n + x);
  for (int y = 1; y < n - 1; ++y) {
    const glm::dvec3 d = engine::LayoutPixelDirection(ImageLayout::kOctahedral, -0.25, y, n, n);
    const double expected = 0.75 * img.Pixel(0, y)[0] + 0.25 * img.Pixel(0, n - 1 - y)[0];
    EXPECT_NEAR(engine::SampleLayout(img, ImageLayout::kOctahedral, d)[0], expected, 1e-9) << y;
  }
  FloatImage eq{2 * n, n, std::vector<float>(2 * n * n * 3)};
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < 2 * n; ++x) eq.Pixel(x, y)[0] = static_cast<float>(y * 2 * n + x);
  for (int x = 0; x < 2 * n; ++x) {
    const glm::dvec3 d = engine::LayoutPixelDirection(ImageLayout::kEquirect, x, -0.25, 2 * n, n);
    const double expected = 0.75 * eq.Pixel(x, 0)[0] + 0.25 * eq.Pixel((x + n) % (2 * n), 0)[0];
    EXPECT_NEAR(engine::SampleLayout(eq, ImageLayout::kEquirect, d)[0], expected, 1e-9) << x;
  }
}

// --- a bake, read by other readers ---

std::string ValidatorsDir() { return std::string(PROBEBAKE_TEST_DATA) + "/../validators"; }

bool ThreeInstalled() {
  return fs::exists(ValidatorsDir() + "/node_modules/three/examples/jsm/loaders/RGBMLoader.js");
}

constexpr int kFace = 16;
constexpr double kRgbmRange = 16.0;

// A smooth probe from 0.05 to about 40 (so RGBM at range 16 clamps some texels), differing per
// channel.
testing::RgbImage MakeProbe() {
  testing::RgbImage img{kFace, 6 * kFace, {}};
  img.rgb.resize(static_cast<std::size_t>(kFace) * 6 * kFace * 3);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < kFace; ++j)
      for (int i = 0; i < kFace; ++i) {
        const glm::dvec3 d = engine::TexelDirection(f, i, j, kFace);
        float* p = img.Pixel(i, f * kFace + j);
        p[0] =
            static_cast<float>(0.05 + 40.0 * std::pow(std::max(0.0, d.y), 8.0) + 0.5 * (d.x + 1));
        p[1] = static_cast<float>(0.1 + 0.4 * (d.z + 1) + 4.0 * std::pow(std::max(0.0, d.x), 4.0));
        p[2] = static_cast<float>(0.2 + 0.3 * (1 - d.y));
      }
  return img;
}

struct Bake {
  std::unique_ptr<testing::ScratchDir> dir;
  nlohmann::json manifest;
  std::vector<CubeMap> levels;  // canonical specular EXR files
  CubeMap irradiance;
  std::string Out(const std::string& f) const { return dir->File("out/" + f); }
};

CubeMap ReadCube(const std::string& path) {
  const testing::RgbImage img = testing::ReadExr(path);
  CubeMap cube(img.width);
  cube.texels = img.rgb;
  return cube;
}

const Bake& Baked() {
  static std::unique_ptr<Bake> b;
  if (b) return *b;
  b = std::make_unique<Bake>();
  b->dir = std::make_unique<testing::ScratchDir>("image_outputs");
  testing::WriteExr(b->dir->File("probe.exr"), MakeProbe(), true);
  const std::string spec = R"({"input": {"layout": "cube_stack"},
      "irradiance": {"size": 4, "profile": "reference"},
      "specular": {"lobe": "ggx", "profile": "reference",
                   "levels": [{"roughness": 0.0, "size": 16}, {"roughness": 0.5, "size": 8}]},
      "outputs": {"image_encodings": ["rgbe", "exr", "rgbm", "rgbd"],
                  "image_layouts": ["octahedral", "cube", "equirect"], "rgbm_range": 16}})";
  const int code = testing::RunBakeInProcess(b->dir->File("probe.exr"), spec, b->dir->File("out"));
  EXPECT_EQ(code, 0);
  if (code != 0) return *b;
  b->manifest = testing::ReadJson(b->Out("manifest.json"));
  for (int l = 0; l < 2; ++l)
    b->levels.push_back(ReadCube(b->Out("specular_" + std::to_string(l) + ".exr")));
  b->irradiance = ReadCube(b->Out("irradiance.exr"));
  return *b;
}

// The float image a set encodes, rebuilt here: cube faces as baked, 2-D layouts by sampling the
// canonical level at each pixel centre's direction (the formulas checked above).
std::vector<float> ExpectedImage(const CubeMap& cube, const std::string& layout, int face, int& w,
                                 int& h) {
  if (layout == "cube") {
    w = h = cube.size;
    const std::size_t n = static_cast<std::size_t>(w) * h * 3;
    return {cube.texels.begin() + face * n, cube.texels.begin() + (face + 1) * n};
  }
  const ImageLayout l = layout == "equirect" ? ImageLayout::kEquirect : ImageLayout::kOctahedral;
  w = l == ImageLayout::kEquirect ? 4 * cube.size : 2 * cube.size;
  h = 2 * cube.size;
  std::vector<float> img(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      glm::dvec3 d;
      if (l == ImageLayout::kEquirect) {
        const double phi = 2 * kPi * ((x + 0.5) / w - 0.5), theta = kPi * (y + 0.5) / h;
        d = {std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi)};
      } else {
        // The inverse of CigolleOct with the pole on +Y.
        const double u = 2 * (x + 0.5) / w - 1, v = 2 * (y + 0.5) / h - 1;
        double px = u, pz = v;
        const double py = 1 - std::abs(u) - std::abs(v);
        if (py < 0) {
          px = (1 - std::abs(v)) * (u >= 0 ? 1 : -1);
          pz = (1 - std::abs(u)) * (v >= 0 ? 1 : -1);
        }
        d = glm::dvec3(px, py, pz) / std::sqrt(px * px + py * py + pz * pz);
      }
      const auto s = engine::SampleCubeSeamless(cube, d);
      for (int c = 0; c < 3; ++c)
        img[(static_cast<std::size_t>(y) * w + x) * 3 + c] = static_cast<float>(s[c]);
    }
  return img;
}

// One decoded file: each channel within `bound(reference pixel)` of the reference.
template <typename Bound>
void ExpectDecoded(const std::string& name, const std::vector<float>& decoded,
                   const std::vector<float>& ref, Bound bound) {
  ASSERT_EQ(decoded.size(), ref.size()) << name;
  int bad = 0;
  for (std::size_t t = 0; t < ref.size() / 3; ++t) {
    const float* r = &ref[3 * t];
    const double b = bound(r);
    for (int c = 0; c < 3; ++c) {
      if (!(std::abs(decoded[3 * t + c] - r[c]) <= b) && bad++ < 5) {
        ADD_FAILURE() << name << " pixel " << t << " channel " << c << ": " << decoded[3 * t + c]
                      << " vs " << r[c] << " (bound " << b << ")";
      }
    }
  }
  EXPECT_EQ(bad, 0) << name;
}

const CubeMap& SourceCube(const Bake& b, const nlohmann::json& set) {
  return set.at("output") == "irradiance" ? b.irradiance
                                          : b.levels.at(set.at("level").get<std::size_t>());
}

int FaceOf(const nlohmann::json& set, std::size_t k) {
  return set.at("layout") == "cube" ? static_cast<int>(k) : 0;
}

TEST(ImageOutputsBake, ManifestListsEverySetAndFile) {
  const Bake& b = Baked();
  ASSERT_FALSE(b.manifest.is_null());
  const nlohmann::json& im = b.manifest.at("containers").at("images");
  EXPECT_EQ(im.at("encodings"), nlohmann::json({"rgbm", "rgbd", "rgbe", "exr"}));
  EXPECT_EQ(im.at("layouts"), nlohmann::json({"cube", "equirect", "octahedral"}));
  EXPECT_EQ(im.at("rgbm_range"), kRgbmRange);
  // (2 levels + irradiance) x 4 encodings x 3 layouts.
  ASSERT_EQ(im.at("sets").size(), 36u);
  std::set<std::string> listed;
  for (const auto& f : b.manifest.at("containers").at("files")) listed.insert(f.get<std::string>());
  std::size_t count = 0;
  for (const auto& set : im.at("sets")) {
    count += set.at("files").size();
    EXPECT_EQ(set.at("files").size(), set.at("layout") == "cube" ? 6u : 1u);
    for (const auto& f : set.at("files")) {
      EXPECT_TRUE(listed.count(f.get<std::string>())) << f;
      EXPECT_TRUE(fs::exists(b.Out(f.get<std::string>()))) << f;
    }
    const int s = SourceCube(b, set).size;
    if (set.at("layout") == "equirect") {
      EXPECT_EQ(set.at("width"), 4 * s);
      EXPECT_EQ(set.at("height"), 2 * s);
    }
    if (set.at("layout") == "octahedral") {
      EXPECT_EQ(set.at("width"), 2 * s);
    }
  }
  EXPECT_EQ(listed.size(), count);
  EXPECT_TRUE(listed.count("specular_0_equirect.hdr"));
  EXPECT_TRUE(listed.count("irradiance_nz.rgbm.png"));
  EXPECT_TRUE(listed.count("specular_1_octahedral.rgbd.png"));
}

// The manifest's quantisation error of RGBE: each channel within max / 256 (encoder test above),
// so each texel's Euclidean error is within sqrt(3) |v| / 256, and so are the relative RMS and
// maximum. RGBM at range 16 clamps the texels above 16 (the probe reaches ~40 at +Y): counted,
// and its error is then large. The 2-D layouts' own resampling error is measured and non-zero
// (bilinear resampling of a map with detail), and the end-to-end error includes it.
TEST(ImageOutputsBake, ManifestErrorsWithinTheEncodingsBounds) {
  const Bake& b = Baked();
  ASSERT_FALSE(b.manifest.is_null());
  const double rgbe_bound = std::sqrt(3.0) / 256.0;
  bool some_clamped = false;
  for (const auto& set : b.manifest.at("containers").at("images").at("sets")) {
    const auto& q = set.at("quantisation_error");
    const std::string what = set.at("encoding").get<std::string>() + " " +
                             set.at("layout").get<std::string>() + " " +
                             set.at("output").get<std::string>();
    if (set.at("encoding") == "exr") {
      EXPECT_EQ(q.at("rel_rms").get<double>(), 0.0) << what;  // float: no quantisation
    } else {
      EXPECT_GT(q.at("rel_rms").get<double>(), 0.0) << what;
    }
    if (set.at("encoding") == "rgbe") {
      EXPECT_LE(q.at("rel_rms").get<double>(), rgbe_bound) << what;
      EXPECT_LE(q.at("max_rel").get<double>(), rgbe_bound) << what;
      EXPECT_EQ(set.at("clamped"), 0) << what;
    }
    if (set.at("encoding") == "rgbm") {
      some_clamped |= set.at("clamped").get<int>() > 0;
      EXPECT_EQ(set.at("range"), kRgbmRange);
    }
    if (set.at("layout") != "cube") {
      EXPECT_GT(set.at("layout_error").at("rel_rms").get<double>(), 0.0) << what;
      EXPECT_GT(set.at("error").at("rel_rms").get<double>(), 0.0) << what;
    } else {
      EXPECT_EQ(set.at("error"), q) << what;
      EXPECT_FALSE(set.contains("layout_error")) << what;
      // One error per face file; together they make the set's figure (sums of squares).
      ASSERT_EQ(set.at("file_errors").size(), 6u) << what;
      double worst = 0;
      for (const auto& fe : set.at("file_errors"))
        worst = std::max(worst, fe.at("max_abs").get<double>());
      EXPECT_EQ(worst, q.at("max_abs").get<double>()) << what;
    }
  }
  EXPECT_TRUE(some_clamped) << "the mirror level exceeds the RGBM range 16 at +Y";
}

std::vector<float> ReadFloats(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<float> v(bytes.size() / 4);
  std::memcpy(v.data(), bytes.data(), v.size() * 4);
  return v;
}

// three.js decodes RGBE as m / 255 * 2^(e - 128), the format's own decoding as (m + 0.5) / 256
// * 2^(e - 128): for m <= 255 they differ by at most 2^(e-128) * 127.5 / 65280, and ours is
// within 2^(e-128) / 512 of the value; 2^(e-128) <= 2 max. So each channel of three.js's value is
// within 2 max (127.5 / 65280 + 1 / 512) = 0.0078 max of the float image.
// three.js's RGBMLoader decodes (r / 255)(a / 255) R exactly as ours; the bound of the encoder
// test (max' + R / 255) / 510 holds with max' = min(max, R), and a clamped pixel is min(c, R).
TEST(ImageOutputsBake, ThreejsLoadersDecodeRgbeAndRgbm) {
  const Bake& b = Baked();
  ASSERT_FALSE(b.manifest.is_null());
  ASSERT_TRUE(ThreeInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  nlohmann::json req = {{"files", nlohmann::json::array()}};
  struct Item {
    std::string file, out;
    nlohmann::json set;
    int face;
  };
  std::vector<Item> items;
  for (const auto& set : b.manifest.at("containers").at("images").at("sets")) {
    if (set.at("encoding") == "rgbd" || set.at("encoding") == "exr") continue;
    for (std::size_t k = 0; k < set.at("files").size(); ++k) {
      const std::string f = set.at("files")[k];
      const std::string out = b.dir->File(f + ".f32");
      req["files"].push_back(
          {{"path", b.Out(f)}, {"kind", set.at("encoding")}, {"range", kRgbmRange}, {"out", out}});
      items.push_back({f, out, set, FaceOf(set, k)});
    }
  }
  const std::string request = b.dir->File("images_request.json");
  testing::WriteText(request, req.dump());
  ASSERT_EQ(
      testing::RunCommand("node " + ValidatorsDir() + "/check_images.mjs " + request + " 2>&1"), 0);
  for (const Item& it : items) {
    int w = 0, h = 0;
    const std::vector<float> ref =
        ExpectedImage(SourceCube(b, it.set), it.set.at("layout"), it.face, w, h);
    const std::vector<float> got = ReadFloats(it.out);
    if (it.set.at("encoding") == "rgbe") {
      ExpectDecoded(it.file, got, ref, [](const float* r) {
        return 2.0 * (127.5 / 65280 + 1.0 / 512) * std::max({r[0], r[1], r[2]}) * (1 + 1e-5);
      });
    } else {
      std::vector<float> clamped = ref;
      for (float& v : clamped) v = std::min(v, static_cast<float>(kRgbmRange));
      ExpectDecoded(it.file, got, clamped, [](const float* r) {
        return (std::max({r[0], r[1], r[2]}) + kRgbmRange / 255) / 510 * (1 + 1e-5) + 1e-6;
      });
    }
  }
}

// OpenImageIO reads the RGBD PNGs (RGBA, unassociated alpha); the Babylon.js decoding written
// here, rgb^2.2 / d, is within the encoder test's bound of the float image. The float EXR images
// are the float image (to the float rounding of sampling, 1e-6 relative: ExpectedImage sums in
// double like the engine, in another order). OpenImageIO also reads every .hdr with the size
// the manifest gives.
TEST(ImageOutputsBake, OpenImageIoReadsRgbdPngAndHdr) {
  const Bake& b = Baked();
  ASSERT_FALSE(b.manifest.is_null());
  int files = 0, exr_files = 0;
  for (const auto& set : b.manifest.at("containers").at("images").at("sets")) {
    for (std::size_t k = 0; k < set.at("files").size(); ++k) {
      const std::string f = set.at("files")[k];
      OIIO::ImageSpec config;
      config.attribute("oiio:UnassociatedAlpha", 1);
      auto in = OIIO::ImageInput::open(b.Out(f), &config);
      ASSERT_TRUE(in) << f << ": " << OIIO::geterror();
      const OIIO::ImageSpec& spec = in->spec();
      EXPECT_EQ(spec.width, set.at("width").get<int>()) << f;
      EXPECT_EQ(spec.height, set.at("height").get<int>()) << f;
      if (set.at("encoding") == "exr") {
        // float32: the float image exactly.
        int w = 0, h = 0;
        const std::vector<float> ref =
            ExpectedImage(SourceCube(b, set), set.at("layout"), FaceOf(set, k), w, h);
        std::vector<float> got(ref.size());
        ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, got.data())) << f;
        ExpectDecoded(f, got, ref, [](const float* r) {
          return 1e-6 * std::max({r[0], r[1], r[2]});  // the sampling's float rounding
        });
        ++exr_files;
        continue;
      }
      if (set.at("encoding") != "rgbd") continue;
      ASSERT_EQ(spec.nchannels, 4) << f;
      std::vector<std::uint8_t> px(static_cast<std::size_t>(spec.width) * spec.height * 4);
      ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data())) << f;
      int w = 0, h = 0;
      const std::vector<float> ref =
          ExpectedImage(SourceCube(b, set), set.at("layout"), FaceOf(set, k), w, h);
      std::vector<float> got(ref.size());
      std::vector<double> dd(ref.size() / 3);
      for (std::size_t t = 0; t < dd.size(); ++t) {
        dd[t] = px[4 * t + 3] / 255.0;
        for (int c = 0; c < 3; ++c)
          got[3 * t + c] = static_cast<float>(std::pow(px[4 * t + c] / 255.0, 2.2) / dd[t]);
      }
      // Per pixel: 2.2 (x + 1/510)^1.2 / 510 / D for the largest channel's x (the bound of the
      // encoder test at its largest), D the stored divisor.
      bool ok = true;
      for (std::size_t t = 0; t < dd.size(); ++t) {
        const float* r = &ref[3 * t];
        const double x = std::pow(std::max({r[0], r[1], r[2]}) * dd[t], 1 / 2.2);
        const double bound = 2.2 * std::pow(std::min(1.0, x + 1 / 510.0), 1.2) / 510 / dd[t];
        for (int c = 0; c < 3; ++c)
          ok &= std::abs(got[3 * t + c] - r[c]) <= bound * (1 + 1e-5) + 1e-6;
      }
      EXPECT_TRUE(ok) << f;
      ++files;
    }
  }
  EXPECT_EQ(files, 3 * (6 + 1 + 1));
  EXPECT_EQ(exr_files, 3 * (6 + 1 + 1));
}

// Images hold every level at its own size: three levels of face size 2 (more than the two mips
// of a chain from 2) bake with images alone, where a mip-chain container would be a spec error.
TEST(ImageOutputsBake, LevelsThatMakeNoChainStillWriteImages) {
  testing::ScratchDir dir("image_outputs_no_chain");
  testing::WriteExr(dir.File("probe.exr"), MakeProbe(), true);
  const std::string spec = R"({"input": {"layout": "cube_stack"},
      "specular": {"lobe": "ggx", "profile": "reference",
                   "levels": [{"roughness": 0.0, "size": 2}, {"roughness": 0.5, "size": 2},
                              {"roughness": 1.0, "size": 2}]},
      "outputs": {"image_encodings": ["rgbe"], "image_layouts": ["equirect"]}})";
  ASSERT_EQ(testing::RunBakeInProcess(dir.File("probe.exr"), spec, dir.File("out")), 0);
  for (int l = 0; l < 3; ++l)
    EXPECT_TRUE(fs::exists(dir.File("out/specular_" + std::to_string(l) + "_equirect.hdr"))) << l;
}

// --- the spec ---

std::string SpecError(const std::string& outputs) {
  const std::string json = R"({"irradiance": {"size": 4}, "outputs": )" + outputs + "}";
  try {
    service::ToEngineJob(service::ParseSpecJson(json));
  } catch (const engine::EngineError& e) {
    EXPECT_EQ(e.code(), engine::ErrorCode::kInvalidSpec) << e.what();
    return e.what();
  }
  return {};
}

TEST(ImageOutputsSpec, BadValuesNameTheirField) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {R"({"image_encodings": ["rgbx"]})", {"outputs.image_encodings[0]", "rgbx", "exr"}},
      {R"({"image_encodings": ["rgbm", ""]})", {"outputs.image_encodings[1]", "empty"}},
      {R"({"image_encodings": ["rgbe", "rgbe"]})", {"outputs.image_encodings[1]", "twice"}},
      {R"({"image_encodings": ["rgbe"], "image_layouts": ["sphere"]})",
       {"outputs.image_layouts[0]", "sphere"}},
      {R"({"image_encodings": ["rgbe"], "image_layouts": ["cube", "cube"]})",
       {"outputs.image_layouts[1]", "twice"}},
      {R"({"image_layouts": ["equirect"]})", {"outputs.image_layouts", "image_encodings"}},
      {R"({"image_encodings": ["rgbm"], "rgbm_range": 0.5})", {"outputs.rgbm_range", "0.5"}},
      {R"({"image_encodings": ["rgbm"], "rgbm_range": 1e6})", {"outputs.rgbm_range"}},
      {R"({"containers": ["dds"], "orientation": "opengl"})",
       {"outputs.orientation", "opengl", "unreal"}},
      {R"({"containers": ["ktx2"], "mirror": "w"})", {"outputs.mirror", "\"w\""}},
      // A preset with nothing it applies to.
      {R"({"containers": ["exr_mip"], "orientation": "unity"})", {"outputs.orientation", "ktx2"}},
      {R"({"image_encodings": ["rgbe"], "image_layouts": ["equirect"], "mirror": "x"})",
       {"outputs.mirror", "cube"}},
  };
  for (const auto& [spec, names] : cases) {
    const std::string msg = SpecError(spec);
    ASSERT_FALSE(msg.empty()) << spec;
    for (const std::string& n : names) EXPECT_NE(msg.find(n), std::string::npos) << msg;
  }
  // Needs an output to write.
  try {
    service::ToEngineJob(service::ParseSpecJson(
        R"({"sh": {"order": 3}, "outputs": {"image_encodings": ["rgbe"]}})"));
    ADD_FAILURE() << "images without specular or irradiance were accepted";
  } catch (const engine::EngineError& e) {
    EXPECT_NE(std::string(e.what()).find("outputs.image_encodings"), std::string::npos) << e.what();
  }
  // Defaults: layouts ["cube"], range 7; the key text holds the images and the orientation.
  const engine::Job job = service::ToEngineJob(service::ParseSpecJson(
      R"({"irradiance": {"size": 4}, "outputs": {"image_encodings": ["rgbd", "rgbm"],
          "orientation": "unreal", "mirror": "y"}})"));
  ASSERT_TRUE(job.outputs);
  EXPECT_EQ(job.outputs->image_layouts, std::vector<ImageLayout>{ImageLayout::kCube});
  EXPECT_EQ(job.outputs->rgbm_range, 7.0);
  const std::string key = engine::OutputsKeyText(job.outputs);
  EXPECT_NE(key.find("outputs.image_encodings=rgbm,rgbd\n"), std::string::npos) << key;
  EXPECT_NE(key.find("outputs.image_layouts=cube\n"), std::string::npos) << key;
  EXPECT_NE(key.find("outputs.rgbm_range=7\n"), std::string::npos) << key;
  EXPECT_NE(key.find("outputs.orientation=unreal\n"), std::string::npos) << key;
  EXPECT_NE(key.find("outputs.mirror=y\n"), std::string::npos) << key;
  // A spec without them has no line of theirs.
  const engine::Job plain = service::ToEngineJob(service::ParseSpecJson(
      R"({"irradiance": {"size": 4}, "outputs": {"containers": ["ktx2"]}})"));
  EXPECT_EQ(engine::OutputsKeyText(plain.outputs),
            "outputs.containers=ktx2\noutputs.ktx2_format=rgba16f\n"
            "outputs.ktx2_supercompression=none\noutputs.mip_chain=resample\n");
}

}  // namespace
}  // namespace probebake
