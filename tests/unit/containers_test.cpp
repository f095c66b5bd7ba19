// Container files (engine/containers/, README "Containers"), each read back by a reader that is
// not ours: KTX2 by npm ktx-parse and glTF by npm gltf-validator (node scripts in
// tests/validators, installed by scripts/install-deps.sh with `npm ci`), DDS, the OpenEXR cube
// envmap and the glTF's PNG faces by OpenImageIO / OpenEXR. Values are compared with the
// canonical EXR files of the same bake.
#include <gtest/gtest.h>

// Protobuf (through spec_convert.h) before OpenImageIO: OIIO's farmhash.h #undefs the bswap_32 /
// bswap_64 of <byteswap.h>, whose include guard then keeps protobuf's port.h from seeing them.
#include "service/spec_convert.h"

#include <Imath/ImathBox.h>
#include <Imath/half.h>
#include <OpenEXR/ImfEnvmap.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "engine/pipeline/bake.h"
#include "engine/containers/containers.h"
#include "engine/cubemap/cubemap.h"
#include "engine/base/errors.h"
#include "engine/image/image.h"
#include "support/test_files.h"
#include "support/spec_cases.h"

namespace probebake {
namespace {

namespace fs = std::filesystem;
using engine::CubeMap;

constexpr int kProbeSize = 16;
// A probe texel far above the half range (1e6 > 65504) and the RGBD range (255).
constexpr float kBright[3] = {1.0e6f, 2.0e5f, 7.0e4f};

std::string ValidatorsDir() { return std::string(PROBEBAKE_TEST_DATA) + "/../validators"; }

// node runs a script of tests/validators; its output goes to the test log.
int RunNode(const std::string& script, const std::string& args) {
  return testing::RunCommand("node " + ValidatorsDir() + "/" + script + " " + args + " 2>&1");
}

bool ValidatorsInstalled() {
  return fs::exists(ValidatorsDir() + "/node_modules/ktx-parse/package.json") &&
         fs::exists(ValidatorsDir() + "/node_modules/gltf-validator/package.json");
}

// A cube-stack probe: a smooth pattern that differs per face and channel, plus one bright texel
// on +Z.
testing::RgbImage MakeProbe() {
  testing::RgbImage img{kProbeSize, 6 * kProbeSize, {}};
  img.rgb.resize(static_cast<std::size_t>(kProbeSize) * 6 * kProbeSize * 3);
  for (int f = 0; f < 6; ++f) {
    for (int j = 0; j < kProbeSize; ++j) {
      for (int i = 0; i < kProbeSize; ++i) {
        float* p = img.Pixel(i, f * kProbeSize + j);
        p[0] = 0.5f + 0.3f * static_cast<float>(f) + 0.01f * static_cast<float>(i);
        p[1] = 0.3f + 0.02f * static_cast<float>(j) + 0.1f * static_cast<float>(f % 2);
        p[2] = 0.1f + 0.05f * static_cast<float>(f) + 0.005f * static_cast<float>(i + j);
      }
    }
  }
  float* b = img.Pixel(5, engine::kPosZ * kProbeSize + 7);
  for (int c = 0; c < 3; ++c) b[c] = kBright[c];
  return img;
}

// Level sizes 16, 8, 2: not a halving chain, so the "resample" chain is 16, 8, 4 with level 2
// replicated 2 -> 4.
const char* const kSpecular =
    R"("specular": {"lobe": "ggx", "profile": "reference",
                   "levels": [{"roughness": 0.0, "size": 16}, {"roughness": 0.4, "size": 8},
                              {"roughness": 1.0, "size": 2}]})";

std::string Spec(const std::string& outputs) {
  return std::string(R"({"input": {"layout": "cube_stack"},
                         "irradiance": {"size": 4, "profile": "reference"},
                         "sh": {"order": 3}, )") +
         kSpecular + R"(, "outputs": )" + outputs + "}";
}

CubeMap ReadCube(const std::string& path) {
  const testing::RgbImage img = testing::ReadExr(path);
  CubeMap cube(img.width);
  EXPECT_EQ(img.height, 6 * img.width) << path;
  cube.texels = img.rgb;
  return cube;
}

