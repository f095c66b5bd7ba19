#include "engine/math/lod.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <string>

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

// ----------------------------------- Filament -------------------------------------------------

double FilamentLod::LevelForRoughness(double roughness) const {
  const double r = std::clamp(roughness, 0.0, 1.0);
  return (level_count - 1) * r * (2.0 - r);
}

double FilamentLod::RoughnessForLevel(double level) const {
  const double l = std::clamp(level / (level_count - 1), 0.0, 1.0);
  return 1.0 - std::sqrt(1.0 - l);
}

nlohmann::json FilamentLod::ToManifest() const {
  return {{"formula", "level = (level_count - 1) * r * (2 - r), r = clamp(roughness, 0, 1)"},
          {"constants", {{"level_count", level_count}}}};
}

// ----------------------------------- nodes ----------------------------------------------------

namespace {

// t = s^a / (s^a + c (1 - s)^a): logit t = a logit s - ln c, for s in [0, 1].
double Blend(double s, double c, double a) {
  if (s <= 0.0) return 0.0;
  if (s >= 1.0) return 1.0;
  const double x = std::pow(s, a);
  return x / (x + c * std::pow(1.0 - s, a));
}
double Unblend(double t, double c, double a) {
  if (t <= 0.0) return 0.0;
  if (t >= 1.0) return 1.0;
  const double k = std::pow(c * t / (1.0 - t), 1.0 / a);
  return k / (1.0 + k);
}

}  // namespace

double NodeLod::LevelFor(double u) const {
  const std::size_t n = nodes.size();
  if (n < 2 || !(u > nodes[0])) return 0.0;  // NaN lands on level 0
  for (std::size_t m = 1; m < n; ++m) {
    if (u <= nodes[m]) {
      const double s = (u - nodes[m - 1]) / (nodes[m] - nodes[m - 1]);
      return static_cast<double>(m - 1) + Blend(s, bend[m - 1], steepness[m - 1]);
    }
  }
  return static_cast<double>(n - 1);
}

double NodeLod::NodeValueForLevel(double level) const {
  const std::size_t n = nodes.size();
  if (n == 0) return 0.0;
  if (n == 1) return nodes[0];
  const double l = std::clamp(level, 0.0, static_cast<double>(n - 1));
  const std::size_t m = std::min(static_cast<std::size_t>(std::floor(l)), n - 2);
  const double s = Unblend(l - static_cast<double>(m), bend[m], steepness[m]);
  return nodes[m] + s * (nodes[m + 1] - nodes[m]);
}

// ----------------------------------- the bake's mapping ---------------------------------------

std::string_view LodMappingName(LodMapping m) {
  switch (m) {
    case LodMapping::kFitted:
      return "fitted";
    case LodMapping::kUe4:
      return "ue4";
    case LodMapping::kFilament:
      return "filament";
    case LodMapping::kTalk:
      return "talk";
    case LodMapping::kCmft:
      return "cmft";
  }
  return "?";
}

std::string_view LodParameterName(LodParameter p) {
  switch (p) {
    case LodParameter::kRoughness:
      return "roughness";
    case LodParameter::kPhongExponent:
      return "exponent";
    case LodParameter::kBlinnShininess:
      return "shininess";
  }
  return "?";
}

double LodWarp(LodParameter p, double x) {
  if (p == LodParameter::kRoughness) return x;
  return -std::log2(std::max(x, 1e-300));
}

bool LodNodesIncrease(double a, double b) {
  return b > a && static_cast<float>(b) > static_cast<float>(a);
}

double LodUnwarp(LodParameter p, double u) {
  if (p == LodParameter::kRoughness) return u;
  return std::exp2(-u);
}

