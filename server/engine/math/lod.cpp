#include "engine/math/lod.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/math/shininess.h"

namespace probebake::engine {

namespace {

void CheckChain(int top_size, std::size_t levels) {
  if (top_size < 1 || levels < 2 || levels > 31 || (top_size >> (levels - 1)) < 1) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "LOD fit: need at least 2 levels, each half the size of the previous, "
                      "down to no smaller than 1x1");
  }
}

}  // namespace

double PhongLobeInner(double p, double q) {
  return (p + 1.0) * (q + 1.0) / (2.0 * std::numbers::pi * (p + q + 1.0));
}

std::vector<double> PhongChainExponents(int top_size, int level_count) {
  CheckChain(top_size, static_cast<std::size_t>(std::max(level_count, 0)));
  std::vector<double> p(level_count);
  for (int m = 0; m < level_count; ++m) {
    const double n = std::ldexp(static_cast<double>(top_size), -m);
    p[m] = n * n / 16.0;
  }
  return p;
}

double WithBilinearReconstruction(double p, int face_size) {
  const double d = 2.0 / face_size;
  return 1.0 / (1.0 / p + d * d / 6.0);
}

double OptimalLevelForExponent(std::span<const double> e, double p) {
  const std::size_t n = e.size();
  if (n == 0) return 0.0;
  if (p >= e[0]) return 0.0;
  if (p <= e[n - 1]) return static_cast<double>(n - 1);
  std::size_t m = 0;
  while (m + 2 < n && p < e[m + 1]) ++m;
  // t* = <T - A, B - A> / |B - A|^2 with A = K_{e[m]}, B = K_{e[m+1]}, T = K_p.
  const double a = e[m], b = e[m + 1];
  const double ta_ba =
      PhongLobeInner(p, b) - PhongLobeInner(p, a) - PhongLobeInner(a, b) + PhongLobeInner(a, a);
  const double ba2 = PhongLobeInner(b, b) - 2.0 * PhongLobeInner(a, b) + PhongLobeInner(a, a);
  const double t = std::clamp(ta_ba / ba2, 0.0, 1.0);
  return static_cast<double>(m) + t;
}

// ----------------------------------- resolution-matched ---------------------------------------

double ResolutionMatchedLod::LevelForExponent(double p) const {
  const double a = std::log2(static_cast<double>(top_size)) - slope * std::log2(p) + offset;
  return std::clamp(a, 0.0, static_cast<double>(level_count - 1));
}

double ResolutionMatchedLod::ExponentForLevel(double level) const {
  return std::exp2((std::log2(static_cast<double>(top_size)) + offset - level) / slope);
}

double ResolutionMatchedLod::LevelForShininess(double s) const {
  return LevelForExponent(FittedPhongExponentForBlinn(s));
}

double ResolutionMatchedLod::ShininessForLevel(double level) const {
  return FittedBlinnForPhongExponent(ExponentForLevel(level));
}

nlohmann::json ResolutionMatchedLod::ToManifest() const {
  return {{"formula",
           "level = clamp(log2(top_size) - slope * log2(p) + offset, 0, level_count - 1)"
           "; p = Phong exponent (Blinn: p = s / (4 + c1 t + c2 t^2 + c3 t^3), "
           "t = 1 / (s + d))"},
          {"constants",
           {{"top_size", top_size},
            {"level_count", level_count},
            {"slope", slope},
            {"offset", offset},
            {"max_residual_levels", max_residual},
            {"blinn_fit",
             {{"c1", BlinnPhongFit().c1},
              {"c2", BlinnPhongFit().c2},
              {"c3", BlinnPhongFit().c3},
              {"d", BlinnPhongFit().d}}}}}};
}

