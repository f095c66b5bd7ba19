// KTX 2.0 writer (Khronos KTX File Format Specification 2.0, sections 3-4; Khronos Data Format
// Specification 1.3 for the descriptor; docs/containers.md). Layout of the file written here:
//   identifier (12 bytes) | header (9 x UInt32) | index (dfd, kvd: 4 x UInt32; sgd: 2 x UInt64)
//   | level index (levelCount x {byteOffset, byteLength, uncompressedByteLength}: UInt64, level 0
//   first = the largest mip) | DFD | key/value data | mip data, the SMALLEST mip first (level
//   levelCount-1 ... level 0), each preceded by mipPadding up to a multiple of
//   lcm(texel block size, 4) bytes (8 for RGBA16F, 16 for RGBA32F, BC6H and ASTC 4x4) without
//   supercompression, none with it (alignment 1). A cube level holds its six faces in order
//   +X, -X, +Y, -Y, +Z, -Z, each row-major from its top row, or its 4x4 blocks in row-major block
//   order (KTX's cube orientation = CONVENTIONS.md's). With Zstandard supercompression (scheme 2)
//   each level's bytes are one zstd frame of their own, uncompressedByteLength the level's size
//   before compression, and there is no supercompression global data.
#include <zstd.h>

#include <numeric>

#include "engine/base/errors.h"
#include "engine/containers/byte_writer.h"
#include "engine/containers/containers.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

namespace {

constexpr std::uint8_t kIdentifier[12] = {0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32,
                                          0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A};
constexpr std::uint32_t kSupercompressionZstd = 2;
// Zstandard level of the supercompressed files: zstd's default, 3 (docs/containers.md, "Zstandard
// supercompression": levels 9 and 19 saved 1.5 % and 3 % more of an RGBA32F chain for 1.5 and 7
// times the time).
constexpr int kZstdLevel = 3;

// The basic descriptor block of a 4x4 block-compressed format: one 128-bit sample of colour model
// KHR_DF_MODEL_BC6H (131) or KHR_DF_MODEL_ASTC (162), channel 0 (BC6H_COLOR / ASTC_DATA), with
// the FLOAT qualifier (and SIGNED for ASTC's SFLOAT); sampleLower / sampleUpper 0.0f / 1.0f for
// UFLOAT and -1.0f / 1.0f for SFLOAT, as the Data Format spec's float samples take them.
void WriteBlockDfd(containers_internal::ByteWriter& w, Ktx2Format format) {
  const bool astc = format == Ktx2Format::kAstc4x4Hdr;
  const std::uint32_t block_size = 24 + 16;
  w.U32(4 + block_size);                // dfdTotalSize
  w.U32(0);                             // vendorId 0 (Khronos) | descriptorType 0 (basic) << 17
  w.U32(2u | (block_size << 16));       // versionNumber 2 (KDF 1.3) | descriptorBlockSize
  w.U8(astc ? 162 : 131);               // colorModel KHR_DF_MODEL_ASTC / KHR_DF_MODEL_BC6H
  w.U8(1);                              // colorPrimaries KHR_DF_PRIMARIES_BT709
  w.U8(1);                              // transferFunction KHR_DF_TRANSFER_LINEAR
  w.U8(0);                              // flags KHR_DF_FLAG_ALPHA_STRAIGHT
  w.U32(3u | (3u << 8));                // texelBlockDimension0..3 (value - 1): 4x4x1x1
  w.U8(16);                             // bytesPlane0: one 128-bit block
  for (int i = 1; i < 8; ++i) w.U8(0);  // bytesPlane1..7
  const std::uint32_t qualifiers = astc ? (0x80 | 0x40) : 0x80;  // FLOAT (| SIGNED)
  w.U32((127u << 16) | (qualifiers << 24));  // bitOffset 0, bitLength 128 - 1, channel 0
  w.U32(0);                                  // samplePosition0..3
  w.U32(astc ? 0xBF800000u : 0u);            // sampleLower: -1.0f or 0.0f
  w.U32(0x3F800000u);                        // sampleUpper: 1.0f
}

// The basic data format descriptor block of an unpacked RGBA float format: colour model RGBSDA,
// BT.709 primaries, linear transfer, straight alpha, 1x1x1x1 texel blocks, one plane of 4 samples
// R, G, B, A (channel ids 0, 1, 2, 15) with qualifiers FLOAT | SIGNED; sampleLower / sampleUpper
// are -1.0f / 1.0f as IEEE float32 bit patterns (the Data Format spec's convention for float
// samples, also what KTX-Software's dfdutils writes for *_SFLOAT).
void WriteDfd(containers_internal::ByteWriter& w, std::uint32_t channel_bits) {
  const std::uint32_t block_size = 24 + 16 * 4;
  w.U32(4 + block_size);           // dfdTotalSize
  w.U32(0);                        // vendorId 0 (Khronos) | descriptorType 0 (basic) << 17
  w.U32(2u | (block_size << 16));  // versionNumber 2 (KDF 1.3) | descriptorBlockSize
  w.U8(1);                         // colorModel KHR_DF_MODEL_RGBSDA
  w.U8(1);                         // colorPrimaries KHR_DF_PRIMARIES_BT709
  w.U8(1);                         // transferFunction KHR_DF_TRANSFER_LINEAR
  w.U8(0);                         // flags KHR_DF_FLAG_ALPHA_STRAIGHT
  w.U32(0);                        // texelBlockDimension0..3 (value - 1): 1x1x1x1
  w.U8(static_cast<std::uint8_t>(channel_bits / 8 * 4));  // bytesPlane0
  for (int i = 1; i < 8; ++i) w.U8(0);                    // bytesPlane1..7
  const std::uint8_t channels[4] = {0, 1, 2, 15};
  for (int k = 0; k < 4; ++k) {
    const std::uint32_t qualifiers = 0x80 | 0x40;  // KHR_DF_SAMPLE_DATATYPE_FLOAT | _SIGNED
    w.U32((static_cast<std::uint32_t>(k) * channel_bits) | ((channel_bits - 1) << 16) |
          ((qualifiers | channels[k]) << 24));
    w.U32(0);            // samplePosition0..3
    w.U32(0xBF800000u);  // sampleLower: -1.0f
    w.U32(0x3F800000u);  // sampleUpper: 1.0f
  }
}

void WriteKeyValue(containers_internal::ByteWriter& w, const std::string& key,
                   const std::string& value) {
  const std::uint32_t length = static_cast<std::uint32_t>(key.size() + 1 + value.size() + 1);
  w.U32(length);
  w.Bytes(key.data(), key.size());
  w.U8(0);
  w.Bytes(value.data(), value.size());
  w.U8(0);
  w.PadTo(4);  // valuePadding (the buffer starts at a multiple of 4 here)
}

}  // namespace

