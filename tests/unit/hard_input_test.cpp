// Hard inputs through the real loading path (engine::LoadProbe on file bytes, and the probebaked
// command line for exit codes): NaN / Inf / negative texels, a 1e6 texel, 1x1 and 2x2 faces,
// corrupt, truncated and hostile files. Each gives the documented result or a clear EngineError,
// never a crash, never a partial output folder.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/geometric.hpp>
#include <limits>
#include <random>
#include <string>

#include "engine/base/errors.h"
#include "engine/base/executor.h"
#include "engine/image/image.h"
#include "engine/image/probe.h"
#include "engine/pipeline/bake.h"
#include "service/exit_codes.h"
#include "support/cube_images.h"
#include "support/engine_cases.h"
#include "support/test_files.h"

namespace probebake::engine {
namespace {

namespace fs = std::filesystem;
using test_support::AllFinite;
using testing::RgbImage;
using testing::ScratchDir;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

std::vector<std::byte> ExrBytes(const ScratchDir& dir, const std::string& name,
                                const RgbImage& img) {
  const std::string file = dir.File(name);
  testing::WriteExr(file, img);
  return testing::ReadBytes(file);
}

RgbImage Filled(int w, int h, float v) {
  return RgbImage{w, h, std::vector<float>(static_cast<std::size_t>(w) * h * 3, v)};
}

// Runs `fn`, which must throw EngineError with `code`; returns its message.
template <typename Fn>
std::string ExpectError(ErrorCode code, Fn&& fn) {
  try {
    fn();
  } catch (const EngineError& e) {
    EXPECT_EQ(e.code(), code) << ErrorCodeName(e.code()) << ": " << e.what();
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected EngineError " << ErrorCodeName(code) << ", got " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected EngineError " << ErrorCodeName(code) << ", nothing was thrown";
  return {};
}

// --- sanitising -------------------------------------------------------------------------------

// A 4 x 24 six-face stack with one bad value of each kind, and two pixels with two kinds each.
RgbImage BadTexelStack() {
  RgbImage img = Filled(4, 24, 0.5f);
  img.Pixel(1, 2)[0] = kNaN;
  img.Pixel(3, 5)[1] = kInf;
  img.Pixel(0, 7)[2] = -kInf;
  img.Pixel(2, 9)[0] = -0.5f;
  img.Pixel(1, 11)[0] = kNaN;  // NaN and negative in one pixel: counted once per kind
  img.Pixel(1, 11)[1] = -0.25f;
  img.Pixel(2, 13)[1] = 2e9f;  // above the default ceiling 1e9
  img.Pixel(0, 15)[2] = kInf;  // +Inf and negative
  img.Pixel(0, 15)[0] = -1.0f;
  return img;
}

TEST(HardInput, BadTexelsAreCountedAndClamped) {
  ScratchDir dir("sanitize");
  const auto bytes = ExrBytes(dir, "bad.exr", BadTexelStack());
  const Probe p = LoadProbe(bytes, {}, {}, "bad.exr");
  EXPECT_EQ(p.sanitized.nan, 2);
  EXPECT_EQ(p.sanitized.inf, 2);
  EXPECT_EQ(p.sanitized.negative, 4);  // -Inf, -0.5, -0.25, -1
  EXPECT_EQ(p.sanitized.clamped, 1);
  ASSERT_EQ(p.cube.size, 4);
  // Stack pixel (x, y) is face y / 4, texel (x, y % 4).
  const auto at = [&](int x, int y, int c) { return p.cube.Texel(y / 4, x, y % 4)[c]; };
  EXPECT_EQ(at(1, 2, 0), 0.0f);
  EXPECT_EQ(at(3, 5, 1), 1e9f);
  EXPECT_EQ(at(0, 7, 2), 0.0f);
  EXPECT_EQ(at(2, 9, 0), 0.0f);
  EXPECT_EQ(at(1, 11, 0), 0.0f);
  EXPECT_EQ(at(1, 11, 1), 0.0f);
  EXPECT_EQ(at(1, 11, 2), 0.5f);  // the good channel of a bad pixel is kept
  EXPECT_EQ(at(2, 13, 1), 1e9f);
  EXPECT_EQ(at(0, 15, 2), 1e9f);
  EXPECT_EQ(at(0, 15, 0), 0.0f);
  EXPECT_TRUE(AllFinite(p.cube));

  // Through the command line: the manifest reports the counts and the policy.
  const std::string probe = dir.File("bad.exr");
  ASSERT_EQ(testing::RunBakeInProcess(probe, R"({"irradiance": {"size": 4}, "sh": {"order": 3}})",
                                      dir.File("out")),
            0);
  const auto m = testing::ReadJson(dir.File("out/manifest.json"));
  EXPECT_EQ(m["probe"]["sanitized"]["nan"], 2);
  EXPECT_EQ(m["probe"]["sanitized"]["inf"], 2);
  EXPECT_EQ(m["probe"]["sanitized"]["negative"], 4);
  EXPECT_EQ(m["probe"]["sanitized"]["clamped"], 1);
  EXPECT_EQ(m["probe"]["sanitize"], "clamp");
  for (const auto& c : m["sh"]["radiance"])
    for (const auto& v : c) EXPECT_TRUE(std::isfinite(v.get<double>()));
}

TEST(HardInput, StrictPolicyRefusesNamingThePixel) {
  ScratchDir dir("strict");
  struct Case {
    float value;
    int channel;
    double max_value;
    const char* word;
  };
  for (const Case& c :
       {Case{kNaN, 0, 1e9, "NaN"}, Case{kInf, 1, 1e9, "+Inf"}, Case{-kInf, 2, 1e9, "negative"},
        Case{-0.004f, 0, 1e9, "negative"}, Case{2.0f, 1, 1.5, "max_value"}}) {
    RgbImage img = Filled(4, 24, 0.5f);
    img.Pixel(3, 17)[c.channel] = c.value;
    const auto bytes = ExrBytes(dir, "one.exr", img);
    InputOptions strict;
    strict.sanitize = SanitizePolicy::kStrict;
    strict.max_value = c.max_value;
    const std::string msg =
        ExpectError(ErrorCode::kBadTexels, [&] { LoadProbe(bytes, strict, {}, "one.exr"); });
    EXPECT_NE(msg.find("one.exr"), std::string::npos) << msg;
    EXPECT_NE(msg.find("pixel (3, 17)"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.word), std::string::npos) << msg;
    // Clamp mode takes the same file.
    InputOptions clamp = strict;
    clamp.sanitize = SanitizePolicy::kClamp;
    EXPECT_NO_THROW(LoadProbe(bytes, clamp, {}, "one.exr"));
  }
}

// --- a 1e6 texel ------------------------------------------------------------------------------

// Output texel of largest value (channel 0).
glm::dvec3 ArgmaxDirection(const CubeMap& c) {
  std::size_t best = 0;
  for (std::size_t t = 0; t < c.TexelCount(); ++t)
    if (c.texels[t * 3] > c.texels[best * 3]) best = t;
  const int s = c.size;
  const int f = static_cast<int>(best / (static_cast<std::size_t>(s) * s));
  const int rem = static_cast<int>(best % (static_cast<std::size_t>(s) * s));
  return TexelDirection(f, rem % s, rem / s, s);
}

// out(r) = L w_j(r) / sum_k w_k(r): non-negative, finite, and largest where the kernel centred on
// the hot texel is: at the output texel nearest to it. Every output here has the source's face
// size, so that texel is the hot one itself (angle 0); the broad cosine lobe is flat enough at its
// peak that the normalisation's variation could move the maximum by one texel: allowed for it
// (one texel diagonal at the face centre, 2 sqrt(2) / S radians).
TEST(HardInput, MillionTexelStaysFiniteAndCentred) {
  const int s = 16;
  Probe probe;
  probe.cube = CubeMap(s);
  const int face = kPosZ, hi = 5, hj = 10;
  for (int c = 0; c < 3; ++c) probe.cube.Texel(face, hi, hj)[c] = 1e6f;
  probe.layout = Layout::kCubeStack;
  probe.width = s;
  probe.height = 6 * s;
  probe.digest = "sha256:hot";
  const glm::dvec3 hot = TexelDirection(face, hi, hj, s);
  Executor executor(2);
  EngineContext context{.executor = executor, .identity = EngineIdentity{}};
  NullJobControl control;
  for (Lobe lobe : {Lobe::kGgx, Lobe::kPhong}) {
    Job job;
    job.irradiance = IrradianceJob{s, Profile::kReference, {}};
    job.sh = ShJob{};
    job.specular = SpecularJob{};
    job.specular->lobe = lobe;
    job.specular->profile = Profile::kReference;
    for (double v : lobe == Lobe::kGgx ? std::vector<double>{0.0, 0.1, 0.25, 0.5, 1.0}
                                       : std::vector<double>{1.0, 64.0, 1e5}) {
      SpecularLevelJob l;
      if (lobe == Lobe::kGgx)
        l.roughness = v;
      else
        l.exponent = v;
      l.size = s;
      job.specular->levels.push_back(l);
    }
    const BakeResult r = Bake(probe, job, context, control);
    std::vector<std::pair<std::string, const CubeMap*>> outs = {{"irradiance", &*r.irradiance}};
    for (std::size_t i = 0; i < r.specular.size(); ++i)
      outs.push_back(
          {std::string(LobeName(lobe)) + " level " + std::to_string(i), &r.specular[i].cube});
    for (const auto& [name, cube] : outs) {
      ASSERT_TRUE(AllFinite(*cube)) << name;
      for (float v : cube->texels) ASSERT_GE(v, 0.0f) << name;
      const double angle = std::acos(std::min(1.0, glm::dot(ArgmaxDirection(*cube), hot)));
      EXPECT_LE(angle, name == "irradiance" ? 2 * std::sqrt(2.0) / s + 1e-12 : 1e-12) << name;
    }
    for (const auto& c : r.sh->c)
      for (double v : c) EXPECT_TRUE(std::isfinite(v));
  }
}

// --- tiny faces ---------------------------------------------------------------------------------

TEST(HardInput, OneAndTwoTexelFacesBakeEverythingFinite) {
  ScratchDir dir("tiny");
  for (int s : {1, 2}) {
    const indep::Cube cube = testing::SyntheticCube(s, 5u + s, 40.0, 3, 0, s - 1);
    const std::string probe = dir.File("tiny" + std::to_string(s) + ".exr");
    testing::WriteExr(probe, testing::StackImage(cube));
    for (const char* spec :
         {R"({"irradiance": {}, "sh": {"order": 8},
              "specular": {"lobe": "ggx", "levels": [{"roughness": 0}, {"roughness": 0.05},
                                                     {"roughness": 0.5, "size": 4}, {"roughness": 1}]}})",
          R"({"specular": {"lobe": "phong", "levels": [{"exponent": 0}, {"exponent": 1e6}]}})",
          R"({"specular": {"lobe": "blinn", "levels": [{"shininess": 1}, {"shininess": 4e6}]}})"}) {
      for (bool opencl : {false, true}) {
        // The CPU reference, and the command's default profiles (OpenCL when a device is there).
        const std::string out = dir.File("out" + std::to_string(s) + (opencl ? "cl" : "cpu"));
        ASSERT_EQ(testing::RunBakeInProcess(probe, spec, out, opencl), 0)
            << "face " << s << (opencl ? " (OpenCL)" : " (CPU)") << ": " << spec;
        const auto m = testing::ReadJson(out + "/manifest.json");
        EXPECT_EQ(m["probe"]["face_size"], s);
        std::vector<std::string> files;
        if (m.contains("irradiance")) files.push_back(m["irradiance"]["file"]);
        if (m.contains("specular"))
          for (const auto& l : m["specular"]["levels"]) files.push_back(l["file"]);
        for (const std::string& f : files) {
          const RgbImage img = testing::ReadExr(out + "/" + f);
          for (float v : img.rgb)
            ASSERT_TRUE(std::isfinite(v) && v >= 0)
                << f << " face " << s << (opencl ? " (OpenCL)" : " (CPU)") << ": " << v;
        }
        if (m.contains("sh")) {
          for (const auto& c : m["sh"]["radiance"])
            for (const auto& v : c) ASSERT_TRUE(std::isfinite(v.get<double>()));
        }
      }
    }
  }
}

// --- corrupt and hostile files
// ---------------------------------------------------------------------

TEST(HardInput, RandomBytesWithExrMagicAreMalformed) {
  std::mt19937 rng(3);
  for (std::size_t size : {8u, 64u, 4096u, 100000u}) {
    std::vector<std::byte> bytes(size);
    for (auto& b : bytes) b = static_cast<std::byte>(rng() & 0xff);
    const unsigned char magic[8] = {0x76, 0x2f, 0x31, 0x01, 0x02, 0x00, 0x00, 0x00};
    std::memcpy(bytes.data(), magic, std::min<std::size_t>(8, size));
    const std::string msg =
        ExpectError(ErrorCode::kMalformedInput, [&] { LoadProbe(bytes, {}, {}, "noise.exr"); });
    EXPECT_NE(msg.find("noise.exr"), std::string::npos) << msg;
  }
}

TEST(HardInput, TruncatedExrIsMalformed) {
  const auto whole = testing::ReadBytes(std::string(PROBEBAKE_TEST_DATA) + "/studio.exr");
  ASSERT_GT(whole.size(), 1000u);
  for (std::size_t keep : {whole.size() / 2, whole.size() - 1, std::size_t{600}, std::size_t{40}}) {
    const std::vector<std::byte> cut(whole.begin(),
                                     whole.begin() + static_cast<std::ptrdiff_t>(keep));
    const std::string msg =
        ExpectError(ErrorCode::kMalformedInput, [&] { LoadProbe(cut, {}, {}, "studio_cut.exr"); });
    EXPECT_NE(msg.find("studio_cut.exr"), std::string::npos) << msg;
  }
}

TEST(HardInput, UnknownMagicIsUnsupported) {
  const std::string png = "\x89PNG\r\n\x1a\n and then some bytes";
  const std::string text = "{\"this\": \"is json\"}";
  for (const std::string& s : {png, text, std::string()}) {
    const auto* p = reinterpret_cast<const std::byte*>(s.data());
    const std::vector<std::byte> bytes(p, p + s.size());
    const std::string msg = ExpectError(ErrorCode::kUnsupportedFormat,
                                        [&] { LoadProbe(bytes, {}, {}, "picture.exr"); });
    EXPECT_NE(msg.find("picture.exr"), std::string::npos) << msg;
  }
  // A Radiance header followed by garbage is recognised, then refused as malformed.
  const std::string hdr = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 8\n\x01\x02garbage";
  const auto* p = reinterpret_cast<const std::byte*>(hdr.data());
  ExpectError(ErrorCode::kMalformedInput,
              [&] { LoadProbe(std::vector<std::byte>(p, p + hdr.size()), {}, {}, "bad.hdr"); });
}

// An OpenEXR scanline header written by hand (OpenEXR file layout: magic, version 2, attributes
// as name\0 type\0 int32 size + value, a 0 byte, then one uint64 offset per chunk).
class ExrHeaderWriter {
 public:
  ExrHeaderWriter() {
    const unsigned char head[8] = {0x76, 0x2f, 0x31, 0x01, 0x02, 0x00, 0x00, 0x00};
    Raw(head, 8);
  }
  void Attribute(const std::string& name, const std::string& type, const std::string& value) {
    Raw(name.c_str(), name.size() + 1);
    Raw(type.c_str(), type.size() + 1);
    Int(static_cast<std::int32_t>(value.size()));
    Raw(value.data(), value.size());
  }
  static std::string Ints(std::initializer_list<std::int32_t> v) {
    std::string s;
    for (std::int32_t x : v) s.append(reinterpret_cast<const char*>(&x), 4);
    return s;
  }
  static std::string Float(float f) { return std::string(reinterpret_cast<const char*>(&f), 4); }
  void End() { bytes_.push_back(std::byte{0}); }
  void Offsets(std::size_t count, std::uint64_t value) {
    for (std::size_t i = 0; i < count; ++i) Raw(&value, 8);
  }
  std::vector<std::byte> bytes() const { return bytes_; }