ResolutionMatchedLod FitResolutionMatchedLod(int top_size, std::span<const double> level_exponents,
                                             bool add_bilinear, int samples_per_level) {
  CheckChain(top_size, level_exponents.size());
  const int m_count = static_cast<int>(level_exponents.size());
  std::vector<double> eff(level_exponents.begin(), level_exponents.end());
  for (int m = 0; m < m_count; ++m) {
    if (!(eff[m] > 0.0) || (m > 0 && !(eff[m] < eff[m - 1]))) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        "LOD fit: level exponents must be positive and strictly decreasing");
    }
    if (add_bilinear) eff[m] = WithBilinearReconstruction(eff[m], top_size >> m);
  }
  // Samples: log-spaced exponents over [eff[M-1], eff[0]], samples_per_level per interval.
  // Least squares for a* = L - k x + c with x = log2 p, L = log2 w: linear in (k, c).
  const double lw = std::log2(static_cast<double>(top_size));
  std::vector<double> xs, ys;
  for (int m = 0; m + 1 < m_count; ++m) {
    for (int k = 0; k < samples_per_level; ++k) {
      const double f = (k + 0.5) / samples_per_level;
      const double lp = std::log2(eff[m]) + f * (std::log2(eff[m + 1]) - std::log2(eff[m]));
      xs.push_back(lp);
      ys.push_back(OptimalLevelForExponent(eff, std::exp2(lp)) - lw);
    }
  }
  const double n = static_cast<double>(xs.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    sx += xs[i];
    sy += ys[i];
    sxx += xs[i] * xs[i];
    sxy += xs[i] * ys[i];
  }
  const double beta = (n * sxy - sx * sy) / (n * sxx - sx * sx);  // = -k
  ResolutionMatchedLod lod;
  lod.top_size = top_size;
  lod.level_count = m_count;
  lod.slope = -beta;
  lod.offset = (sy - beta * sx) / n;
  // Residual on a denser grid that includes the level nodes (where it peaks).
  for (int m = 0; m + 1 < m_count; ++m) {
    for (int k = 0; k <= 256; ++k) {
      const double lp = std::log2(eff[m]) + k / 256.0 * (std::log2(eff[m + 1]) - std::log2(eff[m]));
      const double a = lw + beta * lp + lod.offset;
      lod.max_residual =
          std::max(lod.max_residual, std::abs(a - OptimalLevelForExponent(eff, std::exp2(lp))));
    }
  }
  return lod;
}

// ----------------------------------- gloss chain ----------------------------------------------

double GlossChainLod::ValueForLevel(double level) const {
  const double g = 1.0 - level / (level_count - 1);
  return std::exp2(gloss_scale * g + gloss_bias);
}

double GlossChainLod::LevelForValue(double x) const {
  const double a = (level_count - 1) * (1.0 - (std::log2(x) - gloss_bias) / gloss_scale);
  return std::clamp(a, 0.0, static_cast<double>(level_count - 1));
}

double GlossChainLod::PhongExponentForLevel(double level) const {
  const double x = ValueForLevel(level);
  return blinn_indexed ? FittedPhongExponentForBlinn(x) : x;
}

nlohmann::json GlossChainLod::ToManifest() const {
  return {{"formula", std::string("level = clamp((level_count - 1) * (1 - (log2(") +
                          (blinn_indexed ? "s" : "p") +
                          ") - gloss_bias) / gloss_scale), 0, level_count - 1)"},
          {"constants",
           {{"level_count", level_count},
            {"gloss_scale", gloss_scale},
            {"gloss_bias", gloss_bias},
            {"indexed_by", blinn_indexed ? "blinn_shininess" : "phong_exponent"}}}};
}

// ----------------------------------- GGX ------------------------------------------------------

double GgxLod::LevelForRoughness(double roughness) const {
  const double from_1x1 = roughest_level - roughness_scale * std::log2(std::max(roughness, 0.001));
  return std::clamp((level_count - 1) - from_1x1, 0.0, static_cast<double>(level_count - 1));
}

double GgxLod::RoughnessForLevel(double level) const {
  const double from_1x1 = (level_count - 1) - level;
  return std::exp2((roughest_level - from_1x1) / roughness_scale);
}

nlohmann::json GgxLod::ToManifest() const {
  return {{"formula",
           "level = clamp((level_count - 1) - (roughest_level - roughness_scale * "
           "log2(max(roughness, 0.001))), 0, level_count - 1)"},
          {"constants",
           {{"level_count", level_count},
            {"roughest_level", roughest_level},
            {"roughness_scale", roughness_scale}}}};
}

}  // namespace probebake::engine
