// The `outputs` section of a job: container files written beside the canonical EXR files
// (README, "Containers"). Every container is optional and written only when asked for; each one
// re-packs outputs the bake computed anyway (specular levels, irradiance, SH), so asking for one
// never changes what is baked, only which files are written.
#pragma once

#include <string_view>
#include <vector>

namespace probebake::engine {

enum class Container {
  kKtx2,  // KTX 2.0 cube with the specular levels as mips; irradiance as its own KTX2 file
  kDds,   // DDS with the DX10 header, cube, RGBA16F (or RGBA32F, BC6H), the specular levels as mips
  kExrMip,  // OpenEXR cube environment map (envmap attribute, OpenEXR face orientation), mipmapped
  kGltf,    // glTF 2.0 with EXT_lights_image_based (SH order 3 + RGBD PNG specular faces)
  kShJson,  // sh.json: radiance and irradiance forms of the SH coefficients
};

// How specular levels whose face sizes do not halve are put into one mip chain.
//   kResample: one file per container; mip i has face size max(1, S0 >> i) (S0 = level 0's size)
//              and holds level i, reduced with solid-angle weights when mip i's size divides the
//              level's size, else sampled at the texel centres (nearest texel). The manifest
//              marks every resampled mip.
//   kPerLevel: KTX2, DDS and EXR write one single-mip cube file per level, each at its own size.
//              glTF always uses the resampled chain (the extension requires a halving chain).
enum class MipChain { kResample, kPerLevel };

// Texel format of the KTX2 and DDS files. rgba16f: VK_FORMAT_R16G16B16A16_SFLOAT /
// DXGI_FORMAT_R16G16B16A16_FLOAT (values above 65504 clamp and are counted); rgba32f:
// VK_FORMAT_R32G32B32A32_SFLOAT / DXGI_FORMAT_R32G32B32A32_FLOAT; bc6h: VK_FORMAT_BC6H_UFLOAT_BLOCK
// / DXGI_FORMAT_BC6H_UF16 (our encoder, containers/bc6h.h); astc_4x4_hdr (KTX2 only):
// VK_FORMAT_ASTC_4x4_SFLOAT_BLOCK_EXT, encoded by libastcenc with the HDR profile
// (docs/containers.md).
enum class Ktx2Format { kRgba16f, kRgba32f, kBc6h, kAstc4x4Hdr };

// Supercompression of the KTX2 files' levels: none or Zstandard (KTX 2.0 scheme 2), every level
// compressed on its own.
enum class Ktx2Supercompression { kNone, kZstd };

// 8-bit and shared-exponent encodings of the image outputs (image_outputs.h, README "Images").
//   kRgbm: 8-bit RGBA PNG, value = rgb * a * range (three.js RGBMLoader's decoding, linear).
//   kRgbd: 8-bit RGBA PNG, value = rgb^2.2 / d (Babylon.js RGBD, the glTF container's encoder).
//   kRgbe: Radiance .hdr, RGBE with a shared exponent, run-length encoded scanlines.
//   kExr:  OpenEXR, float32 RGB: the layout without any quantisation.
enum class ImageEncoding { kRgbm, kRgbd, kRgbe, kExr };

// How a cube becomes images: six face images (kCube), one lat-long image of width 2H, H = 2S
// (kEquirect, CONVENTIONS' mapping), or one octahedral square of side 2S (kOctahedral, pole +Y;
// docs/layouts.md).
enum class ImageLayout { kCube, kEquirect, kOctahedral };

// The frame the cube containers are written for (docs/orientation.md): the canonical cube of
// CONVENTIONS.md, or the cube an engine's sampler reads as the same environment.
enum class Orientation { kCanonical, kFilament, kGodot, kThreejs, kUnity, kUnreal };

// A mirror of the written cubes about the plane normal to one axis of the file's frame, applied
// after the orientation preset.
enum class MirrorAxis { kNone, kX, kY, kZ };

// three.js RGBMLoader's default maxRange (the value its decoder multiplies by).
inline constexpr double kDefaultRgbmRange = 7.0;

struct OutputsJob {
  std::vector<Container> containers;  // distinct, sorted by enumerator (the canonical order)
  Ktx2Format ktx2_format = Ktx2Format::kRgba16f;
  Ktx2Format dds_format = Ktx2Format::kRgba16f;
  Ktx2Supercompression ktx2_supercompression = Ktx2Supercompression::kNone;
  MipChain mip_chain = MipChain::kResample;
  std::vector<ImageEncoding> image_encodings;  // distinct, sorted by enumerator
  std::vector<ImageLayout> image_layouts;      // distinct, sorted; {kCube} when encodings are given
  double rgbm_range = kDefaultRgbmRange;
  Orientation orientation = Orientation::kCanonical;
  MirrorAxis mirror = MirrorAxis::kNone;

  bool Has(Container c) const {
    for (Container x : containers)
      if (x == c) return true;
    return false;
  }
};

std::string_view ContainerName(Container c);
std::string_view MipChainName(MipChain m);
std::string_view Ktx2FormatName(Ktx2Format f);
std::string_view Ktx2SupercompressionName(Ktx2Supercompression s);
std::string_view ImageEncodingName(ImageEncoding e);
std::string_view ImageLayoutName(ImageLayout l);
std::string_view OrientationName(Orientation o);
std::string_view MirrorAxisName(MirrorAxis m);

}  // namespace probebake::engine