 private:
  void Raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::byte*>(p);
    bytes_.insert(bytes_.end(), b, b + n);
  }
  void Int(std::int32_t v) { Raw(&v, 4); }
  std::vector<std::byte> bytes_;
};

std::vector<std::byte> HugeExrHeader(std::int32_t width, std::int32_t height, bool with_offsets) {
  ExrHeaderWriter w;
  std::string chlist;
  for (const char* name : {"B", "G", "R"}) {
    chlist += name;
    chlist += '\0';
    chlist += ExrHeaderWriter::Ints({2});  // FLOAT
    chlist += std::string(4, '\0');        // pLinear + reserved
    chlist += ExrHeaderWriter::Ints({1, 1});
  }
  chlist += '\0';
  w.Attribute("channels", "chlist", chlist);
  w.Attribute("compression", "compression", std::string(1, '\x03'));  // ZIP, 16 lines a chunk
  w.Attribute("dataWindow", "box2i", ExrHeaderWriter::Ints({0, 0, width - 1, height - 1}));
  w.Attribute("displayWindow", "box2i", ExrHeaderWriter::Ints({0, 0, width - 1, height - 1}));
  w.Attribute("lineOrder", "lineOrder", std::string(1, '\0'));
  w.Attribute("pixelAspectRatio", "float", ExrHeaderWriter::Float(1.0f));
  w.Attribute("screenWindowCenter", "v2f", ExrHeaderWriter::Float(0) + ExrHeaderWriter::Float(0));
  w.Attribute("screenWindowWidth", "float", ExrHeaderWriter::Float(1.0f));
  w.End();
  if (with_offsets) w.Offsets(static_cast<std::size_t>((height + 15) / 16), 1u << 20);
  return w.bytes();
}