// The outputs of one bake of MakeProbe() with Spec(outputs), made once per test program.
struct BakeOut {
  std::unique_ptr<testing::ScratchDir> dir;
  nlohmann::json manifest;
  std::vector<CubeMap> levels;  // the canonical specular EXR files
  CubeMap irradiance;
  std::string Out(const std::string& name) const { return dir->File("out/" + name); }

  // Texel (f, i, j) of mip m of the resampled chain 16, 8, 4: the canonical level m, replicated
  // where the level is smaller than the mip.
  const float* ChainTexel(int m, int f, int i, int j) const {
    const CubeMap& level = levels[static_cast<std::size_t>(m)];
    const int s = kProbeSize >> m;
    return level.Texel(f, i * level.size / s, j * level.size / s);
  }
  // Channel values above 65504 in the chain.
  std::int64_t ChainValuesAboveHalfMax() const {
    std::int64_t n = 0;
    for (int m = 0; m < 3; ++m) {
      const int s = kProbeSize >> m;
      for (int f = 0; f < 6; ++f)
        for (int j = 0; j < s; ++j)
          for (int i = 0; i < s; ++i)
            for (int c = 0; c < 3; ++c) n += ChainTexel(m, f, i, j)[c] > engine::kHalfMax;
    }
    return n;
  }
};

const BakeOut& Baked(const std::string& name, const std::string& spec) {
  static std::map<std::string, std::unique_ptr<BakeOut>> bakes;
  auto& b = bakes[name];
  if (b) return *b;
  b = std::make_unique<BakeOut>();
  b->dir = std::make_unique<testing::ScratchDir>("containers_" + name);
  testing::WriteExr(b->dir->File("probe.exr"), MakeProbe(), true);
  const int code = testing::RunBakeInProcess(b->dir->File("probe.exr"), spec, b->dir->File("out"));
  EXPECT_EQ(code, 0) << name;
  if (code != 0) return *b;
  b->manifest = testing::ReadJson(b->Out("manifest.json"));
  for (std::size_t l = 0;
       b->manifest.contains("specular") && l < b->manifest["specular"]["levels"].size(); ++l) {
    b->levels.push_back(ReadCube(b->Out("specular_" + std::to_string(l) + ".exr")));
  }
  if (b->manifest.contains("irradiance")) b->irradiance = ReadCube(b->Out("irradiance.exr"));
  return *b;
}

const BakeOut& AllContainers() {
  return Baked("all", Spec(R"({"containers": ["sh_json", "ktx2", "dds", "exr_mip", "gltf"]})"));
}

class ContainersBake : public ::testing::Test {
 protected:
  void SetUp() override {
    b_ = &AllContainers();
    ASSERT_EQ(b_->levels.size(), 3u);
  }
  std::string Out(const std::string& name) const { return b_->Out(name); }
  const float* ChainTexel(int m, int f, int i, int j) const { return b_->ChainTexel(m, f, i, j); }
  const BakeOut* b_ = nullptr;
};

TEST_F(ContainersBake, ManifestListsEveryFileWritten) {
  const nlohmann::json& c = b_->manifest.at("containers");
  std::set<std::string> listed;
  for (const auto& f : c.at("files")) listed.insert(f.get<std::string>());
  std::set<std::string> expected = {
      "specular.ktx2",       "irradiance.ktx2",       "specular.dds", "irradiance.dds",
      "specular_envmap.exr", "irradiance_envmap.exr", "probe.gltf",   "sh.json"};
  for (int m = 0; m < 3; ++m)
    for (int f = 0; f < 6; ++f)
      expected.insert("probe_m" + std::to_string(m) + "_f" + std::to_string(f) + ".png");
  EXPECT_EQ(listed, expected);
  // The folder holds exactly the canonical files, the manifest and the listed containers.
  std::set<std::string> present;
  for (const auto& e : fs::directory_iterator(b_->dir->File("out")))
    present.insert(e.path().filename().string());
  std::set<std::string> all = expected;
  for (const char* f :
       {"manifest.json", "irradiance.exr", "specular_0.exr", "specular_1.exr", "specular_2.exr"})
    all.insert(f);
  EXPECT_EQ(present, all);
  // The chain: level 2 (2 px) is resampled to mip 2 (4 px); the others are the levels as baked.
  const nlohmann::json& mips = c.at("ktx2").at("specular").at("files").at(0).at("mips");
  ASSERT_EQ(mips.size(), 3u);
  EXPECT_EQ(mips[0].at("size"), 16);
  EXPECT_EQ(mips[1].at("resampled"), false);
  EXPECT_EQ(mips[2].at("size"), 4);
  EXPECT_EQ(mips[2].at("source_size"), 2);
  EXPECT_EQ(mips[2].at("resampled"), true);
}

