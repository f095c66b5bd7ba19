// Compressed HDR containers (README "Containers", docs/containers.md): the BC6H codec of
// engine/containers/bc6h.h, BC6H in DDS and KTX2, ASTC HDR and zstd supercompression in KTX2, and
// the encoding error the manifest reports for every KTX2 and DDS file. Every file is read by a
// reader that is not ours: OpenImageIO's DDS reader decodes BC6H, ktx-parse reads the KTX2
// containers (fzstd inflates their zstd levels), ARM's astcenc CLI decodes the ASTC blocks.
#include <gtest/gtest.h>

// Protobuf (through spec_convert.h) before OpenImageIO (see containers_test.cpp).
// clang-format off
#include "service/spec_convert.h"
// clang-format on

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "engine/base/errors.h"
#include "engine/containers/bc6h.h"
#include "engine/containers/containers.h"
#include "engine/containers/encoding_error.h"
#include "engine/cubemap/cubemap.h"
#include "engine/pipeline/bake.h"
#include "engine/pipeline/cost.h"
#include "support/test_files.h"
#include "support/spec_cases.h"

namespace probebake {
namespace {

namespace fs = std::filesystem;
using engine::CubeMap;
namespace bc6h = engine::bc6h;

constexpr int kSize = 16;

std::string ValidatorsDir() { return std::string(PROBEBAKE_TEST_DATA) + "/../validators"; }

bool ValidatorsInstalled() {
  return fs::exists(ValidatorsDir() + "/node_modules/ktx-parse/package.json") &&
         fs::exists(ValidatorsDir() + "/node_modules/fzstd/package.json");
}

int RunNode(const std::string& script, const std::string& args) {
  return testing::RunCommand("node " + ValidatorsDir() + "/" + script + " " + args + " 2>&1");
}

void PutU32(std::string& s, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::uint32_t GetU32(const std::vector<std::byte>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(b[at + k]) << (8 * k);
  return v;
}

// A 2D BC6H_UF16 DDS (DX10 header, one mip) of width x height texels holding `blocks` (whole
// 4x4 blocks, row-major).
std::string Bc6hDds(const std::string& blocks, int width, int height) {
  std::string s = "DDS ";
  PutU32(s, 124);
  PutU32(s, 0x1 | 0x2 | 0x4 | 0x1000 | 0x80000);  // CAPS HEIGHT WIDTH PIXELFORMAT LINEARSIZE
  PutU32(s, static_cast<std::uint32_t>(height));
  PutU32(s, static_cast<std::uint32_t>(width));
  PutU32(s, static_cast<std::uint32_t>(blocks.size()));
  PutU32(s, 0);
  PutU32(s, 1);
  for (int i = 0; i < 11; ++i) PutU32(s, 0);
  PutU32(s, 32);
  PutU32(s, 0x4);
  s += "DX10";
  for (int i = 0; i < 5; ++i) PutU32(s, 0);
  PutU32(s, 0x1000);
  for (int i = 0; i < 4; ++i) PutU32(s, 0);
  for (const std::uint32_t v : {95u, 3u, 0u, 1u, 0u}) PutU32(s, v);  // BC6H_UF16, TEXTURE2D
  return s + blocks;
}

// Reads subimage 0, mip `mip` of `path` with OpenImageIO as half bits (RGB).
std::vector<std::uint16_t> ReadHalfWithOiio(const std::string& path, int mip, int* width,
                                            int* height) {
  auto in = OIIO::ImageInput::open(path);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return {};
  EXPECT_TRUE(in->seek_subimage(0, mip));
  *width = in->spec().width;
  *height = in->spec().height;
  EXPECT_EQ(in->spec().get_string_attribute("compression"), "BC6HU");
  std::vector<std::uint16_t> px(static_cast<std::size_t>(*width) * *height * 3);
  EXPECT_TRUE(in->read_image(0, mip, 0, 3, OIIO::TypeDesc::HALF, px.data())) << in->geterror();
  return px;
}

// Every mode of the format, with random endpoints, partitions and indices: OpenImageIO's BC6H
// decoder and ours must give the same half bits (BC6H defines its decoded values exactly; the
// Khronos and D3D specifications leave no rounding to the decoder).
TEST(Bc6h, DecoderAgreesWithOpenImageIoOnEveryMode) {
  // The 14 mode codes (stored from bit 0): two 2-bit ones and twelve 5-bit ones.
  const int codes[14] = {0, 1, 2, 6, 10, 14, 18, 22, 26, 30, 3, 7, 11, 15};
  constexpr int kBlocksX = 14, kBlocksY = 40;
  std::mt19937 rng(19);
  std::vector<bc6h::Block> blocks;
  for (int k = 0; k < kBlocksX * kBlocksY; ++k) {
    bc6h::Block b;
    for (std::uint8_t& v : b) v = static_cast<std::uint8_t>(rng() & 0xFF);
    const int code = codes[k % 14];
    const int bits = code < 2 ? 2 : 5;
    b[0] = static_cast<std::uint8_t>((b[0] & ~((1 << bits) - 1)) | code);
    blocks.push_back(b);
  }
  testing::ScratchDir dir("bc6h_modes");
  std::string raw;
  for (const bc6h::Block& b : blocks) raw.append(reinterpret_cast<const char*>(b.data()), 16);
  testing::WriteText(dir.File("modes.dds"), Bc6hDds(raw, 4 * kBlocksX, 4 * kBlocksY));
  int w = 0, h = 0;
  const std::vector<std::uint16_t> oiio = ReadHalfWithOiio(dir.File("modes.dds"), 0, &w, &h);
  ASSERT_EQ(w, 4 * kBlocksX);
  ASSERT_EQ(h, 4 * kBlocksY);
  int mismatches[14] = {};
  for (int by = 0; by < kBlocksY; ++by) {
    for (int bx = 0; bx < kBlocksX; ++bx) {
      float rgb[48];
      std::uint16_t half[48];
      bc6h::DecodeBlock(blocks[by * kBlocksX + bx], std::span<float, 48>(rgb, 48), half);
      for (int t = 0; t < 16; ++t) {
        const std::size_t at = (static_cast<std::size_t>(4 * by + t / 4) * w + 4 * bx + t % 4) * 3;
        for (int c = 0; c < 3; ++c) mismatches[bx] += oiio[at + c] != half[3 * t + c];
      }
    }
  }
  for (int m = 0; m < 14; ++m) EXPECT_EQ(mismatches[m], 0) << "mode " << m + 1;
}

float HalfValue(std::uint16_t bits) {
  Imath::half v;
  v.setBits(bits);
  return static_cast<float>(v);
}

// A block of one value decodes to that value exactly: mode 14 stores 16-bit endpoints, and the
// decoded half is floor(q * 31 / 64), so q = ceil(h * 64 / 31) gives back every h of [0, 0x7BFF].
TEST(Bc6h, ConstantBlocksAreExact) {
  for (int h = 0; h <= 0x7BFF; h += 37) {
    float rgb[48];
    for (int t = 0; t < 16; ++t) {
      rgb[3 * t] = HalfValue(static_cast<std::uint16_t>(h));
      rgb[3 * t + 1] = HalfValue(static_cast<std::uint16_t>(0x7BFF - h));
      rgb[3 * t + 2] = HalfValue(static_cast<std::uint16_t>(h / 2));
    }
    float out[48];
    std::uint16_t bits[48];
    bc6h::DecodeBlock(bc6h::EncodeBlock(std::span<const float, 48>(rgb, 48)),
                      std::span<float, 48>(out, 48), bits);
    for (int t = 0; t < 16; ++t) {
      ASSERT_EQ(bits[3 * t], h) << t;
      ASSERT_EQ(bits[3 * t + 1], 0x7BFF - h) << t;
      ASSERT_EQ(bits[3 * t + 2], h / 2) << t;
    }
  }
}

// A ramp in the half-bit domain (all three channels linear in one parameter, so on one line)
// spanning D = 1024 half steps (one octave) in red: the one-region mode 11 alone, endpoints at
// the ramp's ends, is within D * 2.5 / 64 = 40 of every texel (the 4-bit weights are at most 5/64
// apart) plus the endpoints' quantisation (10 bits: a step of 64 unquantised = 31 decoded, half
// of it 15.5) plus 1 for the decoder's two roundings: 57 half steps. That bound is the mode-11
// fit's (EncodeBlockInOneRegionMode); the encoder, which keeps the candidate of least squared
// error of the decoded values (bc6h.h), is not bound per texel by it, only in squared error by
// the mode-11 block.
TEST(Bc6h, RampIsWithinTheOneRegionBound) {
  // The squared error of a block's decoded values against the half values, summed as the encoder
  // sums it (per texel over the channels, then over the texels).
  const auto squared_error = [](const bc6h::Block& block, const float* rgb) {
    float out[48];
    bc6h::DecodeBlock(block, std::span<float, 48>(out, 48));
    double total = 0;
    for (int t = 0; t < 16; ++t) {
      double e = 0;
      for (int c = 0; c < 3; ++c) {
        const double d = static_cast<double>(out[3 * t + c]) - rgb[3 * t + c];
        e += d * d;
      }
      total += e;
    }
    return total;
  };
  for (int start : {0x2000, 0x3000, 0x3C00, 0x5000, 0x7000}) {
    const double span[3] = {1024.0, 512.0, 256.0};
    float rgb[48];
    double want[48];
    for (int t = 0; t < 16; ++t) {
      const double s = ((t * 7) % 16) / 15.0;  // the ramp in a scrambled texel order
      for (int c = 0; c < 3; ++c) {
        const auto bits = static_cast<std::uint16_t>(std::lround(start + span[c] * s));
        want[3 * t + c] = bits;
        rgb[3 * t + c] = HalfValue(bits);
      }
    }
    const std::span<const float, 48> in(rgb, 48);
    const bc6h::Block mode11 = bc6h::EncodeBlockInOneRegionMode(in, 11);
    EXPECT_EQ(mode11[0] & 0x1F, 3) << start;  // mode 11's code
    float out[48];
    std::uint16_t bits[48];
    bc6h::DecodeBlock(mode11, std::span<float, 48>(out, 48), bits);
    for (int k = 0; k < 48; ++k) EXPECT_LE(std::abs(bits[k] - want[k]), 57.0) << start << " " << k;
    EXPECT_LE(squared_error(bc6h::EncodeBlock(in), rgb), squared_error(mode11, rgb)) << start;
  }
}

// A smooth probe (no value above the half range: the bounds below are those of the formats).
testing::RgbImage SmoothProbe() {
  testing::RgbImage img{kSize, 6 * kSize, {}};
  img.rgb.resize(static_cast<std::size_t>(kSize) * 6 * kSize * 3);
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < kSize; ++j) {
      for (int i = 0; i < kSize; ++i) {
        float* p = img.Pixel(i, f * kSize + j);
        p[0] = 0.5f + 0.3f * static_cast<float>(f) + 0.05f * static_cast<float>(i);
        p[1] = 0.3f + 0.04f * static_cast<float>(j) + 0.1f * static_cast<float>(f % 2);
        p[2] = 0.1f + 0.5f * static_cast<float>(f) + 0.01f * static_cast<float>(i + j);
      }
    }
  }
  float* b = img.Pixel(5, engine::kPosZ * kSize + 7);  // a bright texel, inside the half range
  for (int c = 0; c < 3; ++c) b[c] = 4000.0f;
  return img;
}

// Levels 16, 8, 4 (a halving chain), or with `tiny` 16, 8, 4, 2, 1 (down to one texel).
std::string Spec(const std::string& outputs, bool tiny) {
  const std::string levels =
      tiny ? R"([{"roughness": 0.0, "size": 16}, {"roughness": 0.2, "size": 8},
                {"roughness": 0.4, "size": 4}, {"roughness": 0.7, "size": 2},
                {"roughness": 1.0, "size": 1}])"
           : R"([{"roughness": 0.0, "size": 16}, {"roughness": 0.4, "size": 8},
                {"roughness": 1.0, "size": 4}])";
  return std::string(R"({"input": {"layout": "cube_stack"},
                         "irradiance": {"size": 4, "profile": "reference"},
                         "specular": {"lobe": "ggx", "profile": "reference", "levels": )") +
         levels + R"(}, "outputs": )" + outputs + "}";
}

