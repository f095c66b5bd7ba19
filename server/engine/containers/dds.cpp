// DDS writer (Microsoft "DDS" programming guide: DDS_HEADER, DDS_PIXELFORMAT, DDS_HEADER_DXT10).
// The file: "DDS " | DDS_HEADER (124 bytes) | DDS_HEADER_DXT10 (20 bytes) | texel data. The
// pixel format is FourCC "DX10" and the DX10 header names DXGI_FORMAT_R16G16B16A16_FLOAT (or
// R32G32B32A32_FLOAT), a 2D
// resource with miscFlag TEXTURECUBE and arraySize 1 (one cube). A cube's data is stored face by
// face (+X, -X, +Y, -Y, +Z, -Z), each face with its whole mip chain, largest first; every mip is
// row-major from its top row (D3D's cube orientation = CONVENTIONS.md's).
#include "engine/base/errors.h"
#include "engine/containers/byte_writer.h"
#include "engine/containers/containers.h"

namespace probebake::engine {

namespace {

constexpr std::uint32_t kDdsdCaps = 0x1;
constexpr std::uint32_t kDdsdHeight = 0x2;
constexpr std::uint32_t kDdsdWidth = 0x4;
constexpr std::uint32_t kDdsdPitch = 0x8;
constexpr std::uint32_t kDdsdPixelFormat = 0x1000;
constexpr std::uint32_t kDdsdMipMapCount = 0x20000;
constexpr std::uint32_t kDdpfFourCc = 0x4;
constexpr std::uint32_t kDdsCapsComplex = 0x8;
constexpr std::uint32_t kDdsCapsTexture = 0x1000;
constexpr std::uint32_t kDdsCapsMipMap = 0x400000;
constexpr std::uint32_t kDdsCaps2Cubemap = 0x200;
constexpr std::uint32_t kDdsCaps2AllFaces = 0xFC00;  // POSITIVEX ... NEGATIVEZ (0x400 .. 0x8000)
constexpr std::uint32_t kDxgiR32G32B32A32Float = 2;
constexpr std::uint32_t kDxgiR16G16B16A16Float = 10;
constexpr std::uint32_t kD3d10ResourceDimensionTexture2d = 3;
constexpr std::uint32_t kDdsResourceMiscTextureCube = 0x4;
constexpr std::uint16_t kHalfOne = 0x3C00;

std::uint32_t FourCc(const char (&s)[5]) {
  return static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[0])) |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[3])) << 24;
}

}  // namespace

std::int64_t WriteDdsCube(OutputFiles& out, const std::string& name, std::span<const CubeMap> mips,
                          Ktx2Format format) {
  CheckMipChain(name, mips, "DDS");
  const int s0 = mips[0].size;
  const auto size = static_cast<std::uint32_t>(s0);
  const bool half = format == Ktx2Format::kRgba16f;
  containers_internal::ByteWriter w;
  w.U32(FourCc("DDS "));
  // DDS_HEADER
  w.U32(124);  // dwSize
  w.U32(kDdsdCaps | kDdsdHeight | kDdsdWidth | kDdsdPitch | kDdsdPixelFormat | kDdsdMipMapCount);
  w.U32(size);                                     // dwHeight
  w.U32(size);                                     // dwWidth
  w.U32(size * (half ? 8u : 16u));                 // dwPitchOrLinearSize: bytes per row of mip 0
  w.U32(0);                                        // dwDepth
  w.U32(static_cast<std::uint32_t>(mips.size()));  // dwMipMapCount
  for (int i = 0; i < 11; ++i) w.U32(0);           // dwReserved1
  // DDS_PIXELFORMAT
  w.U32(32);
  w.U32(kDdpfFourCc);
  w.U32(FourCc("DX10"));
  for (int i = 0; i < 5; ++i) w.U32(0);  // dwRGBBitCount, R/G/B/A masks
  w.U32(kDdsCapsComplex | kDdsCapsTexture | (mips.size() > 1 ? kDdsCapsMipMap : 0u));  // dwCaps
  w.U32(kDdsCaps2Cubemap | kDdsCaps2AllFaces);                                         // dwCaps2
  w.U32(0);                                                                            // dwCaps3
  w.U32(0);                                                                            // dwCaps4
  w.U32(0);  // dwReserved2
  // DDS_HEADER_DXT10
  w.U32(half ? kDxgiR16G16B16A16Float : kDxgiR32G32B32A32Float);
  w.U32(kD3d10ResourceDimensionTexture2d);
  w.U32(kDdsResourceMiscTextureCube);
  w.U32(1);  // arraySize: one cube
  w.U32(0);  // miscFlags2: DDS_ALPHA_MODE_UNKNOWN
  std::int64_t clamped = 0;
  for (int f = 0; f < kFaceCount; ++f) {
    for (const CubeMap& cube : mips) {
      for (int j = 0; j < cube.size; ++j) {
        for (int i = 0; i < cube.size; ++i) {
          const float* p = cube.Texel(f, i, j);
          if (half) {
            for (int c = 0; c < 3; ++c) w.U16(ToHalfClamped(p[c], clamped));
            w.U16(kHalfOne);
          } else {
            for (int c = 0; c < 3; ++c) w.F32(p[c]);
            w.F32(1.0f);
          }
        }
      }
    }
  }
  out.Add(name, w.str());
  return clamped;
}

}  // namespace probebake::engine
