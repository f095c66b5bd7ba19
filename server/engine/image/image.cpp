#include "engine/image/image.h"

#include <Imath/ImathBox.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCheckFile.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>

#include "engine/base/errors.h"
#include "engine/base/output_files.h"

namespace probebake::engine {

namespace {

void ConfigureOiioOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Never guess a reader from content the format check did not accept.
    OIIO::attribute("try_all_readers", 0);
    // Decoding threads are ours to schedule (one Executor per process).
    OIIO::attribute("threads", 1);
    OIIO::attribute("exr_threads", 1);
  });
}

}  // namespace

ImageFormat DetectImageFormat(std::span<const std::byte> bytes) {
  static constexpr unsigned char kExrMagic[4] = {0x76, 0x2f, 0x31, 0x01};
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), kExrMagic, 4) == 0) {
    return ImageFormat::kOpenExr;
  }
  // Radiance files start with "#?RADIANCE" or "#?RGBE" (some writers put another program name).
  if (bytes.size() >= 2 && static_cast<char>(bytes[0]) == '#' &&
      static_cast<char>(bytes[1]) == '?') {
    return ImageFormat::kRadianceHdr;
  }
  return ImageFormat::kUnknown;
}

std::vector<std::byte> ReadFileBytes(const std::string& path, const LoadLimits& limits) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw EngineError(ErrorCode::kUnreadableInput, path + ": cannot open file");
  const std::streamoff size = in.tellg();
  if (size < 0) throw EngineError(ErrorCode::kUnreadableInput, path + ": cannot read file size");
  if (size > limits.max_file_bytes) {
    throw EngineError(ErrorCode::kLimitExceeded, path + ": file is " + std::to_string(size) +
                                                     " bytes, over the limit of " +
                                                     std::to_string(limits.max_file_bytes));
  }
  std::vector<std::byte> bytes(static_cast<std::size_t>(size));
  in.seekg(0);
  if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) {
    throw EngineError(ErrorCode::kUnreadableInput, path + ": read failed");
  }
  return bytes;
}

namespace {

// Refuses an image over `limits` (kLimitExceeded, naming it and the limits). `channels` 0: not
// known yet (only width, height and pixels are checked).
void CheckImageLimits(std::int64_t w, std::int64_t h, std::int64_t channels,
                      const LoadLimits& limits, const std::string& name) {
  const std::int64_t decoded_bytes = w * h * channels * 4;
  if (w <= limits.max_width && h <= limits.max_height && w * h <= limits.max_pixels &&
      channels <= limits.max_channels && decoded_bytes <= limits.max_decoded_bytes) {
    return;
  }
  throw EngineError(
      ErrorCode::kLimitExceeded,
      name + ": " + std::to_string(w) + "x" + std::to_string(h) +
          (channels > 0 ? " with " + std::to_string(channels) + " channels" : std::string()) +
          " is over the limits (" + std::to_string(limits.max_width) + "x" +
          std::to_string(limits.max_height) + ", " + std::to_string(limits.max_pixels) +
          " pixels, " + std::to_string(limits.max_channels) + " channels, " +
          std::to_string(limits.max_decoded_bytes) + " decoded bytes" +
          (channels > 0 ? "; this one needs " + std::to_string(decoded_bytes) : std::string()) +
          ")");
}

// What the attribute walk of an OpenEXR header finds, read within the bytes (name, type, int32
// size, value) without decoding anything: whether every header of the file is complete with every
// attribute's declared size inside the file, and the size of the first part's dataWindow. OpenEXR
// allocates an attribute's declared size before it reads the value, so a few hundred bytes that
// declare a 2 GB string attribute would make even its file checker allocate 2 GB: such a file is
// refused before OpenEXR sees it (tests/fuzz/regressions/probe).
struct ExrHeaderScan {
  bool bounded = false;
  std::optional<std::pair<std::int64_t, std::int64_t>> data_window;
};

ExrHeaderScan ScanExrHeader(std::span<const std::byte> bytes) {
  ExrHeaderScan scan;
  if (bytes.size() < 8) return scan;
  const auto read_i32 = [&](std::size_t where) {
    std::uint32_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(bytes[where + i]);
    return static_cast<std::int32_t>(v);
  };
  const bool multipart = (read_i32(4) & 0x1000) != 0;
  std::size_t at = 8;  // magic number and version
  // A name or type: at most 255 bytes and a terminating 0 (OpenEXR's own limit).
  const auto read_string = [&](std::string* out) {
    const std::size_t begin = at;
    while (at < bytes.size() && bytes[at] != std::byte{0} && at - begin < 256) ++at;
    if (at >= bytes.size() || bytes[at] != std::byte{0}) return false;
    out->assign(reinterpret_cast<const char*>(bytes.data()) + begin, at - begin);
    ++at;
    return true;
  };
  for (int header = 0; header < 1024; ++header) {
    for (int attribute = 0;; ++attribute) {
      if (attribute >= 4096) return scan;
      std::string attr, type;
      if (!read_string(&attr)) return scan;
      if (attr.empty()) break;  // the end of this header
      if (!read_string(&type) || at + 4 > bytes.size()) return scan;
      const std::int32_t size = read_i32(at);
      at += 4;
      if (size < 0 || static_cast<std::size_t>(size) > bytes.size() - at) return scan;
      if (header == 0 && attr == "dataWindow" && type == "box2i" && size == 16) {
        const std::int64_t xmin = read_i32(at), ymin = read_i32(at + 4);
        const std::int64_t xmax = read_i32(at + 8), ymax = read_i32(at + 12);
        if (xmax >= xmin && ymax >= ymin) scan.data_window = std::pair{xmax - xmin + 1, ymax - ymin + 1};
      }
      at += static_cast<std::size_t>(size);
    }
    if (!multipart) {
      scan.bounded = true;
      return scan;
    }
    // Multi-part: the headers end with an empty one (a lone 0 byte).
    if (at < bytes.size() && bytes[at] == std::byte{0}) {
      scan.bounded = true;
      return scan;
    }
  }
  return scan;
}

}  // namespace