// Half precision: round to nearest of a normal binary16 value is within 2^-11 relative (10
// stored mantissa bits); every value of this probe's outputs is far above the smallest normal
// (6.1e-5). Values above 65504 are 65504 exactly.
constexpr double kHalfRel = 1.0 / 2048.0;

nlohmann::json Sample(int level, int face, int x, int y, const float* rgb, double tol) {
  nlohmann::json v = nlohmann::json::array();
  for (int c = 0; c < 3; ++c) {
    v.push_back(std::min(static_cast<double>(rgb[c]), tol > 0
                                                          ? static_cast<double>(engine::kHalfMax)
                                                          : static_cast<double>(rgb[c])));
  }
  return {{"level", level}, {"face", face}, {"x", x}, {"y", y}, {"rgb", v}, {"tolerance_rel", tol}};
}

TEST_F(ContainersBake, Ktx2ReadByKtxParse) {
  ASSERT_TRUE(ValidatorsInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  nlohmann::json spec_file = {{"path", Out("specular.ktx2")},
                              {"format", "rgba16f"},
                              {"size", 16},
                              {"levels", 3},
                              {"samples", nlohmann::json::array()}};
  for (int m = 0; m < 3; ++m) {
    const int s = kProbeSize >> m;
    for (int f = 0; f < 6; ++f) {
      for (const auto& [i, j] : {std::pair{0, 0}, std::pair{s - 1, s - 1}, std::pair{s / 2, s / 3},
                                 std::pair{s - 1, 0}}) {
        spec_file["samples"].push_back(Sample(m, f, i, j, ChainTexel(m, f, i, j), kHalfRel));
      }
    }
  }
  // The bright texel: clamped to 65504 in every channel.
  spec_file["samples"].push_back(
      Sample(0, engine::kPosZ, 5, 7, ChainTexel(0, engine::kPosZ, 5, 7), kHalfRel));
  nlohmann::json irr_file = {{"path", Out("irradiance.ktx2")},
                             {"format", "rgba16f"},
                             {"size", 4},
                             {"levels", 1},
                             {"samples", nlohmann::json::array()}};
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        irr_file["samples"].push_back(Sample(0, f, i, j, b_->irradiance.Texel(f, i, j), kHalfRel));
  const std::string expected = b_->dir->File("ktx2_expected.json");
  testing::WriteText(expected, nlohmann::json{{"files", {spec_file, irr_file}}}.dump());
  EXPECT_EQ(RunNode("check_ktx2.mjs", expected), 0);

  const std::int64_t above = b_->ChainValuesAboveHalfMax();
  EXPECT_GE(above, 3);  // at least the bright texel of the mirror level
  EXPECT_EQ(b_->manifest["containers"]["ktx2"]["specular"]["files"][0]["half_clamped"], above);
  EXPECT_EQ(b_->manifest["containers"]["dds"]["specular"]["files"][0]["half_clamped"], above);
}

// The RGBA16F DDS, read field by field as the DDS programming guide lays it out (OpenImageIO
// 2.4's DDS reader rejects float DDS: "Unsupported compression type"; parse-dds reads RGBA32F
// only, so the RGBA32F variant of the same writer is checked by parse-dds below).
TEST_F(ContainersBake, DdsRgba16fHeaderAndTexels) {
  const std::vector<std::byte> bytes = testing::ReadBytes(Out("specular.dds"));
  const auto u32 = [&](std::size_t at) {
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(bytes[at + k]) << (8 * k);
    return v;
  };
  ASSERT_GE(bytes.size(), 148u);
  EXPECT_EQ(u32(0), 0x20534444u);          // "DDS "
  EXPECT_EQ(u32(4), 124u);                 // dwSize
  EXPECT_EQ(u32(12), 16u);                 // dwHeight
  EXPECT_EQ(u32(16), 16u);                 // dwWidth
  EXPECT_EQ(u32(28), 3u);                  // dwMipMapCount
  EXPECT_EQ(u32(80), 0x4u);                // ddspf.dwFlags = DDPF_FOURCC
  EXPECT_EQ(u32(84), 0x30315844u);         // "DX10"
  EXPECT_EQ(u32(108) & 0x1008u, 0x1008u);  // DDSCAPS_TEXTURE | DDSCAPS_COMPLEX
  EXPECT_EQ(u32(112), 0xFE00u);            // DDSCAPS2_CUBEMAP | all six faces
  EXPECT_EQ(u32(128), 10u);                // DXGI_FORMAT_R16G16B16A16_FLOAT
  EXPECT_EQ(u32(132), 3u);                 // D3D10_RESOURCE_DIMENSION_TEXTURE2D
  EXPECT_EQ(u32(136), 0x4u);               // DDS_RESOURCE_MISC_TEXTURECUBE
  EXPECT_EQ(u32(140), 1u);                 // arraySize: one cube
  // Data: face-major, each face's mips largest first, 8 bytes per texel.
  std::size_t at = 148;
  int mismatches = 0;
  for (int f = 0; f < 6; ++f) {
    for (int m = 0; m < 3; ++m) {
      const int s = kProbeSize >> m;
      for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i, at += 8) {
          const float* want = ChainTexel(m, f, i, j);
          for (int c = 0; c < 4; ++c) {
            Imath::half h;
            h.setBits(
                static_cast<std::uint16_t>(static_cast<unsigned>(bytes[at + 2 * c]) |
                                           static_cast<unsigned>(bytes[at + 2 * c + 1]) << 8));
            const double e = c == 3 ? 1.0 : std::min<double>(want[c], engine::kHalfMax);
            if (std::abs(static_cast<double>(h) - e) > kHalfRel * e) ++mismatches;
          }
        }
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(at, bytes.size());
}

TEST(Containers, DdsRgba32fReadByParseDds) {
  ASSERT_TRUE(ValidatorsInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  const BakeOut& b = Baked("dds32", Spec(R"({"containers": ["dds"], "dds_format": "rgba32f"})"));
  ASSERT_EQ(b.levels.size(), 3u);
  EXPECT_EQ(b.manifest["containers"]["dds"]["dxgi_format"], "DXGI_FORMAT_R32G32B32A32_FLOAT");
  nlohmann::json file = {{"path", b.Out("specular.dds")},
                         {"size", 16},
                         {"levels", 3},
                         {"samples", nlohmann::json::array()}};
  for (int m = 0; m < 3; ++m) {
    const int s = kProbeSize >> m;
    for (int f = 0; f < 6; ++f)
      for (int j = 0; j < s; j += std::max(1, s / 4))
        for (int i = 0; i < s; i += std::max(1, s / 3)) {
          const float* v = b.ChainTexel(m, f, i, j);
          file["samples"].push_back(
              {{"level", m}, {"face", f}, {"x", i}, {"y", j}, {"rgb", {v[0], v[1], v[2]}}});
        }
  }
  nlohmann::json irr = {{"path", b.Out("irradiance.dds")},
                        {"size", 4},
                        {"levels", 1},
                        {"samples", nlohmann::json::array()}};
  for (int f = 0; f < 6; ++f) {
    const float* v = b.irradiance.Texel(f, 3, 1);
    irr["samples"].push_back(
        {{"level", 0}, {"face", f}, {"x", 3}, {"y", 1}, {"rgb", {v[0], v[1], v[2]}}});
  }
  const std::string expected = b.dir->File("dds_expected.json");
  testing::WriteText(expected, nlohmann::json{{"files", {file, irr}}}.dump());
  EXPECT_EQ(RunNode("check_dds.mjs", expected), 0);
}

// RGBA32F KTX2 with one file per level (the levels at their own sizes): exact texels.
TEST(Containers, Ktx2Rgba32fPerLevelReadByKtxParse) {
  ASSERT_TRUE(ValidatorsInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  const BakeOut& b = Baked(
      "ktx32",
      Spec(R"({"containers": ["ktx2"], "ktx2_format": "rgba32f", "mip_chain": "per_level"})"));
  ASSERT_EQ(b.levels.size(), 3u);
  nlohmann::json files = nlohmann::json::array();
  const nlohmann::json& listed = b.manifest["containers"]["ktx2"]["specular"]["files"];
  ASSERT_EQ(listed.size(), 3u);
  for (int l = 0; l < 3; ++l) {
    const CubeMap& cube = b.levels[static_cast<std::size_t>(l)];
    EXPECT_EQ(listed[l]["file"], "specular_" + std::to_string(l) + ".ktx2");
    nlohmann::json f = {{"path", b.Out("specular_" + std::to_string(l) + ".ktx2")},
                        {"format", "rgba32f"},
                        {"size", cube.size},
                        {"levels", 1},
                        {"samples", nlohmann::json::array()}};
    for (int face = 0; face < 6; ++face)
      for (int j = 0; j < cube.size; ++j)
        for (int i = 0; i < cube.size; ++i)
          f["samples"].push_back(Sample(0, face, i, j, cube.Texel(face, i, j), 0.0));
    files.push_back(f);
  }
  const std::string expected = b.dir->File("ktx2_expected.json");
  testing::WriteText(expected, nlohmann::json{{"files", files}}.dump());
  EXPECT_EQ(RunNode("check_ktx2.mjs", expected), 0);
}

// Containers that are not asked for are not written; without `outputs` the manifest has no
// "containers".
TEST(Containers, OnlyWhatIsAskedForIsWritten) {
  testing::ScratchDir dir("containers_only");
  testing::WriteExr(dir.File("probe.exr"), MakeProbe(), true);
  ASSERT_EQ(testing::RunBakeInProcess(dir.File("probe.exr"),
                                      R"({"input": {"layout": "cube_stack"}, "sh": {"order": 3},
                                          "outputs": {"containers": ["sh_json"]}})",
                                      dir.File("a")),
            0);
  std::set<std::string> present;
  for (const auto& e : fs::directory_iterator(dir.File("a")))
    present.insert(e.path().filename().string());
  EXPECT_EQ(present, (std::set<std::string>{"manifest.json", "sh.json"}));
  EXPECT_EQ(testing::ReadJson(dir.File("a/manifest.json"))["containers"]["files"],
            nlohmann::json::array({"sh.json"}));
  ASSERT_EQ(testing::RunBakeInProcess(dir.File("probe.exr"),
                                      R"({"input": {"layout": "cube_stack"}, "sh": {"order": 3}})",
                                      dir.File("b")),
            0);
  EXPECT_FALSE(testing::ReadJson(dir.File("b/manifest.json")).contains("containers"));
}

// OpenEXR's cube envmap: OpenImageIO reads the levels; a texel is found the way an OpenEXR
// reader finds it (Imf::CubeMap::faceAndPixelPosition of the direction, then pixelPosition),
// so the face orientation conversion is checked against OpenEXR's own addressing.
TEST_F(ContainersBake, EnvmapExrReadByOpenImageIo) {
  auto in = OIIO::ImageInput::open(Out("specular_envmap.exr"));
  ASSERT_TRUE(in) << OIIO::geterror();
  EXPECT_EQ(in->spec().get_string_attribute("textureformat"), "CubeFace Environment");
  // Levels: 16, 8, 4 (baked), 2, 1 (solid-angle reductions), then 1 x 3 and 1 x 1.
  int levels = 0;
  while (in->seek_subimage(0, levels)) ++levels;
  EXPECT_EQ(levels, 7);
  for (int m = 0; m < 3; ++m) {
    ASSERT_TRUE(in->seek_subimage(0, m));
    const int s = kProbeSize >> m;
    ASSERT_EQ(in->spec().width, s);
    ASSERT_EQ(in->spec().height, 6 * s);
    std::vector<float> px(static_cast<std::size_t>(s) * 6 * s * 3);
    ASSERT_TRUE(in->read_image(0, m, 0, 3, OIIO::TypeDesc::FLOAT, px.data())) << in->geterror();
    const Imath::Box2i dw(Imath::V2i(0, 0), Imath::V2i(s - 1, 6 * s - 1));
    int mismatches = 0;
    for (int f = 0; f < 6; ++f) {
      for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i) {
          const glm::dvec3 d = engine::TexelDirection(f, i, j, s);
          Imf::CubeMapFace face;
          Imath::V2f pif;
          Imf::CubeMap::faceAndPixelPosition(
              Imath::V3f(static_cast<float>(d.x), static_cast<float>(d.y), static_cast<float>(d.z)),
              dw, face, pif);
          const Imath::V2f pos = Imf::CubeMap::pixelPosition(
              face, dw, Imath::V2f(std::round(pif.x), std::round(pif.y)));
          const float* got = &px[(static_cast<std::size_t>(std::lround(pos.y)) * s +
                                  static_cast<std::size_t>(std::lround(pos.x))) *
                                 3];
          const float* want = ChainTexel(m, f, i, j);
          // float32 file: the texels are copied, so equal bits.
          if (got[0] != want[0] || got[1] != want[1] || got[2] != want[2]) ++mismatches;
        }
      }
    }
    EXPECT_EQ(mismatches, 0) << "mip " << m;
  }
}