namespace {

[[noreturn]] void BadLod(const std::string& what) {
  throw EngineError(ErrorCode::kInvalidSpec, "specular.lod: " + what);
}

// The equivalent normalised-Phong exponent of a lobe parameter (infinite for a mirror).
double EquivalentExponent(LodParameter p, double x) {
  switch (p) {
    case LodParameter::kRoughness:
      if (x <= 0.0) return std::numeric_limits<double>::infinity();  // the mirror
      return GgxEquivalentPhongExponent(x * x);
    case LodParameter::kPhongExponent:
      return x;
    case LodParameter::kBlinnShininess:
      return FittedPhongExponentForBlinn(x);
  }
  return x;
}

// The zonal (Legendre) response of a level's lobe, band by band (Funk-Hecke: filtering with a
// zonal kernel multiplies band l of the environment by g_l): a normalised Phong lobe of exponent
// p (infinite: a mirror) has g_0 = 1, g_1 = (p + 1) / (p + 2), g_l = g_{l-2} (p - l + 2) /
// (p + l + 1) (from the integral of x^p P_l over [0, 1]); the bilinear reconstruction of face size
// n multiplies it by exp(-l (l + 1) sigma^2 / 2), sigma^2 = (2 / n)^2 / 6 (the tent's variance).
std::vector<double> LobeResponse(double p, double n, int bands) {
  std::vector<double> g(static_cast<std::size_t>(bands), 1.0);
  if (!std::isinf(p)) {
    if (bands > 1) g[1] = (p + 1.0) / (p + 2.0);
    for (int l = 2; l < bands; ++l) g[l] = g[l - 2] * (p - l + 2.0) / (p + l + 1.0);
  }
  const double sigma2 = (2.0 / n) * (2.0 / n) / 6.0;
  for (int l = 0; l < bands; ++l) g[l] *= std::exp(-0.5 * l * (l + 1.0) * sigma2);
  return g;
}

// The band weight of the blend's error: (2 l + 1) C_l with the angular power spectrum prior
// C_l ~ (l + 1)^-k (lod.h, 5.).
double BandWeight(int l, double k) { return (2.0 * l + 1.0) / std::pow(l + 1.0, k); }

// t* minimising sum_l w_l (g_q - (1 - t) g_a - t g_b)^2, clamped to [0, 1].
double BlendOptimum(const std::vector<double>& q, const std::vector<double>& a,
                    const std::vector<double>& b, double k) {
  double num = 0.0, den = 0.0;
  for (std::size_t l = 0; l < q.size(); ++l) {
    const double w = BandWeight(static_cast<int>(l), k);
    num += w * (q[l] - a[l]) * (b[l] - a[l]);
    den += w * (b[l] - a[l]) * (b[l] - a[l]);
  }
  if (!(den > 0.0)) return 0.0;
  return std::clamp(num / den, 0.0, 1.0);
}

nlohmann::json Described(nlohmann::json j, const SpecularLod& lod) {
  j["mapping"] = LodMappingName(lod.mapping);
  j["parameter"] = LodParameterName(lod.parameter);
  j["level_count"] = lod.level_count;
  j["constants"]["values"] = lod.values;
  return j;
}

}  // namespace

double SpecularLod::LevelFor(double x) const {
  switch (mapping) {
    case LodMapping::kFitted:
      return nodes.LevelFor(LodWarp(parameter, x));
    case LodMapping::kUe4:
      return ue4.LevelForRoughness(x);
    case LodMapping::kFilament:
      return filament.LevelForRoughness(x);
    case LodMapping::kTalk:
      return parameter == LodParameter::kBlinnShininess ? talk.LevelForShininess(x)
                                                        : talk.LevelForExponent(x);
    case LodMapping::kCmft:
      return cmft.LevelForValue(x);
  }
  return 0.0;
}

double SpecularLod::ValueForLevel(double level) const {
  switch (mapping) {
    case LodMapping::kFitted:
      return LodUnwarp(parameter, nodes.NodeValueForLevel(level));
    case LodMapping::kUe4:
      return ue4.RoughnessForLevel(level);
    case LodMapping::kFilament:
      return filament.RoughnessForLevel(level);
    case LodMapping::kTalk:
      return parameter == LodParameter::kBlinnShininess ? talk.ShininessForLevel(level)
                                                        : talk.ExponentForLevel(level);
    case LodMapping::kCmft:
      return cmft.ValueForLevel(level);
  }
  return 0.0;
}

