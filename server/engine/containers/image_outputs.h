// Image outputs (README, "Images"): every specular level and the irradiance map as 8-bit or
// shared-exponent images, an encoding times a layout (outputs_job.h):
//   encodings  rgbm  8-bit RGBA PNG, decoded = (rgb / 255) * (a / 255) * range (three.js
//                    RGBMLoader, linear); range = outputs.rgbm_range
//              rgbd  8-bit RGBA PNG, decoded = (rgb / 255)^2.2 / (d / 255) (Babylon.js RGBD,
//                    EncodeRgbd: the glTF container's encoder); range 255
//              rgbe  Radiance .hdr: RGBE, decoded = (m + 0.5) / 256 * 2^(e - 128), scanlines
//                    run-length encoded as the format defines for widths 8..32767
//              exr   OpenEXR float32 RGB (ZIP): the layout alone, no quantisation
//   layouts    cube        six face images per output (_px _nx _py _ny _pz _nz), the faces of
//                          the cube containers (their orientation preset applies)
//              equirect    one 4S x 2S lat-long image in CONVENTIONS' mapping
//              octahedral  one 2S x 2S octahedral image, pole +Y (docs/layouts.md)
// Each image set carries its measured error: decoded values against the float values written
// (quantisation), and for the 2-D layouts the float image read back at every cube texel
// (layout) and the decoded image read back the same way (error: what an engine gets).
#pragma once

#include <array>
#include <cstdint>
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "engine/base/output_files.h"
#include "engine/cubemap/cubemap.h"
#include "engine/job/outputs_job.h"

namespace probebake::engine {

// --- encodings (one texel) ---

// RGBM with range R: a = ceil(255 max(rgb) / R) / 255 (at least 1/255), rgb' = rgb / (a R),
// each rounded to 8 bits. A value whose largest channel exceeds R clamps (counted).
std::array<std::uint8_t, 4> EncodeRgbm(const float* rgb, double range, std::int64_t& clamped);
std::array<float, 3> DecodeRgbm(const std::uint8_t* rgba, double range);

// RGBD encoding of one linear RGB value (EXT_lights_image_based, "RGBD", as Babylon.js packs it;
// the glTF container's faces and the rgbd images): returns 8-bit R, G, B, D; values whose largest
// channel exceeds 255 clamp (counted in `clamped`).
std::array<std::uint8_t, 4> EncodeRgbd(const float* rgb, std::int64_t& clamped);

// Its decoding: (rgb / 255)^2.2 / (d / 255).
std::array<float, 3> DecodeRgbd(const std::uint8_t* rgbd);

// Radiance RGBE (Ward, Graphics Gems II; Radiance color.c setcolr / colr_color): with
// max(rgb) = f 2^e, f in [0.5, 1): m = floor(256 c / 2^e) and e + 128; all zero below 1e-32.
// Values whose exponent would exceed 127 clamp to the largest code (counted).
std::array<std::uint8_t, 4> EncodeRgbe(const float* rgb, std::int64_t& clamped);
std::array<float, 3> DecodeRgbe(const std::uint8_t* rgbe);

// A Radiance .hdr file ("#?RADIANCE", FORMAT=32-bit_rle_rgbe, "-Y H +X W") of `rgbe` (4 bytes a
// pixel, rows from the top); scanlines of width 8..32767 run-length encoded per component
// (runs of 4 or more as 128 + n, value; other bytes as n, bytes), other widths flat.
std::string EncodeHdr(int width, int height, std::span<const std::uint8_t> rgbe);

// An 8-bit RGBA PNG (the alpha channel is data, never premultiplied); throws on encoder errors.
std::string EncodePngRgba8(const std::string& name, int width, int height,
                           std::span<const std::uint8_t> rgba);

// --- layouts ---

// A float RGB image, rows from the top.
struct FloatImage {
  int width = 0;
  int height = 0;
  std::vector<float> rgb;
  const float* Pixel(int x, int y) const {
    return &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
  }
  float* Pixel(int x, int y) { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
};

// Unit direction of the centre of pixel (x, y) of a 2-D layout of w x h.
glm::dvec3 LayoutPixelDirection(ImageLayout layout, double x, double y, int w, int h);

// Image coordinates (continuous, pixel centres at k + 0.5) of a direction in a 2-D layout.
std::array<double, 2> LayoutImageCoords(ImageLayout layout, const glm::dvec3& d, int w, int h);

// The solid angle of pixel (x, y): exact for equirect ((2 pi / w)(cos theta0 - cos theta1)),
// the Jacobian at the pixel centre times its area for octahedral (d omega = du dv / |p|^3,
// p the point of the octahedron |x| + |y| + |z| = 1; docs/layouts.md).
double LayoutPixelSolidAngle(ImageLayout layout, int x, int y, int w, int h);

// The 2-D image size of a cube of face size s: equirect 4s x 2s, octahedral 2s x 2s.
std::array<int, 2> LayoutSize(ImageLayout layout, int face_size);

// The 2-D image of `cube`: each pixel is the cube sampled at its centre's direction with
// SampleCubeSeamless (the bilinear lookup an engine's seamless cube sampler makes).
FloatImage CubeToLayout(const CubeMap& cube, ImageLayout layout);

// Bilinear lookup of a 2-D layout image at a direction, continuing the image across its borders
// as the sphere does: equirect wraps in x and crosses a pole to the opposite meridian (row -1 is
// row 0 shifted by w/2); octahedral crosses its border the way the fold joins it (pixel (-1, y)
// is (0, h-1-y), pixel (x, -1) is (w-1-x, 0)).
std::array<double, 3> SampleLayout(const FloatImage& image, ImageLayout layout,
                                   const glm::dvec3& d);

// The cube read back from a 2-D layout image at every texel centre of face size s.
CubeMap LayoutToCube(const FloatImage& image, ImageLayout layout, int size);

// --- the outputs ---

// One cube to write as images: `stem` names its files ("specular_0", "irradiance"); `level` is
// the specular level (-1 for irradiance). `canonical` feeds the 2-D layouts, `oriented` (the cube
// after the orientation preset) the cube layout.
struct ImageSource {
  std::string stem;
  int level = -1;
  const CubeMap* canonical = nullptr;
  const CubeMap* oriented = nullptr;
};

// Writes every (encoding, layout) pair of `o` for every source; appends the file names to
// `files` and returns the manifest's "images" object.
nlohmann::json WriteImageOutputs(OutputFiles& out, const OutputsJob& o,
                                 std::span<const ImageSource> sources,
                                 std::vector<std::string>& files);

}  // namespace probebake::engine