TEST_F(ContainersBake, GltfValidatedByGltfValidator) {
  ASSERT_TRUE(ValidatorsInstalled())
      << "tests/validators/node_modules is missing: run scripts/install-deps.sh (npm ci)";
  // Expected coefficients from the manifest's irradiance form E/pi: times pi gives E_lm, and the
  // Condon-Shortley sign flips the m = +-1 coefficients (k = 1, 3, 5, 7).
  const nlohmann::json& irr = b_->manifest.at("sh").at("irradiance");
  nlohmann::json coeffs = nlohmann::json::array();
  for (int k = 0; k < 9; ++k) {
    const double sign = (k == 1 || k == 3 || k == 5 || k == 7) ? -1.0 : 1.0;
    coeffs.push_back({sign * std::numbers::pi * irr[k][0].get<double>(),
                      sign * std::numbers::pi * irr[k][1].get<double>(),
                      sign * std::numbers::pi * irr[k][2].get<double>()});
  }
  const std::string expected = b_->dir->File("gltf_expected.json");
  // 1e-12: the writer forms A_l L_lm, the test pi (A_l / pi) L_lm: a few double roundings apart.
  testing::WriteText(
      expected,
      nlohmann::json{
          {"mips", 3}, {"size", 16}, {"irradiance_coefficients", coeffs}, {"tolerance_rel", 1e-12}}
          .dump());
  EXPECT_EQ(RunNode("check_gltf.mjs", Out("probe.gltf") + " " + expected), 0);
}