CubeMap ReadCube(const std::string& path) {
  const testing::RgbImage img = testing::ReadExr(path);
  CubeMap cube(img.width);
  cube.texels = img.rgb;
  return cube;
}

struct BakeOut {
  std::unique_ptr<testing::ScratchDir> dir;
  nlohmann::json manifest;
  std::vector<CubeMap> levels;
  CubeMap irradiance;
  std::string Out(const std::string& name) const { return dir->File("out/" + name); }
};

const BakeOut& Baked(const std::string& name, const std::string& outputs, bool tiny = false) {
  static std::map<std::string, std::unique_ptr<BakeOut>> bakes;
  auto& b = bakes[name];
  if (b) return *b;
  b = std::make_unique<BakeOut>();
  b->dir = std::make_unique<testing::ScratchDir>("compressed_" + name);
  testing::WriteExr(b->dir->File("probe.exr"), SmoothProbe(), true);
  const int code = testing::RunBakeInProcess(b->dir->File("probe.exr"), Spec(outputs, tiny),
                                             b->dir->File("out"));
  EXPECT_EQ(code, 0) << name;
  if (code != 0) return *b;
  b->manifest = testing::ReadJson(b->Out("manifest.json"));
  for (int l = 0; l < (tiny ? 5 : 3); ++l)
    b->levels.push_back(ReadCube(b->Out("specular_" + std::to_string(l) + ".exr")));
  b->irradiance = ReadCube(b->Out("irradiance.exr"));
  return *b;
}