nlohmann::json SpecularLod::ToManifest() const {
  if (!valid) {
    return Described({{"formula",
                       "none: the levels' parameters are not in the order of increasing lobe "
                       "width, so no monotone mapping reaches each level at its own parameter"},
                      {"constants", nlohmann::json::object()}},
                     *this);
  }
  switch (mapping) {
    case LodMapping::kFitted: {
      const bool rough = parameter == LodParameter::kRoughness;
      nlohmann::json j = {
          {"formula",
           std::string("u = ") +
               (rough ? "roughness" : "-log2(" + std::string(LodParameterName(parameter)) + ")") +
               "; level = 0 for u <= nodes[0], level_count - 1 for u >= nodes[level_count - 1], "
               "else for nodes[i] < u <= nodes[i + 1]: s = (u - nodes[i]) / (nodes[i + 1] - "
               "nodes[i]), level = i + s^steepness[i] / (s^steepness[i] + bend[i] * (1 - "
               "s)^steepness[i])"},
          {"constants",
           {{"nodes", nodes.nodes},
            {"bend", nodes.bend},
            {"steepness", nodes.steepness},
            {"max_blend_residual_levels", nodes.max_residual}}},
          {"fit",
           "exact at each level; bend[i] fits the L2-closest blend of the two levels' lobes "
           "(normalised Phong lobes of equivalent exponent, widened by bilinear reconstruction)"}};
      return Described(j, *this);
    }
    case LodMapping::kUe4:
      return Described(ue4.ToManifest(), *this);
    case LodMapping::kFilament:
      return Described(filament.ToManifest(), *this);
    case LodMapping::kTalk: {
      nlohmann::json j = talk.ToManifest();
      j["constants"].erase("max_residual_levels");
      return Described(j, *this);
    }
    case LodMapping::kCmft:
      return Described(cmft.ToManifest(), *this);
  }
  return {};
}

SpecularLod SpecularLod::FromManifest(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("mapping") || !j.contains("parameter") ||
      !j.contains("level_count") || !j.contains("constants")) {
    BadLod("needs mapping, parameter, level_count and constants");
  }
  SpecularLod lod;
  try {
    const std::string mapping = j.at("mapping").get<std::string>();
    const std::string parameter = j.at("parameter").get<std::string>();
    bool found = false;
    for (LodMapping m : {LodMapping::kFitted, LodMapping::kUe4, LodMapping::kFilament,
                         LodMapping::kTalk, LodMapping::kCmft}) {
      if (mapping == LodMappingName(m)) lod.mapping = m, found = true;
    }
    if (!found) BadLod("unknown mapping \"" + mapping + "\"");
    found = false;
    for (LodParameter p :
         {LodParameter::kRoughness, LodParameter::kPhongExponent, LodParameter::kBlinnShininess}) {
      if (parameter == LodParameterName(p)) lod.parameter = p, found = true;
    }
    if (!found) BadLod("unknown parameter \"" + parameter + "\"");
    lod.level_count = j.at("level_count").get<int>();
    if (lod.level_count < 1 || lod.level_count > 31) BadLod("level_count out of range");
    const nlohmann::json& c = j.at("constants");
    lod.values = c.at("values").get<std::vector<double>>();
    if (static_cast<int>(lod.values.size()) != lod.level_count) BadLod("one value per level");
    if (j.at("formula").get<std::string>().rfind("none", 0) == 0) {
      lod.valid = false;
      return lod;
    }
    switch (lod.mapping) {
      case LodMapping::kFitted:
        lod.nodes.nodes = c.at("nodes").get<std::vector<double>>();
        lod.nodes.bend = c.at("bend").get<std::vector<double>>();
        lod.nodes.steepness = c.at("steepness").get<std::vector<double>>();
        lod.nodes.max_residual = c.value("max_blend_residual_levels", 0.0);
        if (static_cast<int>(lod.nodes.nodes.size()) != lod.level_count ||
            lod.nodes.bend.size() + 1 != lod.nodes.nodes.size() ||
            lod.nodes.steepness.size() != lod.nodes.bend.size()) {
          BadLod("fitted: level_count nodes, level_count - 1 bends and steepnesses");
        }
        for (std::size_t i = 0; i + 1 < lod.nodes.nodes.size(); ++i) {
          if (!LodNodesIncrease(lod.nodes.nodes[i], lod.nodes.nodes[i + 1]) ||
              !(lod.nodes.bend[i] > 0.0) || !std::isfinite(lod.nodes.bend[i]) ||
              !(lod.nodes.steepness[i] > 0.0) || !std::isfinite(lod.nodes.steepness[i])) {
            BadLod("fitted: nodes must increase, bends and steepnesses be positive");
          }
        }
        break;
      case LodMapping::kUe4:
        lod.ue4.level_count = c.at("level_count").get<int>();
        lod.ue4.roughest_level = c.at("roughest_level").get<double>();
        lod.ue4.roughness_scale = c.at("roughness_scale").get<double>();
        break;
      case LodMapping::kFilament:
        lod.filament.level_count = c.at("level_count").get<int>();
        if (lod.filament.level_count < 2) BadLod("filament: level_count >= 2");
        break;
      case LodMapping::kTalk:
        lod.talk.top_size = c.at("top_size").get<int>();
        lod.talk.level_count = c.at("level_count").get<int>();
        lod.talk.slope = c.at("slope").get<double>();
        lod.talk.offset = c.at("offset").get<double>();
        break;
      case LodMapping::kCmft:
        lod.cmft.level_count = c.at("level_count").get<int>();
        lod.cmft.gloss_scale = c.at("gloss_scale").get<double>();
        lod.cmft.gloss_bias = c.at("gloss_bias").get<double>();
        lod.cmft.blinn_indexed = c.at("indexed_by").get<std::string>() == "blinn_shininess";
        if (lod.cmft.level_count < 2) BadLod("cmft: level_count >= 2");
        break;
    }
  } catch (const nlohmann::json::exception& e) {
    BadLod(std::string("malformed: ") + e.what());
  }
  return lod;
}