namespace {

// An OpenImageIO reader opened on `bytes` with its header read into `spec`, after the format,
// file size and header checks. `walk_file`: OpenEXR's file checker walks the whole file first
// (before pixels are decoded); a header read needs only the bounded header scan.
std::unique_ptr<OIIO::ImageInput> OpenImage(std::span<const std::byte> bytes,
                                            const LoadLimits& limits, const std::string& name,
                                            OIIO::Filesystem::IOMemReader& proxy,
                                            OIIO::ImageSpec& spec, bool walk_file) {
  ConfigureOiioOnce();
  if (static_cast<std::int64_t>(bytes.size()) > limits.max_file_bytes) {
    throw EngineError(ErrorCode::kLimitExceeded, name + ": " + std::to_string(bytes.size()) +
                                                     " bytes, over the limit of " +
                                                     std::to_string(limits.max_file_bytes));
  }
  const ImageFormat format = DetectImageFormat(bytes);
  if (format == ImageFormat::kUnknown) {
    throw EngineError(ErrorCode::kUnsupportedFormat,
                      name + ": not an OpenEXR or Radiance HDR file (unrecognised magic bytes)");
  }
  if (format == ImageFormat::kOpenExr) {
    // A header over the size limits is the same failure kind whatever the format (the file checker
    // below would call it corrupt).
    const ExrHeaderScan header = ScanExrHeader(bytes);
    if (header.data_window) {
      CheckImageLimits(header.data_window->first, header.data_window->second, 0, limits, name);
    }
    if (!header.bounded) {
      throw EngineError(ErrorCode::kMalformedInput,
                        name + ": OpenEXR header is truncated or declares an attribute larger "
                               "than the file");
    }
    // The OSS-Fuzz entry point of OpenEXR: walks the whole file with memory and time limits, so
    // corrupt or hostile headers are refused before the real decoder sees them.
    if (walk_file && Imf::checkOpenEXRFile(reinterpret_cast<const char*>(bytes.data()), bytes.size(),
                              /*reduceMemory=*/true, /*reduceTime=*/true)) {
      throw EngineError(ErrorCode::kMalformedInput,
                        name + ": OpenEXR file is corrupt, truncated or too large to decode");
    }
  }
  const char* reader = format == ImageFormat::kOpenExr ? "openexr" : "hdr";
  auto in = OIIO::ImageInput::create(reader);
  if (!in) throw EngineError(ErrorCode::kInternal, std::string("no OpenImageIO reader ") + reader);
  OIIO::ImageSpec config;
  if (!in->supports("ioproxy") || !in->set_ioproxy(&proxy) || !in->open(name, spec, config)) {
    std::string err = in->geterror();
    throw EngineError(ErrorCode::kMalformedInput,
                      name + ": cannot decode header" + (err.empty() ? "" : ": " + err));
  }
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    throw EngineError(ErrorCode::kMalformedInput, name + ": empty image");
  }
  CheckImageLimits(spec.width, spec.height, spec.nchannels, limits, name);
  return in;
}

}  // namespace

