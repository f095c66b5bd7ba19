// Orientation presets (outputs.orientation, outputs.mirror; docs/orientation.md). A probe whose
// texels hold their own direction (d + 2, so every channel is positive) is baked through each
// preset into KTX2 (RGBA32F) and cube-layout RGBE images; every texel of the files is then looked
// up the way the engine does it, written here from each engine's documentation, and must hold
// the direction of our frame that the engine means by the direction it sampled. Filament's preset
// is checked against cmgen itself (Debian libfilament-tools): cmgen's default output of the
// canonical cube must equal our "filament" file texel for texel.
#include "engine/containers/orientation.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <glm/geometric.hpp>
#include <string>
#include <vector>

#include "engine/containers/image_outputs.h"
#include "engine/cubemap/cubemap.h"
#include "support/test_files.h"

namespace probebake {
namespace {

namespace fs = std::filesystem;
using engine::CubeMap;
using engine::TexelAddress;

constexpr int kFace = 8;

// The direction probe as a vertical cube stack.
testing::RgbImage DirectionProbe(int n) {
  testing::RgbImage img{n, 6 * n, {}};
  img.rgb.resize(static_cast<std::size_t>(n) * 6 * n * 3);
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 d = engine::TexelDirection(f, i, j, n);
        for (int c = 0; c < 3; ++c) img.Pixel(i, f * n + j)[c] = static_cast<float>(d[c] + 2.0);
      }
  return img;
}

// The direction probe as a horizontal cross (4n x 3n: +Y above +Z, then -X +Z +X -Z, -Y below),
// each face in our orientation: the input the benchmark gives cmgen (bench/probe_bench.cpp).
testing::RgbImage DirectionCross(int n) {
  const testing::RgbImage stack = DirectionProbe(n);
  testing::RgbImage cross{4 * n, 3 * n,
                          std::vector<float>(static_cast<std::size_t>(12) * n * n * 3, 0.0f)};
  const auto put = [&](int f, int cx, int cy) {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c)
          cross.Pixel(cx * n + i, cy * n + j)[c] = stack.Pixel(i, f * n + j)[c];
  };
  put(engine::kPosY, 1, 0);
  put(engine::kNegX, 0, 1);
  put(engine::kPosZ, 1, 1);
  put(engine::kPosX, 2, 1);
  put(engine::kNegZ, 3, 1);
  put(engine::kNegY, 1, 2);
  return cross;
}

glm::dvec3 Decode(const float* t) { return {t[0] - 2.0, t[1] - 2.0, t[2] - 2.0}; }

// Level 0 of a one-mip RGBA32F KTX2 cube (KTX 2.0: the level index at byte 80 gives the level's
// byteOffset; the six faces follow each other, rows from the top; the container test checks the
// same files with ktx-parse).
CubeMap ReadKtx2Rgba32f(const std::string& path) {
  const std::vector<std::byte> bytes = testing::ReadBytes(path);
  std::uint64_t offset = 0;
  std::uint32_t width = 0;
  std::memcpy(&width, bytes.data() + 20, 4);
  std::memcpy(&offset, bytes.data() + 80, 8);
  CubeMap cube(static_cast<int>(width));
  const std::size_t texels = cube.TexelCount();
  EXPECT_LE(offset + texels * 16, bytes.size()) << path;
  for (std::size_t t = 0; t < texels && offset + texels * 16 <= bytes.size(); ++t)
    std::memcpy(&cube.texels[3 * t], bytes.data() + offset + 16 * t, 12);
  return cube;
}

// The six cube-layout face images, read by OpenImageIO.
CubeMap ReadHdrFaces(const std::string& dir, const std::string& stem, int n) {
  CubeMap cube(n);
  const char* names[6] = {"px", "nx", "py", "ny", "pz", "nz"};
  for (int f = 0; f < 6; ++f) {
    const std::string path = dir + "/" + stem + "_" + names[f] + ".hdr";
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << path;
    if (!in) continue;
    std::vector<float> px(static_cast<std::size_t>(n) * n * 3);
    EXPECT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data())) << path;
    std::copy(px.begin(), px.end(),
              cube.texels.begin() + static_cast<std::ptrdiff_t>(f * px.size()));
  }
  return cube;
}