CubeFileStats WriteKtx2Cube(OutputFiles& out, const std::string& name, const EncodedCube& cube,
                            Ktx2Supercompression supercompression) {
  const Ktx2Format format = cube.format;
  const int s0 = cube.size;
  const bool block = format == Ktx2Format::kBc6h || format == Ktx2Format::kAstc4x4Hdr;
  const bool zstd = supercompression == Ktx2Supercompression::kZstd;
  const std::uint32_t channel_bits = format == Ktx2Format::kRgba16f ? 16 : 32;
  const std::uint32_t texel_bytes = FormatInfo(format).block_bytes;
  const std::size_t alignment = zstd ? 1 : std::lcm<std::size_t>(texel_bytes, 4);
  const auto level_count = static_cast<std::uint32_t>(cube.mips.size());

  containers_internal::ByteWriter w;
  w.Bytes(kIdentifier, sizeof kIdentifier);
  w.U32(FormatInfo(format).vk_format);      // vkFormat
  w.U32(block ? 1 : channel_bits / 8);      // typeSize (1 for block formats)
  w.U32(static_cast<std::uint32_t>(s0));    // pixelWidth
  w.U32(static_cast<std::uint32_t>(s0));    // pixelHeight
  w.U32(0);                                 // pixelDepth
  w.U32(0);                                 // layerCount (not an array)
  w.U32(6);                                 // faceCount
  w.U32(level_count);                       // levelCount
  w.U32(zstd ? kSupercompressionZstd : 0);  // supercompressionScheme
  const std::size_t index_at = w.size();
  for (int i = 0; i < 4; ++i)
    w.U32(0);  // dfdByteOffset, dfdByteLength, kvdByteOffset, kvdByteLength
  w.U64(0);    // sgdByteOffset (no global data for zstd)
  w.U64(0);    // sgdByteLength
  const std::size_t level_index_at = w.size();
  for (std::uint32_t i = 0; i < level_count; ++i) {
    w.U64(0);
    w.U64(0);
    w.U64(0);
  }
  const std::size_t dfd_at = w.size();
  if (block) {
    WriteBlockDfd(w, format);
  } else {
    WriteDfd(w, channel_bits);
  }
  const std::size_t kvd_at = w.size();
  WriteKeyValue(w, "KTXwriter", std::string("probebake ") + kEngineVersion);
  const std::size_t kvd_end = w.size();
  w.PatchU32(index_at + 0, static_cast<std::uint32_t>(dfd_at));
  w.PatchU32(index_at + 4, static_cast<std::uint32_t>(kvd_at - dfd_at));
  w.PatchU32(index_at + 8, static_cast<std::uint32_t>(kvd_at));
  w.PatchU32(index_at + 12, static_cast<std::uint32_t>(kvd_end - kvd_at));

  for (std::size_t l = cube.mips.size(); l-- > 0;) {
    const std::vector<std::string>& faces = cube.mips[l];
    std::size_t level_bytes = 0;
    for (const std::string& face : faces) level_bytes += face.size();
    w.PadTo(alignment);  // mipPadding
    const std::size_t at = w.size();
    if (zstd) {
      // One frame per level: the level's faces in one buffer (one level at a time).
      std::string level;
      level.reserve(level_bytes);
      for (const std::string& face : faces) level += face;
      std::string packed(ZSTD_compressBound(level.size()), '\0');
      const std::size_t n =
          ZSTD_compress(packed.data(), packed.size(), level.data(), level.size(), kZstdLevel);
      if (ZSTD_isError(n)) {
        throw EngineError(ErrorCode::kInternal,
                          name + ": zstd compression failed: " + ZSTD_getErrorName(n));
      }
      w.Bytes(packed.data(), n);
    } else {
      for (const std::string& face : faces) w.Bytes(face.data(), face.size());
    }
    w.PatchU64(level_index_at + 24 * l + 0, at);
    w.PatchU64(level_index_at + 24 * l + 8, w.size() - at);
    w.PatchU64(level_index_at + 24 * l + 16, level_bytes);  // uncompressedByteLength
  }
  CubeFileStats stats = cube.stats;
  stats.bytes = w.size();
  out.Add(name, w.Take());
  return stats;
}

}  // namespace probebake::engine
