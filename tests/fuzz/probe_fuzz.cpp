// Fuzz target: the probe decoder and layout detection, as a bake meets an uploaded file (header
// read for admission, decode, sanitising, layout, resampling to a small cube). Any exception
// other than EngineError, any crash or sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "engine/base/errors.h"
#include "engine/image/image.h"
#include "engine/image/probe.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace probebake::engine;
  // Small limits, so that one input costs milliseconds, not seconds.
  LoadLimits limits;
  limits.max_file_bytes = 4 << 20;
  limits.max_width = 4096;
  limits.max_height = 4096;
  limits.max_pixels = 1 << 18;
  limits.max_decoded_bytes = 32 << 20;
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  ProbeFile file{std::make_shared<const std::string>(reinterpret_cast<const char*>(data), size),
                 std::string(64, '0')};
  try {
    const ProbeShape shape = ReadProbeShape(std::span(&file, 1), InputOptions{}, limits, "fuzz");
    // A small cube: the resampling and the cube layouts' face copies run, in bounded time.
    InputOptions options;
    options.face_size = shape.layout == Layout::kLatLong ? 8 : shape.native_face;
    if (shape.native_face > 64) return 0;
    InputOptions resolved = options;
    LoadProbeFiles(std::span(&file, 1), resolved, limits, "fuzz");
  } catch (const EngineError&) {
  }
  try {
    DecodeImage(bytes, limits, "fuzz");
  } catch (const EngineError&) {
  }
  return 0;
}