struct Baked {
  CubeMap ktx2;
  CubeMap hdr;
  nlohmann::json orientation;
};

Baked BakeWith(const std::string& preset, const std::string& mirror, int n = kFace) {
  testing::ScratchDir dir("orientation_" + preset + "_" + mirror);
  testing::WriteExr(dir.File("probe.exr"), DirectionProbe(n));
  const std::string spec = R"({"input": {"layout": "cube_stack"},
      "specular": {"lobe": "ggx", "profile": "reference", "levels": [{"roughness": 0.0}]},
      "outputs": {"containers": ["ktx2"], "ktx2_format": "rgba32f", "image_encodings": ["rgbe"],
                  "orientation": ")" +
                           preset + R"(", "mirror": ")" + mirror + R"("}})";
  Baked b;
  const int code = testing::RunBakeInProcess(dir.File("probe.exr"), spec, dir.File("out"));
  EXPECT_EQ(code, 0) << preset;
  if (code != 0) return b;
  b.ktx2 = ReadKtx2Rgba32f(dir.File("out/specular.ktx2"));
  b.hdr = ReadHdrFaces(dir.File("out"), "specular_0", n);
  b.orientation = testing::ReadJson(dir.File("out/manifest.json"))["containers"]["orientation"];
  return b;
}

// An engine as its documentation describes it: the world direction w at which it fetches the
// file's texel of (GL / D3D face convention) direction g, and what w means in our frame.
struct Engine {
  std::string preset;
  std::function<glm::dvec3(const glm::dvec3&)> sampled_at;  // g -> w
  std::function<glm::dvec3(const glm::dvec3&)> to_ours;     // w -> our direction
};

glm::dvec3 Same(const glm::dvec3& v) { return v; }

const std::vector<Engine>& Engines() {
  static const std::vector<Engine> engines = {
      {"canonical", Same, Same},
      // Godot: texture(cube, EYEDIR) in its right-handed frame, +Y up, -Z forward (class Cubemap).
      {"godot", Same, Same},
      // three.js: textureCube(envMap, vec3(flipEnvMap * w.x, w.yz)), flipEnvMap = -1 for a
      // CubeTexture (WebGLMaterials); its frame is ours.
      {"threejs", [](const glm::dvec3& g) { return glm::dvec3(-g.x, g.y, g.z); }, Same},
      // Unity: the D3D cube lookup of its world direction; left-handed, +X right, +Y up, +Z
      // forward. Our right, up and front (the lat-long centre, -Z) are +X, +Y, -Z.
      {"unity", Same, [](const glm::dvec3& w) { return glm::dvec3(w.x, w.y, -w.z); }},
      // Unreal: the D3D cube lookup of its world direction; left-handed, +X forward, +Y right,
      // +Z up: ours = forward (0, 0, -1) w.x + right (1, 0, 0) w.y + up (0, 1, 0) w.z.
      {"unreal", Same, [](const glm::dvec3& w) { return glm::dvec3(w.y, w.z, -w.x); }},
  };
  return engines;
}

// Counts the texels whose decoded direction is not the one the engine means there.
int Misplaced(const CubeMap& file, const Engine& e,
              const std::function<glm::dvec3(const glm::dvec3&)>& file_mirror) {
  int wrong = 0;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < file.size; ++j)
      for (int i = 0; i < file.size; ++i) {
        const glm::dvec3 g = engine::TexelDirection(f, i, j, file.size);
        const glm::dvec3 expected = e.to_ours(e.sampled_at(file_mirror(g)));
        const TexelAddress want = engine::VectorToTexel(expected, file.size);
        const TexelAddress got = engine::VectorToTexel(Decode(file.Texel(f, i, j)), file.size);
        wrong += got.face != want.face || got.i != want.i || got.j != want.j;
      }
  return wrong;
}

