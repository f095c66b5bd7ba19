#include "support/test_files.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "commands/bake_command.h"

namespace probebake::testing {

namespace fs = std::filesystem;

ScratchDir::ScratchDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string test = info ? std::string(info->test_suite_name()) + "." + info->name() : "none";
  std::replace(test.begin(), test.end(), '/', '_');
  path_ = std::string(PROBEBAKE_BUILD_DIR) + "/test_scratch/" + test + "-" + name + "-" +
          std::to_string(::getpid());
  fs::remove_all(path_);
  fs::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  if (!::testing::Test::HasFailure()) {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
}

void WriteExr(const std::string& path, const RgbImage& image, bool zip) {
  OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", zip ? "zip" : "none");
  auto out = OIIO::ImageOutput::create("openexr");
  ASSERT_TRUE(out) << "no OpenImageIO openexr writer";
  ASSERT_TRUE(out->open(path, spec)) << path << ": " << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, image.rgb.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

void WriteExrChannels(const std::string& path, int width, int height,
                      const std::vector<std::string>& names, const std::vector<float>& values) {
  OIIO::ImageSpec spec(width, height, static_cast<int>(names.size()), OIIO::TypeDesc::FLOAT);
  spec.channelnames = names;
  spec.alpha_channel = -1;
  spec.attribute("compression", "zip");
  auto out = OIIO::ImageOutput::create("openexr");
  ASSERT_TRUE(out) << "no OpenImageIO openexr writer";
  ASSERT_TRUE(out->open(path, spec)) << path << ": " << out->geterror();
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, values.data())) << out->geterror();
  ASSERT_TRUE(out->close()) << out->geterror();
}

RgbImage ReadExr(const std::string& path) {
  RgbImage img;
  auto in = OIIO::ImageInput::open(path);
  EXPECT_TRUE(in) << path << ": " << OIIO::geterror();
  if (!in) return img;
  const OIIO::ImageSpec& spec = in->spec();
  EXPECT_GE(spec.nchannels, 3) << path;
  img.width = spec.width;
  img.height = spec.height;
  img.rgb.resize(static_cast<std::size_t>(img.width) * img.height * 3);
  EXPECT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, img.rgb.data()))
      << path << ": " << in->geterror();
  in->close();
  return img;
}

std::vector<std::byte> ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << path;
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> bytes(chars.size());
  std::transform(chars.begin(), chars.end(), bytes.begin(), [](char c) { return std::byte(c); });
  return bytes;
}

void WriteBytes(const std::string& path, const std::vector<std::byte>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  EXPECT_TRUE(out.flush()) << path;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  EXPECT_TRUE(out.flush()) << path;
}

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(ReadText(path)); }

int RunBakeInProcess(const std::string& probe, const std::string& spec_json,
                     const std::string& out_dir, bool opencl) {
  const std::string spec_path = out_dir + ".spec.json";
  WriteText(spec_path, spec_json);
  commands::BakeCommandOptions options;
  options.probe = probe;
  options.spec = spec_path;
  options.out = out_dir;
  options.threads = 0;
  options.quiet = true;
  options.no_opencl = !opencl;
  options.no_cache = true;  // the tests check the engine, never a cached result
  return commands::RunBakeCommand(options);
}

std::string ProbebakedPath() {
  const std::string path = std::string(PROBEBAKE_BUILD_DIR) + "/server/probebaked";
  EXPECT_TRUE(fs::exists(path)) << path
                                << " is missing: build the probebaked target before this test";
  return path;
}

int RunCommand(const std::string& command_line) {
  const int status = std::system(command_line.c_str());
  if (status == -1 || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

std::string FailureImageDir() {
  const std::string dir = std::string(PROBEBAKE_BUILD_DIR) + "/test_failures";
  fs::create_directories(dir);
  return dir;
}

ImageDiff Compare(const std::vector<double>& out, const std::vector<double>& ref, double floor) {
  ImageDiff d;
  EXPECT_EQ(out.size(), ref.size());
  double num = 0, den = 0;
  for (std::size_t k = 0; k < std::min(out.size(), ref.size()); ++k) {
    const double e = out[k] - ref[k];
    num += e * e;
    den += ref[k] * ref[k];
    d.max_abs = std::max(d.max_abs, std::abs(e));
    d.max_rel = std::max(d.max_rel, std::abs(e) / std::max(std::abs(ref[k]), floor));
    if (!std::isfinite(out[k])) d.max_rel = d.max_abs = INFINITY;
  }
  d.rel_rms = den > 0 ? std::sqrt(num / den) : std::sqrt(num);
  return d;
}

std::string WriteFailureImages(const std::string& name, int width, int height,
                               const std::vector<double>& out, const std::vector<double>& ref) {
  const std::string dir = FailureImageDir();
  RgbImage o{width, height, {}}, r{width, height, {}}, e{width, height, {}};
  for (std::size_t k = 0; k < out.size() && k < ref.size(); ++k) {
    o.rgb.push_back(static_cast<float>(out[k]));
    r.rgb.push_back(static_cast<float>(ref[k]));
    e.rgb.push_back(static_cast<float>(std::abs(out[k] - ref[k])));
  }
  WriteExr(dir + "/" + name + "_out.exr", o);
  WriteExr(dir + "/" + name + "_ref.exr", r);
  WriteExr(dir + "/" + name + "_err.exr", e);
  return dir;
}

std::vector<double> ToDouble(const std::vector<float>& v) { return {v.begin(), v.end()}; }

}  // namespace probebake::testing