ImageHeader ReadImageHeader(std::span<const std::byte> bytes, const LoadLimits& limits,
                            const std::string& name) {
  OIIO::Filesystem::IOMemReader proxy(const_cast<std::byte*>(bytes.data()), bytes.size());
  OIIO::ImageSpec spec;
  auto in = OpenImage(bytes, limits, name, proxy, spec, /*walk_file=*/false);
  in->close();
  return ImageHeader{spec.width, spec.height, spec.nchannels};
}

namespace {

// An OpenEXR input stream over bytes in memory.
class MemoryStream final : public Imf::IStream {
 public:
  explicit MemoryStream(std::span<const std::byte> bytes) : Imf::IStream("memory"), bytes_(bytes) {}
  bool read(char c[], int n) override {
    if (n < 0 || static_cast<std::size_t>(n) > bytes_.size() - at_)
      throw std::runtime_error("read past the end of the file");
    std::memcpy(c, bytes_.data() + at_, static_cast<std::size_t>(n));
    at_ += static_cast<std::size_t>(n);
    return at_ < bytes_.size();
  }
  std::uint64_t tellg() override { return at_; }
  void seekg(std::uint64_t pos) override {
    if (pos > bytes_.size()) throw std::runtime_error("seek past the end of the file");
    at_ = static_cast<std::size_t>(pos);
  }

