// KTX 2.0 writer (Khronos KTX File Format Specification 2.0, sections 3-4; Khronos Data Format
// Specification 1.3 for the descriptor). Layout of the file written here:
//   identifier (12 bytes) | header (9 x UInt32) | index (dfd, kvd: 4 x UInt32; sgd: 2 x UInt64)
//   | level index (levelCount x {byteOffset, byteLength, uncompressedByteLength}: UInt64, level 0
//   first = the largest mip) | DFD | key/value data | mip data, the SMALLEST mip first (level
//   levelCount-1 ... level 0), each preceded by mipPadding up to a multiple of
//   lcm(texel block size, 4) bytes (8 for RGBA16F, 16 for RGBA32F), as the spec requires without
//   supercompression. A cube level holds its six faces in order +X, -X, +Y, -Y, +Z, -Z, each
//   row-major from its top row (KTX's cube orientation = CONVENTIONS.md's).
#include <numeric>

#include "engine/base/errors.h"
#include "engine/containers/byte_writer.h"
#include "engine/containers/containers.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

namespace {

constexpr std::uint8_t kIdentifier[12] = {0xAB, 0x4B, 0x54, 0x58, 0x20, 0x32,
                                          0x30, 0xBB, 0x0D, 0x0A, 0x1A, 0x0A};
constexpr std::uint32_t kVkR16G16B16A16Sfloat = 97;
constexpr std::uint16_t kHalfOne = 0x3C00;  // 1.0 as IEEE binary16 (the alpha channel)
constexpr std::uint32_t kVkR32G32B32A32Sfloat = 109;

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

std::int64_t WriteKtx2Cube(OutputFiles& out, const std::string& name, std::span<const CubeMap> mips,
                           Ktx2Format format) {
  CheckMipChain(name, mips, "KTX2");
  const int s0 = mips[0].size;
  const bool half = format == Ktx2Format::kRgba16f;
  const std::uint32_t channel_bits = half ? 16 : 32;
  const std::uint32_t texel_bytes = channel_bits / 8 * 4;
  const std::size_t alignment = std::lcm<std::size_t>(texel_bytes, 4);
  const auto level_count = static_cast<std::uint32_t>(mips.size());

  containers_internal::ByteWriter w;
  w.Bytes(kIdentifier, sizeof kIdentifier);
  w.U32(half ? kVkR16G16B16A16Sfloat : kVkR32G32B32A32Sfloat);  // vkFormat
  w.U32(channel_bits / 8);                                      // typeSize
  w.U32(static_cast<std::uint32_t>(s0));                        // pixelWidth
  w.U32(static_cast<std::uint32_t>(s0));                        // pixelHeight
  w.U32(0);                                                     // pixelDepth
  w.U32(0);                                                     // layerCount (not an array)
  w.U32(6);                                                     // faceCount
  w.U32(level_count);                                           // levelCount
  w.U32(0);                                                     // supercompressionScheme none
  const std::size_t index_at = w.size();
  for (int i = 0; i < 4; ++i)
    w.U32(0);  // dfdByteOffset, dfdByteLength, kvdByteOffset, kvdByteLength
  w.U64(0);    // sgdByteOffset
  w.U64(0);    // sgdByteLength
  const std::size_t level_index_at = w.size();
  for (std::uint32_t i = 0; i < level_count; ++i) {
    w.U64(0);
    w.U64(0);
    w.U64(0);
  }
  const std::size_t dfd_at = w.size();
  WriteDfd(w, channel_bits);
  const std::size_t kvd_at = w.size();
  WriteKeyValue(w, "KTXwriter", std::string("probebake ") + kEngineVersion);
  const std::size_t kvd_end = w.size();
  w.PatchU32(index_at + 0, static_cast<std::uint32_t>(dfd_at));
  w.PatchU32(index_at + 4, static_cast<std::uint32_t>(kvd_at - dfd_at));
  w.PatchU32(index_at + 8, static_cast<std::uint32_t>(kvd_at));
  w.PatchU32(index_at + 12, static_cast<std::uint32_t>(kvd_end - kvd_at));

  std::int64_t clamped = 0;
  for (std::size_t l = mips.size(); l-- > 0;) {
    w.PadTo(alignment);  // mipPadding
    const std::size_t at = w.size();
    const CubeMap& cube = mips[l];
    for (std::size_t t = 0; t < cube.TexelCount(); ++t) {
      const float* p = &cube.texels[t * 3];
      if (half) {
        for (int c = 0; c < 3; ++c) w.U16(ToHalfClamped(p[c], clamped));
        w.U16(kHalfOne);
      } else {
        for (int c = 0; c < 3; ++c) w.F32(p[c]);
        w.F32(1.0f);
      }
    }
    const std::uint64_t length = w.size() - at;
    w.PatchU64(level_index_at + 24 * l + 0, at);
    w.PatchU64(level_index_at + 24 * l + 8, length);
    w.PatchU64(level_index_at + 24 * l + 16, length);  // uncompressedByteLength
  }
  out.Add(name, w.str());
  return clamped;
}

}  // namespace probebake::engine