const BakeOut& Bc6hBake() {
  return Baked("bc6h", R"({"containers": ["ktx2", "dds"], "ktx2_format": "bc6h",
                           "dds_format": "bc6h"})");
}

// The manifest's figures of one file: its byte size is the file's, every mip has an error.
void ExpectFileStats(const BakeOut& b, const nlohmann::json& e, int mips) {
  const std::string file = e.at("file").get<std::string>();
  EXPECT_EQ(e.at("bytes").get<std::uint64_t>(), fs::file_size(b.Out(file))) << file;
  EXPECT_TRUE(e.at("encoding_error").contains("rel_rms")) << file;
  if (mips > 0) {
    ASSERT_EQ(e.at("mips").size(), static_cast<std::size_t>(mips)) << file;
    for (const auto& m : e.at("mips")) EXPECT_TRUE(m.at("encoding_error").contains("max_rel"));
  }
}

// Bytes of one face of face size s, and the DDS cube's data offset of (face, mip) for a chain
// from kSize with `mips` mips.
std::size_t DdsOffset(int face, int mip, int mips) {
  std::size_t per_face = 0;
  for (int m = 0; m < mips; ++m) per_face += bc6h::FaceBytes(std::max(1, kSize >> m));
  std::size_t at = 148 + face * per_face;
  for (int m = 0; m < mip; ++m) at += bc6h::FaceBytes(std::max(1, kSize >> m));
  return at;
}

TEST(CompressedContainers, Bc6hDdsHeaderAndManifest) {
  const BakeOut& b = Bc6hBake();
  ASSERT_EQ(b.levels.size(), 3u);
  const nlohmann::json& dds = b.manifest.at("containers").at("dds");
  EXPECT_EQ(dds.at("format"), "bc6h");
  EXPECT_EQ(dds.at("dxgi_format"), "DXGI_FORMAT_BC6H_UF16");
  ExpectFileStats(b, dds.at("specular").at("files").at(0), 3);
  ExpectFileStats(b, dds.at("irradiance"), 0);
  const std::vector<std::byte> bytes = testing::ReadBytes(b.Out("specular.dds"));
  EXPECT_EQ(GetU32(bytes, 8) & 0x80008u, 0x80000u);  // DDSD_LINEARSIZE, not DDSD_PITCH
  EXPECT_EQ(GetU32(bytes, 20), 4u * 4u * 16u);       // linear size of mip 0: 4 x 4 blocks
  EXPECT_EQ(GetU32(bytes, 28), 3u);                  // dwMipMapCount
  EXPECT_EQ(GetU32(bytes, 128), 95u);                // DXGI_FORMAT_BC6H_UF16
  EXPECT_EQ(GetU32(bytes, 136), 0x4u);               // TEXTURECUBE
  // Face-major, each face's mips 16, 8, 4 as whole blocks: 16 + 4 + 1 blocks per face.
  EXPECT_EQ(bytes.size(), DdsOffset(6, 0, 3));
  // The irradiance cube (face size 4): one block per face.
  EXPECT_EQ(fs::file_size(b.Out("irradiance.dds")), 148u + 6u * 16u);
}