// The RGBD PNG faces, decoded as the extension defines: linear = (code / 255)^2.2 / D.
TEST_F(ContainersBake, GltfFacesDecodeToTheChain) {
  std::int64_t saturated = 0;
  for (int m = 0; m < 3; ++m) {
    const int s = kProbeSize >> m;
    for (int f = 0; f < 6; ++f) {
      const std::string file =
          Out("probe_m" + std::to_string(m) + "_f" + std::to_string(f) + ".png");
      OIIO::ImageSpec config;
      config.attribute("oiio:UnassociatedAlpha", 1);  // alpha is D: read it unpremultiplied
      auto in = OIIO::ImageInput::open(file, &config);
      ASSERT_TRUE(in) << OIIO::geterror();
      ASSERT_EQ(in->spec().width, s);
      ASSERT_EQ(in->spec().nchannels, 4);
      std::vector<std::uint8_t> px(static_cast<std::size_t>(s) * s * 4);
      ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data()));
      for (int y = 0; y < s; ++y) {
        for (int x = 0; x < s; ++x) {
          const std::uint8_t* p = &px[(static_cast<std::size_t>(y) * s + x) * 4];
          // Mirrored about the vertical axis: PNG pixel (x, y) is texel (s-1-x, y).
          const float* want = ChainTexel(m, f, s - 1 - x, y);
          const double d = p[3] / 255.0;
          ASSERT_GT(p[3], 0);
          if (std::max({want[0], want[1], want[2]}) > 255.0f) {
            ++saturated;
            EXPECT_EQ(p[3], 1);
            continue;
          }
          for (int c = 0; c < 3; ++c) {
            const double g = p[c] / 255.0;
            const double got = std::pow(g, 2.2) / d;
            // The code is round(255 (v D)^(1/2.2)), off by at most h = 0.5/255 in gamma space;
            // by the mean value theorem |got - v| <= 2.2 x^1.2 h / D for some x within h of g.
            const double h = 0.5 / 255.0;
            const double tol = 2.2 * std::pow(g + h, 1.2) * h / d * 1.0001 + 1e-9;
            EXPECT_NEAR(got, want[c], tol) << file << " (" << x << ", " << y << ") c" << c;
          }
        }
      }
    }
  }
  EXPECT_GE(saturated, 1);
  EXPECT_EQ(b_->manifest["containers"]["gltf"]["rgbd_clamped"], saturated);
}