// A real small EXR written by OpenImageIO with its data and display windows patched. The file is
// removed again at once (this runs again inside death-test children).
std::vector<std::byte> PatchedExr(std::int32_t width, std::int32_t height) {
  const std::string file = std::string(PROBEBAKE_BUILD_DIR) + "/test_scratch/patched-" +
                           std::to_string(::getpid()) + ".exr";
  fs::create_directories(fs::path(file).parent_path());
  testing::WriteExr(file, Filled(8, 48, 1.0f));
  auto bytes = testing::ReadBytes(file);
  fs::remove(file);
  for (const std::string key : {"dataWindow", "displayWindow"}) {
    const std::string pattern = key + std::string(1, '\0') + "box2i" + std::string(1, '\0');
    const std::string_view all(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    const std::size_t at = all.find(pattern);
    EXPECT_NE(at, std::string_view::npos) << key;
    if (at == std::string_view::npos) return bytes;
    const std::string box = ExrHeaderWriter::Ints({0, 0, width - 1, height - 1});
    std::memcpy(bytes.data() + at + pattern.size() + 4, box.data(), 16);
  }
  return bytes;
}

// Refused with kLimitExceeded or kMalformedInput, and never by allocating the claimed size: the
// load runs in a child process whose address space is capped at 1 GiB above its current size, so
// an attempt to allocate the ~120 GB the header claims would fail with bad_alloc (exit 100)
// instead of passing unnoticed on an overcommitting kernel.
[[noreturn]] void LoadUnderAddressSpaceCap(const std::vector<std::byte>& bytes) {
  long pages = 0;
  std::ifstream("/proc/self/statm") >> pages;
  const rlim_t cap =
      static_cast<rlim_t>(pages) * static_cast<rlim_t>(::sysconf(_SC_PAGESIZE)) + (rlim_t{1} << 30);
  const rlimit lim{cap, cap};
  ::setrlimit(RLIMIT_AS, &lim);
  int code = 101;
  try {
    LoadProbe(bytes, {}, {}, "huge.exr");
  } catch (const EngineError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    code = static_cast<int>(e.code());
  } catch (const std::bad_alloc&) {
    code = 100;
  }
  std::_Exit(code);
}

bool Refused(int status) {
  return WIFEXITED(status) && (WEXITSTATUS(status) == static_cast<int>(ErrorCode::kLimitExceeded) ||
                               WEXITSTATUS(status) == static_cast<int>(ErrorCode::kMalformedInput));
}

void ExpectRefusedWithoutHugeAllocation(const std::vector<std::byte>& bytes, const char* what) {
  EXPECT_EXIT(LoadUnderAddressSpaceCap(bytes), Refused, "huge.exr") << what;
}

TEST(HardInputDeathTest, HeaderClaiming100000SquaredIsRefused) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  ExpectRefusedWithoutHugeAllocation(HugeExrHeader(100000, 100000, false),
                                     "hand-written, header only");
  ExpectRefusedWithoutHugeAllocation(HugeExrHeader(100000, 100000, true),
                                     "hand-written, offset table");
  ExpectRefusedWithoutHugeAllocation(PatchedExr(100000, 100000), "patched OpenImageIO file");
}