// OpenImageIO decodes the BC6H DDS: its half values are ours bit for bit, and the error of its
// decode against the float level is the manifest's. (OpenImageIO 2.4.7 reports mip m >= 1 of a DDS
// cube at the size of mip m - 1, so only mip 0, the six faces, is compared through it; the other
// mips' blocks are decoded by our decoder, checked against OpenImageIO's on every mode above.)
TEST(CompressedContainers, Bc6hDdsDecodedByOpenImageIo) {
  const BakeOut& b = Bc6hBake();
  ASSERT_EQ(b.levels.size(), 3u);
  int w = 0, h = 0;
  const std::vector<std::uint16_t> oiio = ReadHalfWithOiio(b.Out("specular.dds"), 0, &w, &h);
  ASSERT_EQ(w, kSize);
  ASSERT_EQ(h, 6 * kSize);
  const std::vector<std::byte> bytes = testing::ReadBytes(b.Out("specular.dds"));
  CubeMap ours(kSize), theirs(kSize);
  int mismatches = 0;
  for (int f = 0; f < 6; ++f) {
    std::vector<float> face(static_cast<std::size_t>(kSize) * kSize * 3);
    bc6h::DecodeImage(reinterpret_cast<const std::uint8_t*>(&bytes[DdsOffset(f, 0, 3)]), kSize,
                      face.data());
    for (int j = 0; j < kSize; ++j) {
      for (int i = 0; i < kSize; ++i) {
        for (int c = 0; c < 3; ++c) {
          const std::uint16_t t =
              oiio[(static_cast<std::size_t>(f * kSize + j) * kSize + i) * 3 + c];
          theirs.Texel(f, i, j)[c] = HalfValue(t);
          ours.Texel(f, i, j)[c] = face[(static_cast<std::size_t>(j) * kSize + i) * 3 + c];
          mismatches += Imath::half(ours.Texel(f, i, j)[c]).bits() != t;
        }
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
  const engine::EncodingError e = engine::MeasureCubeEncodingError(b.levels[0], theirs);
  const nlohmann::json& m0 =
      b.manifest["containers"]["dds"]["specular"]["files"][0]["mips"][0]["encoding_error"];
  // The same sums over the same values: equal up to the printing of doubles in JSON.
  EXPECT_NEAR(e.rel_rms, m0.at("rel_rms").get<double>(), 1e-12 * e.rel_rms);
  EXPECT_NEAR(e.max_abs, m0.at("max_abs").get<double>(), 1e-12 * e.max_abs);
  EXPECT_GT(e.rel_rms, 0.0);  // BC6H is lossy on this probe: a zero would mean no encoding ran
}

// Every mip of a chain down to 1x1, each face cut out of the cube DDS as a 2D DDS of its own
// size: a 2x2 or 1x1 mip is one whole block, found at the offset the DDS layout gives (face-major,
// mips largest first), and OpenImageIO decodes each to our half values bit for bit; the error of
// its decode against each float mip is the manifest's figure for that mip.
TEST(CompressedContainers, Bc6hDdsMipsDownToOneTexel) {
  const BakeOut& b = Baked("bc6h_tiny", R"({"containers": ["dds"], "dds_format": "bc6h"})", true);
  ASSERT_EQ(b.levels.size(), 5u);
  const std::vector<std::byte> bytes = testing::ReadBytes(b.Out("specular.dds"));
  EXPECT_EQ(GetU32(bytes, 28), 5u);             // dwMipMapCount
  EXPECT_EQ(bytes.size(), DdsOffset(6, 0, 5));  // 16 + 4 + 1 + 1 + 1 blocks per face
  EXPECT_EQ(bytes.size(), 148u + 6u * 23u * 16u);
  const nlohmann::json& mips = b.manifest["containers"]["dds"]["specular"]["files"][0]["mips"];
  ASSERT_EQ(mips.size(), 5u);
  for (int m = 0; m < 5; ++m) {
    const int s = kSize >> m;
    CubeMap theirs(s);
    int mismatches = 0;
    for (int f = 0; f < 6; ++f) {
      const std::size_t at = DdsOffset(f, m, 5);
      const std::string blocks(reinterpret_cast<const char*>(&bytes[at]), bc6h::FaceBytes(s));
      const std::string file =
          b.dir->File("m" + std::to_string(m) + "f" + std::to_string(f) + ".dds");
      testing::WriteText(file, Bc6hDds(blocks, s, s));
      int w = 0, h = 0;
      const std::vector<std::uint16_t> oiio = ReadHalfWithOiio(file, 0, &w, &h);
      ASSERT_EQ(w, s);
      ASSERT_EQ(h, s);
      std::vector<float> ours(static_cast<std::size_t>(s) * s * 3);
      bc6h::DecodeImage(reinterpret_cast<const std::uint8_t*>(blocks.data()), s, ours.data());
      for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i) {
          for (int c = 0; c < 3; ++c) {
            const std::size_t k = (static_cast<std::size_t>(j) * s + i) * 3 + c;
            theirs.Texel(f, i, j)[c] = HalfValue(oiio[k]);
            mismatches += Imath::half(ours[k]).bits() != oiio[k];
          }
        }
      }
    }
    EXPECT_EQ(mismatches, 0) << "mip " << m;
    EXPECT_FALSE(mips[m]["resampled"].get<bool>());
    const engine::EncodingError e = engine::MeasureCubeEncodingError(b.levels[m], theirs);
    const nlohmann::json& want = mips[m]["encoding_error"];
    EXPECT_NEAR(e.rel_rms, want.at("rel_rms").get<double>(), 1e-12 * e.rel_rms + 1e-300) << m;
    EXPECT_NEAR(e.max_abs, want.at("max_abs").get<double>(), 1e-12 * e.max_abs + 1e-300) << m;
    EXPECT_EQ(e.texels, want.at("texels").get<std::int64_t>()) << m;
  }
}

// The BC6H KTX2 file: ktx-parse reads the container (VK_FORMAT_BC6H_UFLOAT_BLOCK, the BC6H DFD,
// block-sized levels) and its levels are the blocks of the DDS file OpenImageIO decoded.
TEST(CompressedContainers, Bc6hKtx2ReadByKtxParse) {
  ASSERT_TRUE(ValidatorsInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  const BakeOut& b = Bc6hBake();
  ASSERT_EQ(b.levels.size(), 3u);
  const nlohmann::json& ktx = b.manifest.at("containers").at("ktx2");
  EXPECT_EQ(ktx.at("vk_format"), "VK_FORMAT_BC6H_UFLOAT_BLOCK");
  ExpectFileStats(b, ktx.at("specular").at("files").at(0), 3);
  const std::string dump = b.dir->File("bc6h_levels.json");
  const nlohmann::json files = {
      {"files",
       {{{"path", b.Out("specular.ktx2")},
         {"format", "bc6h"},
         {"size", kSize},
         {"levels", 3},
         {"blocks_dump", dump}},
        {{"path", b.Out("irradiance.ktx2")}, {"format", "bc6h"}, {"size", 4}, {"levels", 1}}}}};
  testing::WriteText(b.dir->File("ktx2_expected.json"), files.dump());
  ASSERT_EQ(RunNode("check_ktx2.mjs", b.dir->File("ktx2_expected.json")), 0);
  const nlohmann::json levels = nlohmann::json::parse(testing::ReadText(dump));
  const std::vector<std::byte> dds = testing::ReadBytes(b.Out("specular.dds"));
  for (int m = 0; m < 3; ++m) {
    // Base64 of the level, compared with the DDS faces' blocks of that mip, face by face.
    std::string raw;
    for (int f = 0; f < 6; ++f) {
      const std::size_t at = DdsOffset(f, m, 3);
      raw.append(reinterpret_cast<const char*>(&dds[at]), bc6h::FaceBytes(kSize >> m));
    }
    std::string b64;
    static const char* kAlphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    for (std::size_t i = 0; i < raw.size(); i += 3) {
      std::uint32_t v = static_cast<std::uint8_t>(raw[i]) << 16;
      if (i + 1 < raw.size()) v |= static_cast<std::uint8_t>(raw[i + 1]) << 8;
      if (i + 2 < raw.size()) v |= static_cast<std::uint8_t>(raw[i + 2]);
      b64 += kAlphabet[(v >> 18) & 63];
      b64 += kAlphabet[(v >> 12) & 63];
      b64 += i + 1 < raw.size() ? kAlphabet[(v >> 6) & 63] : '=';
      b64 += i + 2 < raw.size() ? kAlphabet[v & 63] : '=';
    }
    EXPECT_EQ(levels.at(m).get<std::string>(), b64) << "mip " << m;
  }
}

std::vector<std::uint8_t> FromBase64(const std::string& s) {
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char ch : s) {
    int v;
    if (ch >= 'A' && ch <= 'Z')
      v = ch - 'A';
    else if (ch >= 'a' && ch <= 'z')
      v = ch - 'a' + 26;
    else if (ch >= '0' && ch <= '9')
      v = ch - '0' + 52;
    else if (ch == '+')
      v = 62;
    else if (ch == '/')
      v = 63;
    else
      continue;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

// ASTC 4x4 HDR, zstd-supercompressed: ktx-parse reads the container, fzstd inflates the levels,
// and ARM's astcenc CLI (-dh: HDR RGB, LDR alpha, the profile the file is encoded with)
// decompresses mip 0's six faces from .astc files made of the inflated blocks. Its decode
// against the float level gives the manifest's mip-0 error: the ASTC HDR decode is defined to
// the bit and the CLI writes it as half EXR, which holds the decoded FP16 values exactly.
TEST(CompressedContainers, AstcHdrKtx2DecodedByAstcenc) {
  ASSERT_TRUE(ValidatorsInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  ASSERT_EQ(testing::RunCommand("astcenc -help > /dev/null 2>&1"), 0)
      << "the astcenc CLI is missing (scripts/packages.txt)";
  const BakeOut& b = Baked("astc", R"({"containers": ["ktx2"], "ktx2_format": "astc_4x4_hdr",
                                       "ktx2_supercompression": "zstd"})");
  ASSERT_EQ(b.levels.size(), 3u);
  const nlohmann::json& ktx = b.manifest.at("containers").at("ktx2");
  EXPECT_EQ(ktx.at("vk_format"), "VK_FORMAT_ASTC_4x4_SFLOAT_BLOCK_EXT");
  EXPECT_EQ(ktx.at("supercompression"), "zstd");
  ExpectFileStats(b, ktx.at("specular").at("files").at(0), 3);
  const std::string dump = b.dir->File("astc_levels.json");
  const nlohmann::json files = {{"files",
                                 {{{"path", b.Out("specular.ktx2")},
                                   {"format", "astc_4x4_hdr"},
                                   {"supercompression", "zstd"},
                                   {"size", kSize},
                                   {"levels", 3},
                                   {"blocks_dump", dump}},
                                  {{"path", b.Out("irradiance.ktx2")},
                                   {"format", "astc_4x4_hdr"},
                                   {"supercompression", "zstd"},
                                   {"size", 4},
                                   {"levels", 1}}}}};
  testing::WriteText(b.dir->File("ktx2_expected.json"), files.dump());
  ASSERT_EQ(RunNode("check_ktx2.mjs", b.dir->File("ktx2_expected.json")), 0);
  const std::vector<std::uint8_t> level0 =
      FromBase64(nlohmann::json::parse(testing::ReadText(dump)).at(0).get<std::string>());
  const std::size_t face_bytes = (kSize / 4) * (kSize / 4) * 16;
  ASSERT_EQ(level0.size(), 6 * face_bytes);
  CubeMap decoded(kSize);
  for (int f = 0; f < 6; ++f) {
    // The .astc file: magic 0x5CA1AB13, block 4x4x1, then x, y, z sizes as 24-bit integers.
    std::string astc;
    PutU32(astc, 0x5CA1AB13u);
    astc += std::string{4, 4, 1};
    for (const int d : {kSize, kSize, 1}) {
      astc.push_back(static_cast<char>(d & 0xFF));
      astc.push_back(static_cast<char>((d >> 8) & 0xFF));
      astc.push_back(static_cast<char>((d >> 16) & 0xFF));
    }
    astc.append(reinterpret_cast<const char*>(&level0[f * face_bytes]), face_bytes);
    const std::string in = b.dir->File("face" + std::to_string(f) + ".astc");
    const std::string out = b.dir->File("face" + std::to_string(f) + ".exr");
    testing::WriteText(in, astc);
    ASSERT_EQ(testing::RunCommand("astcenc -dh " + in + " " + out + " > /dev/null 2>&1"), 0);
    const testing::RgbImage img = testing::ReadExr(out);
    ASSERT_EQ(img.width, kSize);
    ASSERT_EQ(img.height, kSize);
    for (int j = 0; j < kSize; ++j)
      for (int i = 0; i < kSize; ++i)
        for (int c = 0; c < 3; ++c) decoded.Texel(f, i, j)[c] = img.Pixel(i, j)[c];
  }
  const engine::EncodingError e = engine::MeasureCubeEncodingError(b.levels[0], decoded);
  const nlohmann::json& m0 = ktx["specular"]["files"][0]["mips"][0]["encoding_error"];
  EXPECT_NEAR(e.rel_rms, m0.at("rel_rms").get<double>(), 1e-12 * e.rel_rms);
  EXPECT_NEAR(e.max_abs, m0.at("max_abs").get<double>(), 1e-12 * e.max_abs);
  EXPECT_GT(e.rel_rms, 0.0);
}

// zstd supercompression changes the bytes stored, not the texels: every level inflated by fzstd
// equals the same level of the uncompressed file; and the rgba16f error is half rounding's.
TEST(CompressedContainers, ZstdLevelsInflateToTheUncompressedLevels) {
  ASSERT_TRUE(ValidatorsInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  const BakeOut& plain = Baked("rgba16f", R"({"containers": ["ktx2", "dds"]})");
  const BakeOut& packed = Baked("rgba16f_zstd", R"({"containers": ["ktx2"],
                                                    "ktx2_supercompression": "zstd"})");
  ASSERT_EQ(plain.levels.size(), 3u);
  ASSERT_EQ(packed.levels.size(), 3u);
  nlohmann::json files = nlohmann::json::array();
  for (const char* name : {"specular.ktx2", "irradiance.ktx2"}) {
    files.push_back({{"path", packed.Out(name)},
                     {"format", "rgba16f"},
                     {"supercompression", "zstd"},
                     {"size", std::string(name) == "specular.ktx2" ? kSize : 4},
                     {"levels", std::string(name) == "specular.ktx2" ? 3 : 1},
                     {"same_levels_as", plain.Out(name)}});
  }
  testing::WriteText(packed.dir->File("ktx2_expected.json"),
                     nlohmann::json{{"files", files}}.dump());
  EXPECT_EQ(RunNode("check_ktx2.mjs", packed.dir->File("ktx2_expected.json")), 0);
  EXPECT_LT(fs::file_size(packed.Out("specular.ktx2")), fs::file_size(plain.Out("specular.ktx2")));
  // Half rounding of normal values is within 2^-11 relative, per value, hence for the norms of
  // every texel and for the RMS; no value of this probe is near the half range's ends.
  for (const auto* e : {&plain.manifest["containers"]["ktx2"]["specular"]["files"][0],
                        &plain.manifest["containers"]["dds"]["specular"]["files"][0],
                        &packed.manifest["containers"]["ktx2"]["specular"]["files"][0]}) {
    EXPECT_LE((*e)["encoding_error"]["max_rel"].get<double>(), 1.0 / 2048.0) << *e;
    EXPECT_GT((*e)["encoding_error"]["rel_rms"].get<double>(), 0.0) << *e;
    EXPECT_EQ((*e)["half_clamped"], 0);
  }
}

using testing::ExpectSpecError;

TEST(CompressedContainers, BadFormatsNameTheField) {
  const std::string sh = R"("sh": {"order": 3})";
  ExpectSpecError("{" + sh + R"(, "outputs": {"ktx2_format": "bc6h_sf16"}})",
                  "outputs.ktx2_format");
  ExpectSpecError("{" + sh + R"(, "outputs": {"ktx2_format": "astc"}})", "outputs.ktx2_format");
  // ASTC is a KTX2 format only.
  ExpectSpecError("{" + sh + R"(, "outputs": {"dds_format": "astc_4x4_hdr"}})",
                  "outputs.dds_format");
  ExpectSpecError("{" + sh + R"(, "outputs": {"ktx2_supercompression": "zlib"}})",
                  "outputs.ktx2_supercompression");
  ExpectSpecError("{" + sh + R"(, "outputs": {"ktx2_supercompression": "ZSTD"}})",
                  "outputs.ktx2_supercompression");
}

// A BC6H DDS file needs a top level whose size is a multiple of 4 (docs/containers.md, "In DDS"):
// the spec check names the size field, and the mips below 4 of a chain from 16 stay allowed.
TEST(CompressedContainers, Bc6hDdsNeedsTopLevelsOfMultiplesOfFour) {
  const auto spec = [](const std::string& irradiance, const std::string& levels,
                       const std::string& chain) {
    return R"({"irradiance": {"size": )" + irradiance +
           R"(}, "specular": {"lobe": "ggx", "levels": )" + levels +
           R"(}, "outputs": {"containers": ["dds"], "dds_format": "bc6h", "mip_chain": ")" + chain +
           R"("}})";
  };
  const std::string chain16 = R"([{"roughness": 0, "size": 16}, {"roughness": 0.5, "size": 2},
                                  {"roughness": 1, "size": 1}])";
  EXPECT_NO_THROW(
      (void)service::ToEngineJob(service::ParseSpecJson(spec("4", chain16, "resample"))));
  ExpectSpecError(spec("2", chain16, "resample"), "irradiance.size");
  ExpectSpecError(spec("6", chain16, "resample"), "irradiance.size");
  ExpectSpecError(spec("4", chain16, "per_level"), "specular.levels[1].size");
  ExpectSpecError(
      spec("4", R"([{"roughness": 0, "size": 6}, {"roughness": 1, "size": 2}])", "resample"),
      "specular.levels[0].size");
  // The same sizes in KTX2 or in a rgba16f DDS are fine.
  const std::string ktx2 = R"({"irradiance": {"size": 6}, "specular": {"lobe": "ggx", "levels": )" +
                           chain16 +
                           R"(}, "outputs": {"containers": ["ktx2", "dds"], "ktx2_format": "bc6h",
                           "mip_chain": "per_level"}})";
  EXPECT_NO_THROW((void)service::ToEngineJob(service::ParseSpecJson(ktx2)));
}