TEST(Orientation, EveryPresetIsWhatItsEngineLooksUp) {
  for (const Engine& e : Engines()) {
    const Baked b = BakeWith(e.preset, "none");
    ASSERT_EQ(b.ktx2.size, kFace) << e.preset;
    EXPECT_EQ(Misplaced(b.ktx2, e, Same), 0) << e.preset << " (KTX2)";
    EXPECT_EQ(Misplaced(b.hdr, e, Same), 0) << e.preset << " (cube-layout .hdr)";
    EXPECT_EQ(b.orientation["preset"], e.preset);
  }
}

// What the presets mean, in words: the engine's up is our +Y, its forward is our -Z (the probe's
// front, the lat-long centre). Face centres of the files: Unreal's +Z face (its up) and +X face
// (its forward); Unity's +Z face (its forward).
TEST(Orientation, UpIsUpAndForwardIsTheProbesFront) {
  const auto centre = [](const CubeMap& c, int face) {
    const glm::dvec3 d = Decode(c.Texel(face, kFace / 2, kFace / 2));
    return engine::VectorToFaceCoords(d).face;
  };
  const Baked unreal = BakeWith("unreal", "none");
  ASSERT_EQ(unreal.ktx2.size, kFace);
  EXPECT_EQ(centre(unreal.ktx2, engine::kPosZ), engine::kPosY);
  EXPECT_EQ(centre(unreal.ktx2, engine::kPosX), engine::kNegZ);
  EXPECT_EQ(centre(unreal.ktx2, engine::kPosY), engine::kPosX);
  const Baked unity = BakeWith("unity", "none");
  ASSERT_EQ(unity.ktx2.size, kFace);
  EXPECT_EQ(centre(unity.ktx2, engine::kPosZ), engine::kNegZ);
  EXPECT_EQ(centre(unity.ktx2, engine::kPosY), engine::kPosY);
}

// The mirror acts on the file's own frame, before the preset: texel g holds what the preset puts
// at g with one coordinate negated.
TEST(Orientation, MirrorNegatesOneAxisOfTheFile) {
  const Engine& canonical = Engines()[0];
  const Engine& unreal = Engines()[4];
  const Baked x = BakeWith("canonical", "x");
  EXPECT_EQ(
      Misplaced(x.ktx2, canonical, [](const glm::dvec3& g) { return glm::dvec3(-g.x, g.y, g.z); }),
      0);
  const Baked y = BakeWith("unreal", "y");
  EXPECT_EQ(
      Misplaced(y.ktx2, unreal, [](const glm::dvec3& g) { return glm::dvec3(g.x, -g.y, g.z); }), 0);
  EXPECT_EQ(
      Misplaced(y.hdr, unreal, [](const glm::dvec3& g) { return glm::dvec3(g.x, -g.y, g.z); }), 0);
  // And the map the manifest states is the one applied.
  const engine::SignedPermutation t =
      engine::FileToCanonical(engine::Orientation::kUnreal, engine::MirrorAxis::kY);
  EXPECT_EQ(y.orientation["file_to_canonical"]["axis"], nlohmann::json(t.axis));
  EXPECT_EQ(y.orientation["file_to_canonical"]["sign"], nlohmann::json(t.sign));
}