// A few hundred bytes whose header declares a string attribute of 1.8 GB: OpenEXR allocates an
// attribute's declared size before reading it (its file checker too, which found this: the fuzz
// target's regression input tests/fuzz/regressions/probe/exr_string_attribute_2gb.exr). Refused
// before OpenEXR sees it, within the address-space cap.
std::vector<std::byte> HugeAttributeExr() {
  std::string h("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);
  h += std::string("comments\0string\0", 16);
  const std::uint32_t size = 0x70000000;
  for (int i = 0; i < 4; ++i) h += static_cast<char>((size >> (8 * i)) & 0xff);
  h += std::string(200, 'x');
  std::vector<std::byte> bytes(h.size());
  std::memcpy(bytes.data(), h.data(), h.size());
  return bytes;
}

TEST(HardInputDeathTest, AttributeLargerThanTheFileIsRefusedBeforeOpenExrAllocatesIt) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  ExpectRefusedWithoutHugeAllocation(HugeAttributeExr(), "a 1.8 GB string attribute");
  const std::string regression =
      std::string(PROBEBAKE_TEST_DATA) + "/../fuzz/regressions/probe/exr_string_attribute_2gb.exr";
  ExpectRefusedWithoutHugeAllocation(ReadFileBytes(regression, {}), "the fuzzer's input");
  const std::string msg = ExpectError(ErrorCode::kMalformedInput, [&] {
    LoadProbe(HugeAttributeExr(), {}, {}, "huge.exr");
  });
  EXPECT_NE(msg.find("declares an attribute larger than the file"), std::string::npos) << msg;
}