namespace {

SpecularLod FitSpecularLodUncached(LodParameter parameter, std::span<const LodLevel> levels,
                                   double spectrum_exponent);

// Fits already made in this process, by their inputs (a fit costs ~10 ms and a daemon sees the same
// level specs over and over); dropped when kFitMemoMax are kept.
constexpr std::size_t kFitMemoMax = 1024;
std::mutex fit_memo_mutex;
std::map<std::string, SpecularLod> fit_memo;

std::string FitKey(LodParameter parameter, std::span<const LodLevel> levels,
                   double spectrum_exponent) {
  std::string key;
  const auto put = [&key](const auto& v) {
    key.append(reinterpret_cast<const char*>(&v), sizeof v);
  };
  put(parameter);
  put(spectrum_exponent);
  for (const LodLevel& l : levels) {
    put(l.value);
    put(l.size);
    put(l.mirror);
  }
  return key;
}

}  // namespace

SpecularLod FitSpecularLod(LodParameter parameter, std::span<const LodLevel> levels,
                           double spectrum_exponent) {
  const std::string key = FitKey(parameter, levels, spectrum_exponent);
  {
    const std::lock_guard lock(fit_memo_mutex);
    if (auto it = fit_memo.find(key); it != fit_memo.end()) return it->second;
  }
  SpecularLod lod = FitSpecularLodUncached(parameter, levels, spectrum_exponent);
  const std::lock_guard lock(fit_memo_mutex);
  if (fit_memo.size() >= kFitMemoMax) fit_memo.clear();
  fit_memo.emplace(key, lod);
  return lod;
}

