// Linear RGB float images, decoding of untrusted OpenEXR / Radiance HDR bytes (format chosen by
// magic bytes, never by extension), and the canonical EXR writer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/base/executor.h"
#include "engine/base/output_files.h"
#include "engine/cubemap/cubemap.h"
#include "engine/job/job.h"

namespace probebake::engine {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgb;  // width * height * 3, row 0 at the top
  const float* Pixel(int x, int y) const {
    return &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
  }
  float* Pixel(int x, int y) { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
};

// Checked before any pixel is allocated (README, "Input limits").
struct LoadLimits {
  std::int64_t max_file_bytes = std::int64_t{1} << 30;  // 1 GiB
  int max_width = 32768;
  int max_height = 32768;
  std::int64_t max_pixels = std::int64_t{1} << 28;  // 268 M pixels = 3 GiB as RGB float
  int max_channels = 64;
  // width * height * channels * 4: the decoder reads every channel as float before keeping R, G,
  // B. 4 GiB admits RGBA at max_pixels; a small, highly compressed file claiming many channels
  // would otherwise ask for up to 64 GiB.
  std::int64_t max_decoded_bytes = std::int64_t{1} << 32;
};

enum class ImageFormat { kUnknown, kOpenExr, kRadianceHdr };
ImageFormat DetectImageFormat(std::span<const std::byte> bytes);

// Decodes an image; 1- and 2-channel images are read as grey, more than three channels keep
// R, G, B (by name, else the first three). `name` is used in error messages only.
// Throws EngineError: kUnsupportedFormat, kMalformedInput, kLimitExceeded.
Image DecodeImage(std::span<const std::byte> bytes, const LoadLimits& limits,
                  const std::string& name);

// The size and channel count a file's header declares, read without decoding any pixel (the
// admission of a bake estimates its cost from it). The same format, size and limit checks as
// DecodeImage, so a header it accepts is one DecodeImage does not refuse for its size; OpenEXR's
// walk of the whole file is left to the decode.
// Throws EngineError: kUnsupportedFormat, kMalformedInput, kLimitExceeded.
struct ImageHeader {
  int width = 0;
  int height = 0;
  int channels = 0;
};
ImageHeader ReadImageHeader(std::span<const std::byte> bytes, const LoadLimits& limits,
                            const std::string& name);

// Reads a whole file (refusing one over limits.max_file_bytes). Throws EngineError
// (kUnreadableInput, kLimitExceeded).
std::vector<std::byte> ReadFileBytes(const std::string& path, const LoadLimits& limits);

// Half outputs clamp to this (the largest finite fp16) before conversion.
inline constexpr float kHalfMax = 65504.0f;

// `v` limited to the half range [-kHalfMax, kHalfMax], counting a clamp in `clamped`.
float ClampToHalfRange(float v, std::int64_t& clamped);

// An RGB image encoded as OpenEXR (float32 or half, ZIP compression, no capture date, so equal
// pixels give equal bytes). `clamped` (may be null) receives the number of channel values clamped
// to kHalfMax for half output. With `control`, the image is written in bands of scanlines and
// control->Check() runs between them (a large level is minutes of single-threaded ZIP; a cancel
// must not wait for it). Throws EngineError(kInternal) if the encoder fails.
std::string EncodeExr(int width, int height, std::span<const float> rgb, PixelType pixel,
                      std::int64_t* clamped = nullptr, JobControl* control = nullptr);

// EncodeExr written to `path`; returns the clamp count. Throws EngineError(kIo).
std::int64_t WriteExr(const std::string& path, int width, int height, std::span<const float> rgb,
                      PixelType pixel);

// The canonical form of one cube level, S x 6S with the faces stacked in face order, added to
// `out` as `name`; returns the clamp count.
std::int64_t AddCubeExr(OutputFiles& out, const std::string& name, const CubeMap& cube,
                        PixelType pixel, JobControl* control = nullptr);

// Reads an EXR/HDR file from disk into an Image (for tests and tools; same checks as DecodeImage).
Image ReadImageFile(const std::string& path, const LoadLimits& limits = {});

}  // namespace probebake::engine