// A header over the size limits is kLimitExceeded whatever the format: an OpenEXR header's
// dataWindow is checked before OpenEXR's file checker (which would call it corrupt), as the
// Radiance header is.
TEST(HardInput, OverLimitHeaderIsTheSameKindForExrAndHdr) {
  for (const bool offsets : {false, true}) {
    const std::string msg = ExpectError(ErrorCode::kLimitExceeded, [&] {
      LoadProbe(HugeExrHeader(100000, 100000, offsets), {}, {}, "huge.exr");
    });
    EXPECT_NE(msg.find("100000x100000"), std::string::npos) << msg;
  }
  const std::string hdr = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 100000 +X 100000\n";
  std::vector<std::byte> bytes(hdr.size());
  std::memcpy(bytes.data(), hdr.data(), hdr.size());
  const std::string msg =
      ExpectError(ErrorCode::kLimitExceeded, [&] { LoadProbe(bytes, {}, {}, "huge.hdr"); });
  EXPECT_NE(msg.find("100000x100000"), std::string::npos) << msg;
}

// Over the configured limits with a plausible file: the limit check refuses it by name.
TEST(HardInput, LimitsAreCheckedAndNamed) {
  ScratchDir dir("limits");
  const std::string msg = ExpectError(ErrorCode::kLimitExceeded, [&] {
    LoadLimits limits;
    limits.max_width = 16;
    LoadProbe(ExrBytes(dir, "wide.exr", Filled(32, 16, 1.0f)), {}, limits, "wide.exr");
  });
  EXPECT_NE(msg.find("wide.exr"), std::string::npos) << msg;
  ExpectError(ErrorCode::kLimitExceeded, [&] {
    LoadLimits limits;
    limits.max_pixels = 511;
    LoadProbe(ExrBytes(dir, "many.exr", Filled(32, 16, 1.0f)), {}, limits, "many.exr");
  });
  ExpectError(ErrorCode::kLimitExceeded, [&] {
    LoadLimits limits;
    limits.max_file_bytes = 100;
    LoadProbe(ExrBytes(dir, "big.exr", Filled(32, 16, 1.0f)), {}, limits, "big.exr");
  });
}