namespace {

SpecularLod FitSpecularLodUncached(LodParameter parameter, std::span<const LodLevel> levels,
                                   double spectrum_exponent) {
  SpecularLod lod;
  lod.mapping = LodMapping::kFitted;
  lod.parameter = parameter;
  lod.level_count = static_cast<int>(levels.size());
  for (const LodLevel& l : levels) lod.values.push_back(l.value);
  const std::size_t n = levels.size();
  for (std::size_t i = 0; i < n; ++i) {
    lod.nodes.nodes.push_back(LodWarp(parameter, levels[i].value));
    if (i > 0 && !LodNodesIncrease(lod.nodes.nodes[i - 1], lod.nodes.nodes[i])) lod.valid = false;
  }
  if (!lod.valid) {
    lod.nodes = {};
    return lod;
  }
  constexpr int kSamples = 32;  // per interval, for the fit
  constexpr int kCheck = 256;   // per interval, for the residual
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const LodLevel& lo = levels[i];
    const LodLevel& hi = levels[i + 1];
    const double inf = std::numeric_limits<double>::infinity();
    const double pa = lo.mirror ? inf : EquivalentExponent(parameter, lo.value);
    const double pb = hi.mirror ? inf : EquivalentExponent(parameter, hi.value);
    // Bands up to where the sharper lobe's response has fallen to nothing (its width ~ 1 / sqrt
    // of its effective exponent, so ~6 sqrt(p_eff) bands), at least 64.
    const double sharpest =
        std::max(1.0, 1.0 / (1.0 / pa + (2.0 / lo.size) * (2.0 / lo.size) / 6.0));
    const int bands = std::clamp(static_cast<int>(6.0 * std::sqrt(sharpest)) + 8, 64, 4096);
    const std::vector<double> ga = LobeResponse(pa, lo.size, bands);
    const std::vector<double> gb = LobeResponse(pb, hi.size, bands);
    const double u0 = lod.nodes.nodes[i], u1 = lod.nodes.nodes[i + 1];
    const auto target = [&](double s) {
      const double x = LodUnwarp(parameter, u0 + s * (u1 - u0));
      const double size = std::pow(static_cast<double>(lo.size), 1.0 - s) *
                          std::pow(static_cast<double>(hi.size), s);
      const double px = x == 0.0 && parameter == LodParameter::kRoughness
                            ? inf
                            : EquivalentExponent(parameter, x);
      return BlendOptimum(LobeResponse(px, size, bands), ga, gb, spectrum_exponent);
    };
    std::vector<double> ss, ts;
    for (int k = 0; k < kSamples; ++k) {
      ss.push_back((k + 0.5) / kSamples);
      ts.push_back(target(ss.back()));
    }
    const auto cost = [&](double log_c, double log_a) {
      const double c = std::exp2(log_c), a = std::exp2(log_a);
      double e = 0.0;
      for (int k = 0; k < kSamples; ++k) {
        const double d = Blend(ss[k], c, a) - ts[k];
        e += d * d;
      }
      return e;
    };
    // Golden sections: log2 a in [-3, 3] outside, log2 c in [-12, 12] inside (the cost is
    // unimodal in each for the monotone, sigmoid-like t* of two lobes).
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    const auto golden = [g](double a, double b, double tol, const auto& f) {
      double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = f(x1), f2 = f(x2);
      while (b - a > tol) {
        if (f1 < f2) {
          b = x2, x2 = x1, f2 = f1, x1 = b - g * (b - a), f1 = f(x1);
        } else {
          a = x1, x1 = x2, f1 = f2, x2 = a + g * (b - a), f2 = f(x2);
        }
      }
      return 0.5 * (a + b);
    };
    const auto best_c = [&](double log_a) {
      return golden(-12.0, 12.0, 1e-7, [&](double lc) { return cost(lc, log_a); });
    };
    const double log_a = golden(-3.0, 3.0, 1e-6, [&](double la) { return cost(best_c(la), la); });
    const double c = std::exp2(best_c(log_a)), a = std::exp2(log_a);
    lod.nodes.bend.push_back(c);
    lod.nodes.steepness.push_back(a);
    for (int k = 0; k <= kCheck; ++k) {
      const double s = static_cast<double>(k) / kCheck;
      lod.nodes.max_residual =
          std::max(lod.nodes.max_residual, std::abs(Blend(s, c, a) - target(s)));
    }
  }
  return lod;
}

}  // namespace

int FixedMappingLevelCount(LodMapping mapping, int top_size) {
  int log2_top = 0;
  while ((1 << (log2_top + 1)) <= top_size) ++log2_top;
  switch (mapping) {
    case LodMapping::kFilament:
      // cmgen's chain stops at 16 x 16 (its --ibl-min-lod-size default).
      return top_size >= 32 ? log2_top - 3 : log2_top + 1;
    default:
      return log2_top + 1;
  }
}

SpecularLod FixedSpecularLod(LodMapping mapping, LodParameter parameter, int top_size,
                             int level_count) {
  SpecularLod lod;
  lod.mapping = mapping;
  lod.parameter = parameter;
  lod.level_count = level_count;
  switch (mapping) {
    case LodMapping::kFitted:
      throw EngineError(ErrorCode::kInternal, "FixedSpecularLod: the fitted mapping is not fixed");
    case LodMapping::kUe4:
      lod.ue4.level_count = level_count;
      break;
    case LodMapping::kFilament:
      lod.filament.level_count = level_count;
      break;
    case LodMapping::kTalk:
      lod.talk.top_size = top_size;
      lod.talk.level_count = level_count;
      lod.talk.slope = 0.5;
      lod.talk.offset = -2.0;
      break;
    case LodMapping::kCmft:
      lod.cmft.level_count = level_count;
      lod.cmft.blinn_indexed = parameter == LodParameter::kBlinnShininess;
      break;
  }
  for (int i = 0; i < level_count; ++i) {
    double v = lod.ValueForLevel(i);
    // UE4's 1 x 1 level stands for roughness 2^(R / S) > 1, beyond the parameter's range: it is
    // filtered at roughness 1 (which the mapping sends to the level above it).
    if (parameter == LodParameter::kRoughness) v = std::clamp(v, 0.0, 1.0);
    lod.values.push_back(v);
  }
  return lod;
}

}  // namespace probebake::engine