TEST_F(ContainersBake, ShJsonHasBothForms) {
  const nlohmann::json sh = testing::ReadJson(Out("sh.json"));
  EXPECT_EQ(sh.at("order"), 3);
  EXPECT_EQ(sh.at("radiance").at("coefficients"), b_->manifest.at("sh").at("radiance"));
  EXPECT_EQ(sh.at("irradiance").at("coefficients"), b_->manifest.at("sh").at("irradiance"));
}

}  // namespace
}  // namespace probebake

namespace probebake {
namespace {

using testing::ExpectSpecError;

TEST(ContainersSpec, BadOutputsNameTheField) {
  const std::string sh = R"("sh": {"order": 3})";
  ExpectSpecError("{" + sh + R"(, "outputs": {"containers": ["sh_json", "sh_json"]}})",
                  "outputs.containers[1]");
  ExpectSpecError("{" + sh + R"(, "outputs": {"containers": ["ktx"]}})", "outputs.containers[0]");
  ExpectSpecError("{" + sh + R"(, "outputs": {"containers": [""]}})", "outputs.containers[0]");
  ExpectSpecError("{" + sh + R"(, "outputs": {"ktx2_format": "rgb9e5"}})", "outputs.ktx2_format");
  ExpectSpecError("{" + sh + R"(, "outputs": {"dds_format": "bc7"}})", "outputs.dds_format");
  ExpectSpecError("{" + sh + R"(, "outputs": {"mip_chain": "full"}})", "outputs.mip_chain");
  ExpectSpecError("{" + sh + R"(, "outputs": {"containers": ["gltf"]}})", "outputs.containers");
  ExpectSpecError("{" + sh + R"(, "outputs": {"containers": ["ktx2"]}})", "outputs.containers");
  ExpectSpecError(std::string("{") + kSpecular + R"(, "outputs": {"containers": ["sh_json"]}})",
                  "outputs.containers");
  ExpectSpecError(std::string("{") + kSpecular + R"(, "sh": {"order": 2},
                  "outputs": {"containers": ["gltf"]}})",
                  "outputs.containers");
  // A scene's planned levels are not one chain: containers are refused, naming the field.
  ExpectSpecError(R"({"scene": {"materials": [{"name": "Floor", "lobe": "ggx", "roughness": [0.5]}]},
                  "outputs": {"containers": ["ktx2"]}})",
                  "outputs.containers");
  // Accepted: order does not matter and is canonical.
  const engine::Job job = service::ToEngineJob(service::ParseSpecJson(
      "{" + sh + "," + kSpecular + R"(, "outputs": {"containers": ["sh_json", "gltf", "ktx2"]}})"));
  ASSERT_TRUE(job.outputs);
  EXPECT_EQ(job.outputs->containers,
            (std::vector<engine::Container>{engine::Container::kKtx2, engine::Container::kGltf,
                                            engine::Container::kShJson}));
}