// A size known only at bake time (here a level whose size Resolve derives) is refused by
// WriteContainers, naming outputs.dds_format, before any file is written.
TEST(CompressedContainers, Bc6hDdsRefusesADerivedTopLevelNotAMultipleOfFour) {
  for (const int size : {2, 6}) {
    engine::BakeResult result;
    engine::OutputsJob outputs;
    outputs.containers = {engine::Container::kDds};
    outputs.dds_format = engine::Ktx2Format::kBc6h;
    result.job.outputs = outputs;
    result.specular.push_back({CubeMap(size), {}, std::nullopt});
    result.specular.push_back({CubeMap(1), {}, std::nullopt});
    engine::OutputFiles out;
    try {
      (void)engine::WriteContainers(result, out);
      ADD_FAILURE() << "accepted a level 0 of size " << size;
    } catch (const engine::EngineError& e) {
      EXPECT_EQ(e.code(), engine::ErrorCode::kInvalidSpec);
      EXPECT_EQ(std::string(e.what()).rfind("outputs.dds_format", 0), 0u) << e.what();
    }
    EXPECT_TRUE(out.files().empty());
    // The same chain in rgba16f is written.
    result.job.outputs->dds_format = engine::Ktx2Format::kRgba16f;
    engine::OutputFiles half_out;
    EXPECT_NO_THROW((void)engine::WriteContainers(result, half_out)) << size;
  }
}