// Many channels: R, G and B are picked by name wherever they are; the decoded size (every channel
// as float) is limited before the decoder allocates it.
TEST(HardInput, ManyChannelsPickRgbByNameWithinTheDecodedBytesLimit) {
  ScratchDir dir("channels");
  const int w = 8, h = 48, nc = 16;
  std::vector<std::string> names;
  for (int c = 0; c < nc; ++c) names.push_back("extra" + std::to_string(c));
  names[3] = "B";
  names[7] = "R";
  names[12] = "G";
  std::vector<float> values(static_cast<std::size_t>(w) * h * nc);
  for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p)
    for (int c = 0; c < nc; ++c) values[p * nc + c] = static_cast<float>(100 + c);
  const std::string file = dir.File("channels.exr");
  testing::WriteExrChannels(file, w, h, names, values);
  const auto bytes = testing::ReadBytes(file);
  const Probe p = LoadProbe(bytes, {}, {}, "channels.exr");
  ASSERT_EQ(p.cube.size, w);
  EXPECT_EQ(p.cube.texels[0], 107.0f);  // R
  EXPECT_EQ(p.cube.texels[1], 112.0f);  // G
  EXPECT_EQ(p.cube.texels[2], 103.0f);  // B
  LoadLimits limits;
  limits.max_decoded_bytes = std::int64_t{w} * h * nc * 4 - 1;
  const std::string msg =
      ExpectError(ErrorCode::kLimitExceeded, [&] { LoadProbe(bytes, {}, limits, "channels.exr"); });
  EXPECT_NE(msg.find("decoded bytes"), std::string::npos) << msg;
  EXPECT_EQ(LoadLimits{}.max_decoded_bytes, std::int64_t{1} << 32);
}

