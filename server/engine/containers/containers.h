// Container files engines load, written beside the canonical EXR files when the job's `outputs`
// section asks for them (README, "Containers"; outputs_job.h for the options):
//   KTX 2.0 (ktx2.cpp), DDS with the DX10 header (dds.cpp), the OpenEXR cube environment map with
//   mip levels (exr_envmap.cpp), glTF 2.0 with EXT_lights_image_based (gltf.cpp) and sh.json.
// Every container holds the same cubes in the orientation of CONVENTIONS.md, "Cube maps" (the
// GL / D3D / KTX / Vulkan convention), except the OpenEXR and glTF files, which convert to the
// orientation their own specifications define.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/containers/encoding_error.h"
#include "engine/containers/image_outputs.h"
#include "engine/cubemap/cubemap.h"
#include "engine/job/outputs_job.h"
#include "engine/math/sh.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

// The cache-key lines of the outputs section ("" when absent): which files a bake writes is part
// of what the cache stores, so every field is keyed.
std::string OutputsKeyText(const std::optional<OutputsJob>& outputs);

// Writes every container `result.job.outputs` asks for into `dir` and returns the manifest's
// "containers" object: per container the files written and, per file, its mips (which level
// each holds, at which size, resampled or not), the count of values clamped to 65504 for
// half texels and, for KTX2 and DDS, each file's bytes and encoding error (per file and per mip). Throws EngineError(kInvalidSpec) for a chain that cannot be built (named field),
// EngineError(kIo) on a write failure.
nlohmann::json WriteContainers(const BakeResult& result, OutputFiles& out);

// --- building blocks (also used by the tests) ---

// One mip of a chain and where it came from.
struct ChainMip {
  int level = 0;           // the specular level it holds
  int size = 0;            // its face size
  int source_size = 0;     // the level's own face size
  bool resampled = false;  // size != source_size
};

// A cube at another face size: the solid-angle reduction (ReduceTo) when `size` divides the
// source size, else each output texel takes the source texel that contains its centre direction
// (an integer upsampling replicates texels exactly).
CubeMap ResampleCube(const CubeMap& src, int size);

// The mip chain of `levels` (level 0 the largest): mip i has face size max(1, S0 >> i). Throws
// EngineError(kInvalidSpec) naming `field` when there are more levels than mips of S0.
std::vector<CubeMap> BuildMipChain(std::span<const CubeMap* const> levels, const std::string& field,
                                   std::vector<ChainMip>* info);

// Float -> half with the kHalfMax clamp; `clamped` counts the values that were clamped.
std::uint16_t ToHalfClamped(float v, std::int64_t& clamped);

// Throws EngineError(kInvalidSpec) unless `mips` is a non-empty halving chain of face sizes
// (mip i of face max(1, S0 >> i)), naming `path` and the `container` ("KTX2", "DDS").
void CheckMipChain(const std::string& path, std::span<const CubeMap> mips, const char* container);

// One mip in a texel format: its six faces' bytes (+X ... -Z; each face row-major from its top
// row, or its 4x4 blocks in row-major block order) and the cube a reader decodes from them
// (left empty for rgba32f, whose decode is the mip itself).
struct EncodedMip {
  std::vector<std::string> faces;
  CubeMap decoded;
  std::int64_t half_clamped = 0;  // values clamped to 65504 (every format but rgba32f)
};
EncodedMip EncodeMip(const CubeMap& cube, Ktx2Format format);

// What a cube file writer reports: the half clamp count, the encoding error of the decoded
// texels against the float mips (per mip and for the file) and the file's size.
struct CubeFileStats {
  std::int64_t half_clamped = 0;
  std::vector<EncodingError> mip_errors;
  EncodingError error;
  std::uint64_t bytes = 0;
};

// One cube file's mips in one texel format, what the KTX2 and DDS writers write: per mip its six
// faces' bytes, and its half clamp count and encoding errors (`stats.bytes` is the writer's).
struct EncodedCube {
  Ktx2Format format = Ktx2Format::kRgba16f;
  int size = 0;                                // mip 0's face size
  std::vector<std::vector<std::string>> mips;  // [mip][face], mip 0 the largest
  CubeFileStats stats;
};