TEST(CompressedContainers, FormatsAndSupercompressionAreInTheCacheKey) {
  const auto key = [](const std::string& outputs) {
    const std::string spec = std::string(R"({"sh": {"order": 3}, "specular": {"lobe": "ggx",
        "levels": [{"roughness": 0.0, "size": 16}]}, "outputs": )") +
                             outputs + "}";
    return engine::CanonicalKeyText(service::ToEngineJob(service::ParseSpecJson(spec)), "sha256:00",
                                    engine::EngineIdentity{});
  };
  const std::string ktx = key(R"({"containers": ["ktx2"]})");
  EXPECT_NE(ktx, key(R"({"containers": ["ktx2"], "ktx2_format": "bc6h"})"));
  EXPECT_NE(ktx, key(R"({"containers": ["ktx2"], "ktx2_format": "astc_4x4_hdr"})"));
  EXPECT_NE(ktx, key(R"({"containers": ["ktx2"], "ktx2_supercompression": "zstd"})"));
  EXPECT_EQ(ktx, key(R"({"containers": ["ktx2"], "ktx2_supercompression": "none"})"));
  EXPECT_NE(key(R"({"containers": ["dds"]})"),
            key(R"({"containers": ["dds"], "dds_format": "bc6h"})"));
  // Supercompression belongs to KTX2: without it, the field does not change the key.
  EXPECT_EQ(key(R"({"containers": ["dds"]})"),
            key(R"({"containers": ["dds"], "ktx2_supercompression": "zstd"})"));
}

