// The texel formats of the KTX2 and DDS files (outputs_job.h Ktx2Format; docs/containers.md):
// each mip's bytes, face by face, and the cube a reader decodes from them, for the manifest's
// encoding error.
#include <Imath/half.h>
#include <astcenc.h>

#include <algorithm>
#include <cstring>
#include <memory>

#include "engine/base/errors.h"
#include "engine/containers/bc6h.h"
#include "engine/containers/containers.h"
#include "engine/image/image.h"

namespace probebake::engine {

namespace {

constexpr std::uint16_t kHalfOne = 0x3C00;

void Put16(std::string& s, std::uint16_t v) {
  s.push_back(static_cast<char>(v & 0xFF));
  s.push_back(static_cast<char>(v >> 8));
}

void Put32(std::string& s, float f) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

// ASTC 4x4, HDR RGB with LDR alpha (alpha is 1 everywhere): libastcenc's "medium" preset, one
// thread (the container writers run on the bake's own thread; docs/containers.md, "ASTC 4x4 HDR"
// for the presets measured).
const float kAstcQuality = ASTCENC_PRE_MEDIUM;

struct AstcContextFree {
  void operator()(astcenc_context* c) const { astcenc_context_free(c); }
};

void CheckAstc(astcenc_error e, const char* what) {
  if (e != ASTCENC_SUCCESS) {
    throw EngineError(ErrorCode::kInternal,
                      std::string("ASTC ") + what + ": " + astcenc_get_error_string(e));
  }
}

std::unique_ptr<astcenc_context, AstcContextFree> AstcContext() {
  astcenc_config config;
  CheckAstc(astcenc_config_init(ASTCENC_PRF_HDR_RGB_LDR_A, 4, 4, 1, kAstcQuality, 0, &config),
            "config");
  astcenc_context* ctx = nullptr;
  CheckAstc(astcenc_context_alloc(&config, 1, &ctx), "context");
  return std::unique_ptr<astcenc_context, AstcContextFree>(ctx);
}

// One face (size x size RGB, clamped to [0, 65504]) as ASTC 4x4 blocks; `decoded` receives what
// astcenc's decompressor returns for them.
std::string EncodeAstcFace(astcenc_context* ctx, const float* rgb, int size, float* decoded) {
  const std::size_t n = static_cast<std::size_t>(size) * size;
  std::vector<float> rgba(n * 4);
  for (std::size_t t = 0; t < n; ++t) {
    for (int c = 0; c < 3; ++c) {
      const float v = rgb[3 * t + c];
      rgba[4 * t + c] = v > 0 ? std::min(v, kHalfMax) : 0.0f;
    }
    rgba[4 * t + 3] = 1.0f;
  }
  void* slices[1] = {rgba.data()};
  astcenc_image image{static_cast<unsigned>(size), static_cast<unsigned>(size), 1, ASTCENC_TYPE_F32,
                      slices};
  const astcenc_swizzle swizzle{ASTCENC_SWZ_R, ASTCENC_SWZ_G, ASTCENC_SWZ_B, ASTCENC_SWZ_A};
  const std::size_t blocks = static_cast<std::size_t>((size + 3) / 4) * ((size + 3) / 4);
  std::string out(blocks * 16, '\0');
  CheckAstc(astcenc_compress_image(ctx, &image, &swizzle,
                                   reinterpret_cast<std::uint8_t*>(out.data()), out.size(), 0),
            "compress");
  CheckAstc(astcenc_compress_reset(ctx), "reset");
  std::vector<float> back(n * 4);
  void* back_slices[1] = {back.data()};
  astcenc_image back_image{static_cast<unsigned>(size), static_cast<unsigned>(size), 1,
                           ASTCENC_TYPE_F32, back_slices};
  CheckAstc(astcenc_decompress_image(ctx, reinterpret_cast<const std::uint8_t*>(out.data()),
                                     out.size(), &back_image, &swizzle, 0),
            "decompress");
  CheckAstc(astcenc_decompress_reset(ctx), "reset");
  for (std::size_t t = 0; t < n; ++t)
    for (int c = 0; c < 3; ++c) decoded[3 * t + c] = back[4 * t + c];
  return out;
}

}  // namespace

EncodedMip EncodeMip(const CubeMap& cube, Ktx2Format format) {
  EncodedMip m;
  if (format != Ktx2Format::kRgba32f) m.decoded = CubeMap(cube.size);
  const std::size_t face_texels = static_cast<std::size_t>(cube.size) * cube.size;
  std::unique_ptr<astcenc_context, AstcContextFree> astc;
  if (format == Ktx2Format::kAstc4x4Hdr) astc = AstcContext();
  for (int f = 0; f < kFaceCount; ++f) {
    const float* src = &cube.texels[f * face_texels * 3];
    float* dec = m.decoded.texels.empty() ? nullptr : &m.decoded.texels[f * face_texels * 3];
    std::string bytes;
    switch (format) {
      case Ktx2Format::kRgba16f:
        bytes.reserve(face_texels * 8);
        for (std::size_t k = 0; k < face_texels * 3; ++k) {
          const std::uint16_t h = ToHalfClamped(src[k], m.half_clamped);
          Imath::half v;
          v.setBits(h);
          dec[k] = static_cast<float>(v);
          Put16(bytes, h);
          if (k % 3 == 2) Put16(bytes, kHalfOne);
        }
        break;
      case Ktx2Format::kRgba32f:
        bytes.reserve(face_texels * 16);
        for (std::size_t k = 0; k < face_texels * 3; ++k) {
          Put32(bytes, src[k]);
          if (k % 3 == 2) Put32(bytes, 1.0f);
        }
        break;
      case Ktx2Format::kBc6h:
        for (std::size_t k = 0; k < face_texels * 3; ++k) m.half_clamped += src[k] > kHalfMax;
        bytes.resize(bc6h::FaceBytes(cube.size));
        bc6h::EncodeImage(src, cube.size, reinterpret_cast<std::uint8_t*>(bytes.data()));
        bc6h::DecodeImage(reinterpret_cast<const std::uint8_t*>(bytes.data()), cube.size, dec);
        break;
      case Ktx2Format::kAstc4x4Hdr:
        for (std::size_t k = 0; k < face_texels * 3; ++k) m.half_clamped += src[k] > kHalfMax;
        bytes = EncodeAstcFace(astc.get(), src, cube.size, dec);
        break;
    }
    m.faces.push_back(std::move(bytes));
  }
  return m;
}

EncodedCube EncodeCubeFile(const std::string& path, std::span<const CubeMap> mips,
                           Ktx2Format format, const char* container) {
  CheckMipChain(path, mips, container);
  EncodedCube e;
  e.format = format;
  e.size = mips[0].size;
  EncodingErrorSum sum;
  for (const CubeMap& cube : mips) {
    EncodedMip m = EncodeMip(cube, format);
    // rgba32f stores the floats themselves: the decode is the mip (error 0).
    const CubeMap& decoded = format == Ktx2Format::kRgba32f ? cube : m.decoded;
    e.stats.half_clamped += m.half_clamped;
    e.stats.mip_errors.push_back(MeasureCubeEncodingError(cube, decoded));
    sum.AddCube(cube, decoded);
    e.mips.push_back(std::move(m.faces));
  }
  e.stats.error = sum.Result();
  return e;
}

}  // namespace probebake::engine
