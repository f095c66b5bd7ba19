#include "engine/containers/encoding_error.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace probebake::engine {

void EncodingErrorSum::Add(std::span<const float> reference, std::span<const float> decoded,
                           std::span<const double> weights) {
  const std::size_t n = std::min(reference.size(), decoded.size()) / 3;
  double max_ref = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const double r0 = reference[3 * t], r1 = reference[3 * t + 1], r2 = reference[3 * t + 2];
    max_ref = std::max(max_ref, std::sqrt(r0 * r0 + r1 * r1 + r2 * r2));
  }
  const double floor = kRelativeFloor * max_ref;
  for (std::size_t t = 0; t < n; ++t) {
    const double w = weights.empty() ? 1.0 : weights[t];
    double e2 = 0, r2 = 0;
    for (int c = 0; c < 3; ++c) {
      const double r = reference[3 * t + c];
      const double d = static_cast<double>(decoded[3 * t + c]) - r;
      e2 += d * d;
      r2 += r * r;
      max_abs_ = std::max(max_abs_, std::abs(d));
    }
    err2_ += w * e2;
    ref2_ += w * r2;
    const double rn = std::sqrt(r2);
    if (rn > 0 && rn >= floor) max_rel_ = std::max(max_rel_, std::sqrt(e2) / rn);
  }
  texels_ += static_cast<std::int64_t>(n);
}

void EncodingErrorSum::AddCube(const CubeMap& reference, const CubeMap& decoded) {
  const std::vector<double> face = FaceSolidAngles(reference.size);
  std::vector<double> w;
  w.reserve(face.size() * kFaceCount);
  for (int f = 0; f < kFaceCount; ++f) w.insert(w.end(), face.begin(), face.end());
  Add(reference.texels, decoded.texels, w);
}

EncodingError EncodingErrorSum::Result() const {
  EncodingError e;
  if (ref2_ > 0) {
    e.rel_rms = std::sqrt(err2_ / ref2_);
  } else {
    e.rel_rms = err2_ > 0 ? std::numeric_limits<double>::infinity() : 0.0;
  }
  e.max_rel = max_rel_;
  e.max_abs = max_abs_;
  e.texels = texels_;
  return e;
}

EncodingError MeasureEncodingError(std::span<const float> reference, std::span<const float> decoded,
                                   std::span<const double> weights) {
  EncodingErrorSum s;
  s.Add(reference, decoded, weights);
  return s.Result();
}

EncodingError MeasureCubeEncodingError(const CubeMap& reference, const CubeMap& decoded) {
  EncodingErrorSum s;
  s.AddCube(reference, decoded);
  return s.Result();
}

nlohmann::json EncodingErrorJson(const EncodingError& e) {
  const auto finite = [](double v) {
    return std::isfinite(v) ? v : std::numeric_limits<double>::max();
  };
  return {{"rel_rms", finite(e.rel_rms)},
          {"max_rel", finite(e.max_rel)},
          {"max_abs", finite(e.max_abs)},
          {"texels", e.texels}};
}

}  // namespace probebake::engine
