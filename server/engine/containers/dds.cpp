// DDS writer (Microsoft "DDS" programming guide: DDS_HEADER, DDS_PIXELFORMAT, DDS_HEADER_DXT10;
// docs/containers.md). The file: "DDS " | DDS_HEADER (124 bytes) | DDS_HEADER_DXT10 (20 bytes) |
// texel data. The pixel format is FourCC "DX10" and the DX10 header names
// DXGI_FORMAT_R16G16B16A16_FLOAT (or R32G32B32A32_FLOAT, BC6H_UF16), a 2D resource with miscFlag
// TEXTURECUBE and arraySize 1 (one cube). For the uncompressed formats dwPitchOrLinearSize is the
// pitch of mip 0 (DDSD_PITCH); for BC6H it is the linear size of mip 0 of one face, the guide's
// max(1, (width + 3) / 4) * 16 bytes per block row times the block rows (DDSD_LINEARSIZE), and
// every mip down to 1x1 is whole 4x4 blocks (a 2x2 or 1x1 mip is one block). A cube's data is
// stored face by face (+X, -X, +Y, -Y, +Z, -Z), each face with its whole mip chain, largest first;
// every mip is row-major from its top row (D3D's cube orientation = CONVENTIONS.md's).
#include <algorithm>

#include "engine/base/errors.h"
#include "engine/containers/byte_writer.h"
#include "engine/containers/containers.h"

namespace probebake::engine {

namespace {

constexpr std::uint32_t kDdsdCaps = 0x1;
constexpr std::uint32_t kDdsdHeight = 0x2;
constexpr std::uint32_t kDdsdWidth = 0x4;
constexpr std::uint32_t kDdsdPitch = 0x8;
constexpr std::uint32_t kDdsdLinearSize = 0x80000;
constexpr std::uint32_t kDdsdPixelFormat = 0x1000;
constexpr std::uint32_t kDdsdMipMapCount = 0x20000;
constexpr std::uint32_t kDdpfFourCc = 0x4;
constexpr std::uint32_t kDdsCapsComplex = 0x8;
constexpr std::uint32_t kDdsCapsTexture = 0x1000;
constexpr std::uint32_t kDdsCapsMipMap = 0x400000;
constexpr std::uint32_t kDdsCaps2Cubemap = 0x200;
constexpr std::uint32_t kDdsCaps2AllFaces = 0xFC00;  // POSITIVEX ... NEGATIVEZ (0x400 .. 0x8000)
constexpr std::uint32_t kD3d10ResourceDimensionTexture2d = 3;
constexpr std::uint32_t kDdsResourceMiscTextureCube = 0x4;

std::uint32_t FourCc(const char (&s)[5]) {
  return static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[0])) |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[3])) << 24;
}

}  // namespace

CubeFileStats WriteDdsCube(OutputFiles& out, const std::string& name, const EncodedCube& cube) {
  const Ktx2Format format = cube.format;
  if (format == Ktx2Format::kAstc4x4Hdr) {
    throw EngineError(ErrorCode::kInternal, name + ": DDS does not hold ASTC");
  }
  const int s0 = cube.size;
  const auto size = static_cast<std::uint32_t>(s0);
  const bool bc6h = format == Ktx2Format::kBc6h;
  std::uint32_t pitch = size * FormatInfo(format).block_bytes;
  if (bc6h) pitch = std::max(1u, (size + 3) / 4) * 16 * std::max(1u, (size + 3) / 4);
  containers_internal::ByteWriter w;
  w.U32(FourCc("DDS "));
  // DDS_HEADER
  w.U32(124);  // dwSize
  w.U32(kDdsdCaps | kDdsdHeight | kDdsdWidth | (bc6h ? kDdsdLinearSize : kDdsdPitch) |
        kDdsdPixelFormat | kDdsdMipMapCount);
  w.U32(size);                                     // dwHeight
  w.U32(size);                                     // dwWidth
  w.U32(pitch);                                    // dwPitchOrLinearSize (mip 0, see above)
  w.U32(0);                                        // dwDepth
  w.U32(static_cast<std::uint32_t>(cube.mips.size()));  // dwMipMapCount
  for (int i = 0; i < 11; ++i) w.U32(0);           // dwReserved1
  // DDS_PIXELFORMAT
  w.U32(32);
  w.U32(kDdpfFourCc);
  w.U32(FourCc("DX10"));
  for (int i = 0; i < 5; ++i) w.U32(0);  // dwRGBBitCount, R/G/B/A masks
  w.U32(kDdsCapsComplex | kDdsCapsTexture |
        (cube.mips.size() > 1 ? kDdsCapsMipMap : 0u));                                 // dwCaps
  w.U32(kDdsCaps2Cubemap | kDdsCaps2AllFaces);                                         // dwCaps2
  w.U32(0);                                                                            // dwCaps3
  w.U32(0);                                                                            // dwCaps4
  w.U32(0);  // dwReserved2
  // DDS_HEADER_DXT10
  w.U32(FormatInfo(format).dxgi_format);
  w.U32(kD3d10ResourceDimensionTexture2d);
  w.U32(kDdsResourceMiscTextureCube);
  w.U32(1);  // arraySize: one cube
  w.U32(0);  // miscFlags2: DDS_ALPHA_MODE_UNKNOWN
  for (int f = 0; f < kFaceCount; ++f)
    for (const std::vector<std::string>& m : cube.mips) w.Bytes(m[f].data(), m[f].size());
  CubeFileStats stats = cube.stats;
  stats.bytes = w.size();
  out.Add(name, w.Take());
  return stats;
}

}  // namespace probebake::engine