// Every outputs field that changes the files written changes the cache key; a field of a
// container that is not asked for does not.
TEST(ContainersSpec, OutputsAreInTheCacheKey) {
  const auto key = [](const std::string& outputs) {
    std::string spec = std::string(R"({"sh": {"order": 3}, )") + kSpecular;
    if (!outputs.empty()) spec += R"(, "outputs": )" + outputs;
    spec += "}";
    return engine::CanonicalKeyText(service::ToEngineJob(service::ParseSpecJson(spec)), "sha256:00",
                                    engine::EngineIdentity{});
  };
  const std::string none = key("");
  const std::string ktx = key(R"({"containers": ["ktx2"]})");
  EXPECT_NE(none, ktx);
  EXPECT_NE(ktx, key(R"({"containers": ["ktx2", "dds"]})"));
  EXPECT_NE(ktx, key(R"({"containers": ["ktx2"], "ktx2_format": "rgba32f"})"));
  EXPECT_NE(ktx, key(R"({"containers": ["ktx2"], "mip_chain": "per_level"})"));
  EXPECT_EQ(ktx, key(R"({"containers": ["ktx2"], "dds_format": "rgba32f"})"));
  EXPECT_EQ(key(R"({"containers": ["dds", "ktx2"]})"), key(R"({"containers": ["ktx2", "dds"]})"));
  EXPECT_NE(key(R"({"containers": ["dds"]})"),
            key(R"({"containers": ["dds"], "dds_format": "rgba32f"})"));
}

