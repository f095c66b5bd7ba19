// The error a texel encoding or a layout adds to a float output (README, "Containers"): every
// container that stores something other than the baked float values (half clamping aside) reports
// it in the manifest, measured by decoding what it wrote and comparing with the float level.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>

#include "engine/cubemap/cubemap.h"

namespace probebake::engine {

struct EncodingError {
  // sqrt(sum w |d - r|^2 / sum w |r|^2) over the three channels of every texel, w the texel's
  // weight (its solid angle for cubes): the relative RMS of the output as the engine reads it.
  double rel_rms = 0;
  // max over texels of |d - r| / |r| (Euclidean RGB norms), over the texels whose |r| is at least
  // kRelativeFloor times the largest |r| of their part (one mip, one face image): darker texels
  // carry no relative meaning (their absolute error is inside max_abs).
  double max_rel = 0;
  // max over texels and channels of |d - r|.
  double max_abs = 0;
  std::int64_t texels = 0;
};

inline constexpr double kRelativeFloor = 1e-3;

// `reference` and `decoded` hold RGB triples of the same texels; `weights` one weight per texel,
// or empty for equal weights. A reference of zero energy gives rel_rms 0 when decoded is zero too,
// else +inf (stored as a large finite number in JSON).
EncodingError MeasureEncodingError(std::span<const float> reference, std::span<const float> decoded,
                                   std::span<const double> weights);

// The same for two cubes of one face size, weighted by the exact texel solid angles.
EncodingError MeasureCubeEncodingError(const CubeMap& reference, const CubeMap& decoded);

// Accumulates several parts (mips, face images) into one figure for a whole file: sums the
// weighted squares and takes the maxima of the parts.
class EncodingErrorSum {
 public:
  void Add(std::span<const float> reference, std::span<const float> decoded,
           std::span<const double> weights);
  void AddCube(const CubeMap& reference, const CubeMap& decoded);
  EncodingError Result() const;

 private:
  double err2_ = 0;
  double ref2_ = 0;
  double max_rel_ = 0;
  double max_abs_ = 0;
  std::int64_t texels_ = 0;
};

// {"rel_rms", "max_rel", "max_abs", "texels"} for the manifest.
nlohmann::json EncodingErrorJson(const EncodingError& e);

}  // namespace probebake::engine