 private:
  std::span<const std::byte> bytes_;
  std::size_t at_ = 0;
};

// The R, G, B channels of an OpenEXR file (first part, full-resolution level) decoded by OpenEXR
// straight into the image, for files that have them by those names at full sampling; nothing
// otherwise, or when OpenEXR refuses the file (DecodeImage then reads it through OpenImageIO,
// which reports its own error). Several times faster than OpenImageIO's scanline reads (a
// 1024x512 DWAB probe: 5 ms against ~65 ms), with the same values for half and float channels: both
// convert half to float exactly.
std::optional<Image> DecodeExrRgb(std::span<const std::byte> bytes) {
  try {
    MemoryStream stream(bytes);
    Imf::InputFile file(stream);
    const Imf::Header& header = file.header();
    const Imath::Box2i dw = header.dataWindow();
    const Imf::ChannelList& channels = header.channels();
    const char* names[3] = {"R", "G", "B"};
    for (const char* n : names) {
      const Imf::Channel* c = channels.findChannel(n);
      // UINT channels: OpenImageIO scales them to [0, 1] (its path keeps doing so).
      if (!c || c->xSampling != 1 || c->ySampling != 1 ||
          (c->type != Imf::HALF && c->type != Imf::FLOAT)) {
        return std::nullopt;
      }
    }
    Image img;
    img.width = dw.max.x - dw.min.x + 1;
    img.height = dw.max.y - dw.min.y + 1;
    img.rgb.resize(static_cast<std::size_t>(img.width) * img.height * 3);
    // Slices address pixel (x, y) of the data window as base + x * 12 + y * row.
    const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(img.width) * 3 * sizeof(float);
    char* origin =
        reinterpret_cast<char*>(img.rgb.data()) -
        static_cast<std::ptrdiff_t>(dw.min.x) * 3 * static_cast<std::ptrdiff_t>(sizeof(float)) -
        static_cast<std::ptrdiff_t>(dw.min.y) * row;
    Imf::FrameBuffer fb;
    for (int c = 0; c < 3; ++c) {
      fb.insert(names[c], Imf::Slice(Imf::FLOAT, origin + c * sizeof(float), 3 * sizeof(float),
                                     static_cast<std::size_t>(row)));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return img;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

Image DecodeImage(std::span<const std::byte> bytes, const LoadLimits& limits,
                  const std::string& name) {
  OIIO::Filesystem::IOMemReader proxy(const_cast<std::byte*>(bytes.data()), bytes.size());
  OIIO::ImageSpec spec;
  auto in = OpenImage(bytes, limits, name, proxy, spec, /*walk_file=*/true);
  if (DetectImageFormat(bytes) == ImageFormat::kOpenExr) {
    if (std::optional<Image> img = DecodeExrRgb(bytes);
        img && img->width == spec.width && img->height == spec.height) {
      in->close();
      return std::move(*img);
    }
  }
  const int w = spec.width, h = spec.height, nc = spec.nchannels;
  // Pick R, G, B by name when present, else the first three (grey for 1-2 channels).
  int ch[3] = {0, std::min(1, nc - 1), std::min(2, nc - 1)};
  if (nc < 3) ch[1] = ch[2] = 0;
  for (int c = 0; c < nc; ++c) {
    const std::string& cn = spec.channelnames[c];
    if (cn == "R" || cn == "r") ch[0] = c;
    if (cn == "G" || cn == "g") ch[1] = c;
    if (cn == "B" || cn == "b") ch[2] = c;
  }
  std::vector<float> all(static_cast<std::size_t>(w) * h * nc);
  if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, all.data())) {
    std::string err = in->geterror();
    throw EngineError(ErrorCode::kMalformedInput,
                      name + ": cannot decode pixels" + (err.empty() ? "" : ": " + err));
  }
  in->close();
  Image img;
  img.width = w;
  img.height = h;
  img.rgb.resize(static_cast<std::size_t>(w) * h * 3);
  for (std::size_t p = 0; p < static_cast<std::size_t>(w) * h; ++p)
    for (int c = 0; c < 3; ++c) img.rgb[p * 3 + c] = all[p * nc + ch[c]];
  return img;
}

Image ReadImageFile(const std::string& path, const LoadLimits& limits) {
  const std::vector<std::byte> bytes = ReadFileBytes(path, limits);
  return DecodeImage(bytes, limits, path);
}

float ClampToHalfRange(float v, std::int64_t& clamped) {
  if (v > kHalfMax) {
    ++clamped;
    return kHalfMax;
  }
  if (v < -kHalfMax) {
    ++clamped;
    return -kHalfMax;
  }
  return v;
}

std::string EncodeExr(int width, int height, std::span<const float> rgb, PixelType pixel,
                      std::int64_t* clamped_out, JobControl* control) {
  ConfigureOiioOnce();
  std::int64_t clamped = 0;
  std::vector<float> clamped_copy;
  std::span<const float> data = rgb;
  if (pixel == PixelType::kHalf) {
    clamped_copy.assign(rgb.begin(), rgb.end());
    for (float& v : clamped_copy) v = ClampToHalfRange(v, clamped);
    data = clamped_copy;
  }
  OIIO::ImageSpec spec(width, height, 3,
                       pixel == PixelType::kHalf ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
  spec.attribute("compression", "zip");
  spec.attribute("Software", "probebake");
  // OIIO stamps the time of writing as capDate unless DateTime is set; outputs must be
  // reproducible byte for byte (equal cache keys, equal bytes), so no capture date is recorded.
  spec.attribute("DateTime", "");
  // Encoded in memory (OIIO's IOProxy): the same bytes as a file written by OpenEXR.
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  auto out = OIIO::ImageOutput::create("openexr");
  if (!out || !out->set_ioproxy(&proxy) || !out->open("output.exr", spec)) {
    throw EngineError(ErrorCode::kInternal,
                      "EXR encoder: cannot open" + (out ? ": " + out->geterror() : std::string()));
  }
  // Bands of 64 scanlines (four ZIP blocks of 16) when a control is to be checked between them;
  // the bytes are the same as from one write_image.
  const int band = control ? 64 : height;
  for (int y = 0; y < height; y += band) {
    if (control) control->Check();
    const int end = std::min(height, y + band);
    const float* rows = data.data() + static_cast<std::size_t>(y) * width * 3;
    if (!out->write_scanlines(y, end, 0, OIIO::TypeDesc::FLOAT, rows)) {
      throw EngineError(ErrorCode::kInternal, "EXR encoder: " + out->geterror());
    }
  }
  if (!out->close()) throw EngineError(ErrorCode::kInternal, "EXR encoder: " + out->geterror());
  if (clamped_out) *clamped_out = clamped;
  return std::string(bytes.begin(), bytes.end());
}

std::int64_t WriteExr(const std::string& path, int width, int height, std::span<const float> rgb,
                      PixelType pixel) {
  std::int64_t clamped = 0;
  WriteFileBytes(path, EncodeExr(width, height, rgb, pixel, &clamped));
  return clamped;
}

std::int64_t AddCubeExr(OutputFiles& out, const std::string& name, const CubeMap& cube,
                        PixelType pixel, JobControl* control) {
  std::int64_t clamped = 0;
  out.Add(name, EncodeExr(cube.size, 6 * cube.size, cube.texels, pixel, &clamped, control));
  return clamped;
}

}  // namespace probebake::engine