// Filament: cmgen (default options: it mirrors, CubemapUtils::mirrorCubemap) run on the
// canonical direction cube, given as a horizontal cross whose faces are in our orientation (the
// benchmark's check shows cmgen --no-mirror returns that cube texel for texel), at roughness 0:
// its level 0 must be our "filament" file, texel for texel.
TEST(Orientation, FilamentPresetIsWhatCmgenWrites) {
  ASSERT_TRUE(fs::exists("/usr/bin/cmgen")) << "cmgen is missing: scripts/install-deps.sh "
                                               "installs libfilament-tools";
  const int n = 16;
  testing::ScratchDir dir("orientation_cmgen");
  const testing::RgbImage cross = DirectionCross(n);
  testing::WriteExr(dir.File("probe.exr"), cross);
  const std::string cmd = "/usr/bin/cmgen -q -s " + std::to_string(n) +
                          " -f exr --ibl-min-lod-size=" + std::to_string(n) +
                          " --ibl-samples=64 --ibl-ld=" + dir.File("ld") + " " +
                          dir.File("probe.exr") + " > /dev/null 2>&1";
  ASSERT_EQ(testing::RunCommand(cmd), 0) << cmd;
  const char* names[6] = {"px", "nx", "py", "ny", "pz", "nz"};
  CubeMap cm(n);
  for (int f = 0; f < 6; ++f) {
    const testing::RgbImage face =
        testing::ReadExr(dir.File(std::string("ld/probe/m0_") + names[f] + ".exr"));
    ASSERT_EQ(face.width, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) cm.Texel(f, i, j)[c] = face.Pixel(i, j)[c];
  }
  // Ours: the same cube baked through the preset.
  const Baked filament = BakeWith("filament", "none", n);
  const CubeMap& ours = filament.ktx2;
  ASSERT_EQ(ours.size, n);
  int wrong = 0;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const TexelAddress a = engine::VectorToTexel(Decode(cm.Texel(f, i, j)), n);
        const TexelAddress b = engine::VectorToTexel(Decode(ours.Texel(f, i, j)), n);
        wrong += a.face != b.face || a.i != b.i || a.j != b.j;
      }
  EXPECT_EQ(wrong, 0) << "of " << 6 * n * n << " texels";
  // And the preset is not the identity: cmgen's output differs from the canonical cube.
  int moved = 0;
  for (int f = 0; f < 6; ++f)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const TexelAddress a = engine::VectorToTexel(Decode(cm.Texel(f, i, j)), n);
        moved += a.face != f || a.i != i || a.j != j;
      }
  EXPECT_GT(moved, 6 * n * n / 2);
}

// cmgen's octahedral output (--type=octahedron, --no-mirror so that its environment is our cube
// unchanged) is an independent writer of the octahedral layout of docs/layouts.md: every pixel of
// its image must hold the direction our mapping gives that pixel, up to the two resamplings in
// between: cmgen's lookup of the n = 16 cube (within half a texel diagonal, sqrt(2)/2 x 2/n rad:
// the texel angle is largest at the face centres, 2/n) and where it puts its pixel centres
// (measured about half a pixel from ours, a mean of 0.07 rad: within half a pixel diagonal of the
// n x n image, sqrt(2)/2 x 2/n rad near the pole, where its pixels are largest). So the bound is
// sqrt(2) x 2/n = 0.177 rad; a mirrored, rotated or differently folded map is off by 1 rad or more
// on most pixels. This checks the pole, the axes and the fold, not the half-pixel convention.
TEST(Orientation, OctahedralLayoutIsCmgensOctahedron) {
  ASSERT_TRUE(fs::exists("/usr/bin/cmgen"));
  const int n = 16;
  testing::ScratchDir dir("octahedral_cmgen");
  testing::WriteExr(dir.File("probe.exr"), DirectionCross(n));
  const std::string cmd = "/usr/bin/cmgen -q -s " + std::to_string(n) +
                          " --no-mirror -t octahedron -f exr -x " + dir.File("oct") + " " +
                          dir.File("probe.exr") + " > /dev/null 2>&1";
  ASSERT_EQ(testing::RunCommand(cmd), 0) << cmd;
  const testing::RgbImage oct = testing::ReadExr(dir.File("oct/probe/skybox.exr"));
  ASSERT_EQ(oct.width, oct.height);
  const double bound = std::sqrt(2.0) * 2.0 / n;
  double worst = 0;
  for (int y = 0; y < oct.height; ++y)
    for (int x = 0; x < oct.width; ++x) {
      const glm::dvec3 got = glm::normalize(Decode(oct.Pixel(x, y)));
      const glm::dvec3 want = engine::LayoutPixelDirection(engine::ImageLayout::kOctahedral, x, y,
                                                           oct.width, oct.height);
      const double a = std::acos(std::clamp(glm::dot(got, want), -1.0, 1.0));
      worst = std::max(worst, a);
    }
  EXPECT_LE(worst, bound) << "largest angle between cmgen's pixel and ours (rad)";
}

}  // namespace
}  // namespace probebake
