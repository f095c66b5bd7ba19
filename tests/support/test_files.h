// Test helpers around files: a scratch folder per test, EXR read/write through OpenImageIO
// directly (not through the engine, so the engine's reader and writer are under test), running
// the in-process bake command and the probebaked binary, and image comparison that leaves
// *_out.exr, *_ref.exr and *_err.exr in the build folder when it fails.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace probebake::testing {

// A fresh, empty folder under the build folder, removed again when the test passes.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<float> rgb;  // row 0 at the top
  float* Pixel(int x, int y) { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
  const float* Pixel(int x, int y) const {
    return &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
  }
};

// float32 RGB OpenEXR, no compression unless `zip`. Aborts the test (gtest fatal failure) on error.
void WriteExr(const std::string& path, const RgbImage& image, bool zip = false);
// Any number of named float channels, interleaved per pixel (ZIP compression).
void WriteExrChannels(const std::string& path, int width, int height,
                      const std::vector<std::string>& names, const std::vector<float>& values);
// Reads the first three channels as float. Aborts the test on error.
RgbImage ReadExr(const std::string& path);

std::vector<std::byte> ReadBytes(const std::string& path);
void WriteBytes(const std::string& path, const std::vector<std::byte>& bytes);
std::string ReadText(const std::string& path);
void WriteText(const std::string& path, const std::string& text);
nlohmann::json ReadJson(const std::string& path);

// Runs `probebaked bake` in-process (commands::RunBakeCommand, the same code as the binary) with
// the spec text written to a file beside the output. Returns the exit code. By default the bake
// runs on the CPU only (no OpenCL device: every output is the float64 reference); with
// `opencl` it uses the device the command would pick, as the shipped binary does.
int RunBakeInProcess(const std::string& probe, const std::string& spec_json,
                     const std::string& out_dir, bool opencl = false);

// Path of the probebaked binary of this build; fails the test when it was not built.
std::string ProbebakedPath();
// Runs a shell command line, returns its exit status (-1 if it did not exit normally).
int RunCommand(const std::string& command_line);

// Folder under the build tree where failing image tests leave their images.
std::string FailureImageDir();

struct ImageDiff {
  double rel_rms = 0;  // sqrt(sum (out - ref)^2 / sum ref^2) over every channel value
  double max_abs = 0;  // max |out - ref|
  double max_rel = 0;  // max |out - ref| / max(|ref|, floor)
};
ImageDiff Compare(const std::vector<double>& out, const std::vector<double>& ref, double floor);

// Writes name_out.exr, name_ref.exr and name_err.exr (|out - ref|) into FailureImageDir() for an
// image of width x height RGB values; returns the folder.
std::string WriteFailureImages(const std::string& name, int width, int height,
                               const std::vector<double>& out, const std::vector<double>& ref);

std::vector<double> ToDouble(const std::vector<float>& v);

}  // namespace probebake::testing