// A 4096 x 2048 lat-long probe baked at face 1024, for the admission estimate.
engine::ProbeShape LatLongShape1024() {
  engine::ProbeShape shape;
  shape.width = 4096;
  shape.height = 2048;
  shape.channels = 3;
  shape.layout = engine::Layout::kLatLong;
  shape.native_face = 1024;
  shape.face_size = 1024;
  return shape;
}

// The admission estimate's "outputs.containers" seconds for `job` on that probe.
double ContainerSeconds(const engine::Job& job) {
  const engine::ProbeShape shape = LatLongShape1024();
  for (const engine::CostItem& item : engine::EstimateJobCost(job, shape, false).items)
    if (item.field == "outputs.containers") return item.seconds;
  ADD_FAILURE() << "no outputs.containers item";
  return 0.0;
}

// The admission estimate charges the block formats their encode rate (docs/containers.md,
// "Cost"): a face-1024 mirror level in BC6H is 6 x 1024^2 texels at 1e5 texels/s, 62.9 s more
// than the same level in rgba16f; in both containers the same (one encode serves both files), and
// twice that with BC6H in DDS and ASTC (at 2.5e5 texels/s) in KTX2.
TEST(CompressedContainers, EncodeTimeIsChargedInTheEstimate) {
  const auto seconds = [](engine::Ktx2Format ktx2, engine::Ktx2Format dds, bool both) {
    engine::Job job;
    job.specular = engine::SpecularJob{};
    engine::SpecularLevelJob level;
    level.roughness = 0.0;
    level.size = 1024;
    job.specular->levels.push_back(level);
    engine::OutputsJob outputs;
    outputs.containers = both ? std::vector{engine::Container::kKtx2, engine::Container::kDds}
                              : std::vector{engine::Container::kKtx2};
    outputs.ktx2_format = ktx2;
    outputs.dds_format = dds;
    job.outputs = outputs;
    return ContainerSeconds(job);
  };
  using F = engine::Ktx2Format;
  const double texels = 6.0 * 1024 * 1024;
  const double half = seconds(F::kRgba16f, F::kRgba16f, true);
  // The figures are sums of a few doubles: a relative 1e-9 leaves only their rounding.
  const auto near = [](double v, double expected) { EXPECT_NEAR(v, expected, 1e-9 * expected); };
  near(seconds(F::kBc6h, F::kRgba16f, false) - seconds(F::kRgba16f, F::kRgba16f, false),
       texels / 1e5);
  near(seconds(F::kBc6h, F::kBc6h, true) - half, texels / 1e5);
  near(seconds(F::kAstc4x4Hdr, F::kBc6h, true) - half, texels / 1e5 + texels / 2.5e5);
  near(seconds(F::kAstc4x4Hdr, F::kRgba16f, true) - half, texels / 2.5e5);
}

