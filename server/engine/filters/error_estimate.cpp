#include "engine/filters/error_estimate.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace probebake::engine {

std::vector<std::size_t> ErrorSampleTexels(int size, int count) {
  const std::size_t n =
      std::size_t{6} * static_cast<std::size_t>(size) * static_cast<std::size_t>(size);
  std::vector<std::size_t> out;
  std::uint64_t state = 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(size);
  for (int k = 0; k < count && static_cast<std::size_t>(k) < n; ++k) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    out.push_back(static_cast<std::size_t>((state >> 33) % n));
  }
  return out;
}

void ScoreSampledTexels(const CubeMap& out, const std::vector<std::size_t>& texels,
                        const std::vector<std::array<double, 3>>& ref, ErrorEstimate& e) {
  double err2 = 0.0, ref2 = 0.0, worst = 0.0;
  for (std::size_t k = 0; k < texels.size(); ++k) {
    double te = 0.0, tr = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double d = out.texels[texels[k] * 3 + c] - ref[k][c];
      te += d * d;
      tr += ref[k][c] * ref[k][c];
    }
    err2 += te;
    ref2 += tr;
    if (tr > 0.0) worst = std::max(worst, std::sqrt(te / tr));
  }
  e.samples = static_cast<int>(texels.size());
  e.value = ref2 > 0.0 ? std::sqrt(err2 / ref2) : 0.0;
  e.max_texel = worst;
}

}  // namespace probebake::engine