// --- the command line: exit codes, and no output folder on failure -------------------------------

TEST(HardInput, CommandLineExitCodesAndNoOutputOnFailure) {
  ScratchDir dir("cli");
  const std::string bin = testing::ProbebakedPath();
  ASSERT_TRUE(fs::exists(bin));
  const std::string good_spec = dir.File("good.json");
  testing::WriteText(good_spec, R"({"irradiance": {"size": 4}})");
  const std::string bad_spec = dir.File("bad.json");
  testing::WriteText(bad_spec, R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 1.5}]}})");

  std::mt19937 rng(9);
  std::vector<std::byte> noise(4096);
  for (auto& b : noise) b = static_cast<std::byte>(rng() & 0xff);
  const unsigned char magic[4] = {0x76, 0x2f, 0x31, 0x01};
  std::memcpy(noise.data(), magic, 4);
  testing::WriteBytes(dir.File("noise.exr"), noise);
  testing::WriteBytes(dir.File("huge.exr"), HugeExrHeader(100000, 100000, true));
  RgbImage nan_img = Filled(4, 24, 0.5f);
  nan_img.Pixel(2, 3)[1] = kNaN;
  testing::WriteExr(dir.File("nan.exr"), nan_img);
  testing::WriteText(dir.File("strict.json"), R"({"input": {"sanitize": "strict"}, "sh": {}})");
  testing::WriteExr(dir.File("ok.exr"), Filled(4, 24, 0.5f));
  // A folder of faces without -Z.
  fs::create_directories(dir.File("five_faces"));
  for (const char* f : {"px", "nx", "py", "ny", "pz"})
    testing::WriteExr(dir.File(std::string("five_faces/") + f + ".exr"), Filled(4, 4, 0.5f));

  struct Case {
    std::string probe, spec;
    std::vector<int> codes;
    std::string stderr_has;
  };
  const std::vector<Case> cases = {
      {"noise.exr", good_spec, {service::kExitBadInput}, "noise.exr"},
      // Over the size limits: exit 6 whatever the format (the file checker alone would say 3).
      {"huge.exr", good_spec, {service::kExitExhausted}, "huge.exr"},
      {"nan.exr", dir.File("strict.json"), {service::kExitBadInput}, "pixel (2, 3)"},
      {"ok.exr", bad_spec, {service::kExitBadInput}, "specular.levels[0].roughness"},
      // An input that cannot be read is an invalid probe (3), not an output failure (7).
      {"missing.exr", good_spec, {service::kExitBadInput}, "missing.exr"},
      {"five_faces", good_spec, {service::kExitBadInput}, "no face file named nz"},
  };
  int index = 0;
  for (const Case& c : cases) {
    const std::string out = dir.File("out" + std::to_string(index));
    const std::string err = dir.File("stderr" + std::to_string(index++) + ".txt");
    const int code = testing::RunCommand(bin + " bake " + dir.File(c.probe) + " --spec " + c.spec +
                                         " --out " + out + " --quiet 2>" + err + " >/dev/null");
    EXPECT_NE(std::find(c.codes.begin(), c.codes.end(), code), c.codes.end())
        << c.probe << ": exit " << code << ", stderr: " << testing::ReadText(err);
    EXPECT_FALSE(fs::exists(out)) << c.probe
                                  << ": the output folder must not exist after a failure";
    EXPECT_NE(testing::ReadText(err).find(c.stderr_has), std::string::npos)
        << c.probe << ": " << testing::ReadText(err);
  }
  // No temporary folders left beside the outputs either.
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".out"), std::string::npos) << entry.path();
  // And the good case works: exit 0, manifest present (CPU only: no device start-up cost).
  const std::string out = dir.File("out_ok");
  EXPECT_EQ(testing::RunCommand(bin + " bake " + dir.File("ok.exr") + " --spec " + good_spec +
                                " --out " + out + " --quiet --no-opencl >/dev/null 2>&1"),
            0);
  EXPECT_TRUE(fs::exists(out + "/manifest.json"));
}

}  // namespace
}  // namespace probebake::engine