// With mip_chain "resample" the container files hold the chain from level 0, 6 max(1, S0 >> i)^2
// texels for mip i, not the levels' own texels (docs/containers.md, "Cost"): levels of sizes
// 1024, 1, 1, 1 make a chain of 6 (1024^2 + 512^2 + 256^2 + 128^2) = 8355840 texels, which BC6H
// encodes at 1e5 texels/s; with "per_level" the files hold the levels, 6 (1024^2 + 3) texels.
TEST(CompressedContainers, EncodeTimeIsChargedOnTheResampledChain) {
  const auto seconds = [](engine::Ktx2Format fmt, engine::MipChain chain) {
    engine::Job job;
    job.specular = engine::SpecularJob{};
    for (const int size : {1024, 1, 1, 1}) {
      engine::SpecularLevelJob level;
      level.roughness = size == 1024 ? 0.0 : 1.0;
      level.size = size;
      job.specular->levels.push_back(level);
    }
    engine::OutputsJob outputs;
    outputs.containers = {engine::Container::kKtx2};
    outputs.ktx2_format = fmt;
    outputs.mip_chain = chain;
    job.outputs = outputs;
    return ContainerSeconds(job);
  };
  using F = engine::Ktx2Format;
  const double chain = 6.0 * (1024 * 1024 + 512 * 512 + 256 * 256 + 128 * 128);
  const double levels = 6.0 * (1024 * 1024 + 3);
  const auto extra = [&](engine::MipChain c) {
    return seconds(F::kBc6h, c) - seconds(F::kRgba16f, c);
  };
  // The figures are sums of a few doubles: a relative 1e-9 leaves only their rounding.
  EXPECT_NEAR(extra(engine::MipChain::kResample), chain / 1e5, 1e-9 * chain / 1e5);
  EXPECT_NEAR(extra(engine::MipChain::kPerLevel), levels / 1e5, 1e-9 * levels / 1e5);
}

// What the KTX2 and DDS writers hold is charged (docs/containers.md, "Cost"): per texel of the
// files 16 bytes of each file (the widest texel), and while one is written its encoded mips (16)
// and one decoded float mip (12), plus 16 for the KTX2 files kept for DDS when both share one
// encode. A face-1024 mirror level, the only output: 6 x 1024^2 texels.
TEST(CompressedContainers, WritersMemoryIsCharged) {
  const engine::ProbeShape shape = LatLongShape1024();
  const auto bytes = [&](std::vector<engine::Container> containers, engine::Ktx2Format dds) {
    engine::Job job;
    job.specular = engine::SpecularJob{};
    engine::SpecularLevelJob level;
    level.roughness = 0.0;
    level.size = 1024;
    job.specular->levels.push_back(level);
    engine::OutputsJob outputs;
    outputs.containers = containers;
    outputs.dds_format = dds;
    job.outputs = outputs;
    for (const engine::CostItem& item : engine::EstimateJobCost(job, shape, false).items)
      if (item.field == "outputs.containers") return item.bytes;
    ADD_FAILURE() << "no outputs.containers item";
    return std::int64_t{0};
  };
  using C = engine::Container;
  using F = engine::Ktx2Format;
  const std::int64_t texels = 6 * 1024 * 1024;
  EXPECT_EQ(bytes({C::kKtx2}, F::kRgba16f), texels * (16 + 16 + 12));
  EXPECT_EQ(bytes({C::kKtx2, C::kDds}, F::kRgba32f), texels * (2 * 16 + 16 + 12));
  EXPECT_EQ(bytes({C::kKtx2, C::kDds}, F::kRgba16f), texels * (2 * 16 + 2 * 16 + 12));
}

}  // namespace
}  // namespace probebake