CubeMap PatternCube(int s) {
  CubeMap c(s);
  for (std::size_t k = 0; k < c.texels.size(); ++k)
    c.texels[k] = 0.25f + static_cast<float>(k % 97);
  return c;
}

TEST(Containers, ResampleCubeReducesOrReplicates) {
  const CubeMap src = PatternCube(8);
  // A divisor: the solid-angle reduction itself.
  EXPECT_EQ(engine::ResampleCube(src, 2).texels, engine::ReduceTo(src, 2).texels);
  // An integer upsampling: every output texel is its parent texel.
  const CubeMap up = engine::ResampleCube(src, 32);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i)
        for (int c = 0; c < 3; ++c)
          ASSERT_EQ(up.Texel(f, i, j)[c], src.Texel(f, i / 4, j / 4)[c])
              << f << " " << i << " " << j;
}

TEST(Containers, MipChainOfTooManyLevelsIsAnError) {
  const CubeMap a = PatternCube(4), b = PatternCube(2), c = PatternCube(1), d = PatternCube(1);
  const CubeMap* ok[] = {&a, &b, &c};
  std::vector<engine::ChainMip> info;
  const std::vector<CubeMap> chain = engine::BuildMipChain(ok, "outputs.mip_chain", &info);
  ASSERT_EQ(chain.size(), 3u);
  EXPECT_EQ(chain[2].size, 1);
  EXPECT_FALSE(info[2].resampled);
  const CubeMap* too_many[] = {&a, &b, &c, &d};
  try {
    (void)engine::BuildMipChain(too_many, "outputs.mip_chain", nullptr);
    ADD_FAILURE() << "4 levels accepted in a chain from face size 4";
  } catch (const engine::EngineError& e) {
    EXPECT_EQ(e.code(), engine::ErrorCode::kInvalidSpec);
    EXPECT_NE(std::string(e.what()).find("outputs.mip_chain"), std::string::npos) << e.what();
  }
}

TEST(Containers, RgbdEncodingRoundTrips) {
  std::int64_t clamped = 0;
  for (const float v : {0.0f, 0.001f, 0.5f, 1.0f, 3.7f, 100.0f, 254.0f}) {
    const float rgb[3] = {v, 0.5f * v, 0.25f * v};
    const auto e = engine::EncodeRgbd(rgb, clamped);
    const double d = e[3] / 255.0;
    for (int c = 0; c < 3; ++c) {
      const double g = e[c] / 255.0;
      const double h = 0.5 / 255.0;  // the 8-bit rounding in gamma space (see the PNG test)
      EXPECT_NEAR(std::pow(g, 2.2) / d, rgb[c], 2.2 * std::pow(g + h, 1.2) * h / d * 1.0001 + 1e-9)
          << v << " c" << c;
    }
  }
  EXPECT_EQ(clamped, 0);
  const float big[3] = {1000.0f, 1.0f, 1.0f};
  const auto e = engine::EncodeRgbd(big, clamped);
  EXPECT_EQ(clamped, 1);
  EXPECT_EQ(e[0], 255);
  EXPECT_EQ(e[3], 1);
}

}  // namespace
}  // namespace probebake
