// BC6H, unsigned (DXGI_FORMAT_BC6H_UF16 / VK_FORMAT_BC6H_UFLOAT_BLOCK): a 4x4 block of RGB half
// values in 16 bytes (docs/containers.md, "BC6H"). Probe radiance is >= 0 after sanitising, so
// the unsigned variant spends no bit on a sign and keeps one more bit of endpoint precision than
// SF16 in every mode.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "engine/cubemap/cubemap.h"

namespace probebake::engine::bc6h {

using Block = std::array<std::uint8_t, 16>;

// Encodes 16 texels (RGB triples, row-major within the block, 48 floats; negative, NaN and values
// above 65504 are clamped to [0, 65504] first) into one block: every one-region mode and every
// two-region mode with each of the 32 partitions is fitted (principal axis, then least squares on
// the chosen indices, quantised to the mode's endpoint precision) and the block whose decoded
// values are nearest in the half-bit domain is kept.
Block EncodeBlock(std::span<const float, 48> rgb);

// EncodeBlock's fit in one one-region mode only, `mode` 11 to 14 as the D3D specification numbers
// them (clamped to that range): what the tests bound by the mode's own precision.
Block EncodeBlockInOneRegionMode(std::span<const float, 48> rgb, int mode);

// Decodes one block into 16 RGB triples (the values a conforming decoder returns; reserved
// modes decode to 0). `half_bits`, when given, receives the 48 half bit patterns.
void DecodeBlock(const Block& block, std::span<float, 48> rgb, std::uint16_t* half_bits = nullptr);

// A whole face image (size x size RGB texels, row-major from the top row) as blocks in row-major
// block order, ceil(size / 4)^2 of them; texels past the edge of a face smaller than 4 repeat the
// edge texel (the decoder ignores them).
void EncodeImage(const float* rgb, int size, std::uint8_t* out);

// Decodes EncodeImage's blocks back to size x size RGB texels.
void DecodeImage(const std::uint8_t* blocks, int size, float* rgb);

// The bytes of one face of face size `size`: 16 per 4x4 block.
inline std::size_t FaceBytes(int size) {
  const std::size_t b = static_cast<std::size_t>((size + 3) / 4);
  return b * b * 16;
}

// Encodes every face of `cube` and decodes the result into `decoded` (same size): the values a
// reader sees, for the encoding error. `out` receives the six faces' blocks, face by face.
void EncodeCube(const CubeMap& cube, std::uint8_t* out, CubeMap& decoded);

}  // namespace probebake::engine::bc6h
