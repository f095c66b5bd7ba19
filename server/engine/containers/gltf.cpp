// glTF 2.0 with EXT_lights_image_based (KhronosGroup/glTF, extensions/2.0/Vendor/
// EXT_lights_image_based): one light at the root, referenced by the only scene, with
//   - specularImages: an N x 6 array of image indices, mip 0 first, faces +X, -X, +Y, -Y, +Z, -Z;
//     mips halve (the extension requires a power-of-two, halving chain: the resampled chain of
//     outputs_job.h); specularImageSize = mip 0's face size. Each face is a 4-channel PNG, which
//     the extension defines as RGBD (below), and "each saved image must be flipped about its
//     vertical axis" to match glTF's texture space: pixel (x, y) of the PNG is texel (S-1-x, y)
//     of the canonical face.
//   - irradianceCoefficients: 9 RGB triples for l <= 2 in the order 00, 1-1, 10, 11, 2-2, 2-1,
//     20, 21, 22 (ours). The extension cites Ramamoorthi & Hanrahan's irradiance form and its
//     reference runtime (Babylon.js: SphericalHarmonics.FromArray, then
//     convertIrradianceToLambertianRadiance = scale by 1 / pi) reads them as irradiance
//     E_lm = A_l L_lm (A_0 = pi, A_1 = 2 pi / 3, A_2 = pi / 4) in a basis WITH the Condon-Shortley
//     phase: its Y1-1, Y11, Y2-1, Y21 are the negatives of ours. So
//       c_gltf(l, m) = (-1)^[m odd] * A_l * L_lm = (-1)^[m odd] * pi * (our E/pi form).
//     Directions are glTF's world frame (right-handed, +Y up), which is ours: no rotation.
#include <cmath>
#include <fstream>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/containers/containers.h"
#include "engine/containers/image_outputs.h"
#include "engine/result/bake_result.h"

namespace probebake::engine {

std::array<std::array<double, 3>, 9> GltfIrradianceCoefficients(const ShCoefficients& radiance) {
  if (radiance.order < 3) {
    throw EngineError(
        ErrorCode::kInvalidSpec,
        "outputs.containers: \"gltf\" needs sh.order >= 3, got " + std::to_string(radiance.order));
  }
  std::array<std::array<double, 3>, 9> out{};
  for (int l = 0; l <= 2; ++l) {
    for (int m = -l; m <= l; ++m) {
      const int k = l * (l + 1) + m;
      const double sign = (m % 2 != 0) ? -1.0 : 1.0;
      const double a = CosineLobeBandFactor(l);
      for (int c = 0; c < 3; ++c) out[k][c] = sign * a * radiance.c[k][c];
    }
  }
  return out;
}

namespace {

void WriteRgbdPng(OutputFiles& files, const std::string& name, const CubeMap& cube, int face,
                  std::int64_t& clamped) {
  const int s = cube.size;
  std::vector<std::uint8_t> px(static_cast<std::size_t>(s) * s * 4);
  for (int y = 0; y < s; ++y) {
    for (int x = 0; x < s; ++x) {
      const auto e = EncodeRgbd(cube.Texel(face, s - 1 - x, y), clamped);
      std::copy(e.begin(), e.end(), px.begin() + (static_cast<std::ptrdiff_t>(y) * s + x) * 4);
    }
  }
  files.Add(name, EncodePngRgba8(name, s, s, px));
}

}  // namespace

nlohmann::json WriteGltfIbl(OutputFiles& out, const std::string& base,
                            std::span<const CubeMap> mips, std::span<const ChainMip> info,
                            const ShCoefficients& radiance) {
  const auto coeffs = GltfIrradianceCoefficients(radiance);
  nlohmann::json images = nlohmann::json::array();
  nlohmann::json names = nlohmann::json::array();
  nlohmann::json specular = nlohmann::json::array();
  std::int64_t clamped = 0;
  for (std::size_t m = 0; m < mips.size(); ++m) {
    nlohmann::json faces = nlohmann::json::array();
    for (int f = 0; f < kFaceCount; ++f) {
      const std::string file = base + "_m" + std::to_string(m) + "_f" + std::to_string(f) + ".png";
      WriteRgbdPng(out, file, mips[m], f, clamped);
      faces.push_back(images.size());
      images.push_back({{"uri", file}, {"mimeType", "image/png"}});
      names.push_back(file);
    }
    specular.push_back(faces);
  }
  nlohmann::json irr = nlohmann::json::array();
  for (const auto& c : coeffs) irr.push_back({c[0], c[1], c[2]});
  nlohmann::json g;
  g["asset"] = {{"version", "2.0"}, {"generator", std::string("probebake ") + kEngineVersion}};
  g["extensionsUsed"] = {"EXT_lights_image_based"};
  g["extensions"]["EXT_lights_image_based"]["lights"] = {
      {{"name", "probe"},
       {"intensity", 1.0},
       {"rotation", {0.0, 0.0, 0.0, 1.0}},
       {"irradianceCoefficients", irr},
       {"specularImageSize", mips.empty() ? 0 : mips[0].size},
       {"specularImages", specular}}};
  g["images"] = images;
  g["scene"] = 0;
  g["scenes"] = {{{"name", "probe"}, {"extensions", {{"EXT_lights_image_based", {{"light", 0}}}}}}};
  const std::string file = base + ".gltf";
  out.Add(file, g.dump(2) + "\n");

  nlohmann::json mi = nlohmann::json::array();
  for (const ChainMip& c : info) {
    mi.push_back({{"level", c.level},
                  {"size", c.size},
                  {"source_size", c.source_size},
                  {"resampled", c.resampled}});
  }
  return {{"file", file},
          {"images", names},
          {"mips", mi},
          {"encoding", "RGBD PNG (Babylon.js range 255, gamma 2.2), faces mirrored left-right"},
          {"irradiance_coefficients",
           "E_lm = A_l L_lm, Condon-Shortley sign on odd m (EXT_lights_image_based / Babylon.js)"},
          {"rgbd_clamped", clamped}};
}

}  // namespace probebake::engine