// Encodes a halving chain (checked as CheckMipChain does, naming `path` and `container`) mip by
// mip; each mip's error is measured as soon as it is encoded and its decoded copy dropped, so
// only the encoded bytes are held.
EncodedCube EncodeCubeFile(const std::string& path, std::span<const CubeMap> mips,
                           Ktx2Format format, const char* container);

// KTX 2.0 cube (faceCount 6, levelCount = the mips, mip 0 the largest) in the cube's format
// (RGBA, alpha 1, for the uncompressed formats), each level zstd-compressed on its own with
// `supercompression` kZstd (docs/containers.md). Returns the cube's stats with the file's bytes.
CubeFileStats WriteKtx2Cube(OutputFiles& out, const std::string& name, const EncodedCube& cube,
                            Ktx2Supercompression supercompression = Ktx2Supercompression::kNone);

// DDS cube (DX10 header, DXGI_FORMAT_R16G16B16A16_FLOAT, R32G32B32A32_FLOAT or BC6H_UF16, all
// six faces, mip 0 the largest). Returns the cube's stats with the file's bytes.
CubeFileStats WriteDdsCube(OutputFiles& out, const std::string& name, const EncodedCube& cube);

// What the KTX2 and DDS files call a texel format (docs/containers.md): its Vulkan and DXGI ids
// and names (DXGI 0 and "" for ASTC, which DDS does not hold) and the bytes of one texel block
// (one texel for the uncompressed formats, 4x4 texels for the block formats).
struct TexelFormatInfo {
  std::uint32_t vk_format;
  const char* vk_name;
  std::uint32_t dxgi_format;
  const char* dxgi_name;
  std::uint32_t block_bytes;
};
inline constexpr TexelFormatInfo kTexelFormats[] = {
    {97, "VK_FORMAT_R16G16B16A16_SFLOAT", 10, "DXGI_FORMAT_R16G16B16A16_FLOAT", 8},   // kRgba16f
    {109, "VK_FORMAT_R32G32B32A32_SFLOAT", 2, "DXGI_FORMAT_R32G32B32A32_FLOAT", 16},  // kRgba32f
    {143, "VK_FORMAT_BC6H_UFLOAT_BLOCK", 95, "DXGI_FORMAT_BC6H_UF16", 16},            // kBc6h
    {1000066000, "VK_FORMAT_ASTC_4x4_SFLOAT_BLOCK_EXT", 0, "", 16},                   // kAstc4x4Hdr
};
constexpr const TexelFormatInfo& FormatInfo(Ktx2Format format) {
  return kTexelFormats[static_cast<int>(format)];
}

// OpenEXR cube environment map (envmap = cube), tiled. With `full_chain`, mipmapped
// (MIPMAP_LEVELS, ROUND_DOWN): mips.size() baked levels, then the rest of the chain OpenEXR needs
// by solid-angle reduction of the last mip, and below face size 1 (1 x 3, 1 x 1) box averages of
// rows. Needs a power-of-two mips[0] size for a chain. Returns the half clamp count.
std::int64_t WriteExrEnvmapCube(OutputFiles& out, const std::string& name,
                                std::span<const CubeMap> mips, PixelType pixel);

// The texel of our cube that OpenEXR's cube-face pixel (px, py) of `face` shows, for face size s
// (the conversion WriteExrEnvmapCube applies).
TexelAddress ExrFaceTexelToCubeTexel(int face, int px, int py, int s);

// The glTF EXT_lights_image_based irradiance coefficients (9 RGB triples) from our radiance
// coefficients (order >= 3; higher bands are dropped): see gltf.cpp for the conversion.
std::array<std::array<double, 3>, 9> GltfIrradianceCoefficients(const ShCoefficients& radiance);

// EncodeRgbd, the RGBD encoder of the glTF faces and the rgbd images: image_outputs.h.

// Writes `base`.gltf and the RGBD PNG faces `base`_m<mip>_f<face>.png; returns the manifest
// object (file, images, mips).
nlohmann::json WriteGltfIbl(OutputFiles& out, const std::string& base,
                            std::span<const CubeMap> mips, std::span<const ChainMip> info,
                            const ShCoefficients& radiance);

// sh.json: order, basis, radiance and irradiance (E / pi) forms.
void WriteShJson(OutputFiles& out, const std::string& name, const ShCoefficients& radiance);

}  // namespace probebake::engine
