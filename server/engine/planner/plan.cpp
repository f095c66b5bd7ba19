#include "engine/planner/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/base/exact_number.h"
#include "engine/lut/lut.h"
#include "engine/math/quadrature.h"

namespace probebake::engine {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kMaxPlannedLevels = 64;
constexpr double kChainMargin = 0.95;

const GaussLegendreRule& Rule16() {
  static const GaussLegendreRule rule = MakeGaussLegendre(16);  // immutable after first use
  return rule;
}

// Unnormalised radial kernel at polar angle theta from r (file comment of plan.h).
// K(theta) from c = cos(theta) and s = sin(theta / 2), for theta < pi / 2 (the integrands below
// evaluate two lobes at the same angle and share the trigonometry).
double KernelAt(const PlanLobe& lobe, double c, double s) {
  switch (lobe.kind) {
    case PlanLobe::Kind::kCosine:
      return c;
    case PlanLobe::Kind::kPhong:
      // c^p = exp(p log1p(-(1 - c))), 1 - c = 2 sin^2(theta / 2) without cancellation.
      return std::exp(lobe.exponent * std::log1p(-2.0 * s * s));
    case PlanLobe::Kind::kGgx: {
      // (r.h)^2 (alpha^2 - 1) + 1 = (1 - c)/2 + alpha^2 (1 + c)/2; D ∝ 1 / that^2.
      const double a2 = lobe.alpha * lobe.alpha;
      const double den = s * s + a2 * (1.0 - s * s);
      return c / (den * den);
    }
  }
  return 0.0;
}

double KernelAt(const PlanLobe& lobe, double theta) {
  if (theta >= kPi / 2) return 0.0;
  return KernelAt(lobe, std::cos(theta), std::sin(0.5 * theta));
}

// Angular scale of the lobe (radians), used only to lay out the quadrature panels.
double LobeWidth(const PlanLobe& lobe) {
  switch (lobe.kind) {
    case PlanLobe::Kind::kCosine:
      return 1.0;
    case PlanLobe::Kind::kPhong:
      return 1.0 / std::sqrt(lobe.exponent + 1.0);
    case PlanLobe::Kind::kGgx:
      return std::max(lobe.alpha, 1e-7);
  }
  return 1.0;
}

// int_0^upper f(x) dx with 16-point Gauss-Legendre on geometric panels [0, w], [w, 2w], [2w, 4w],
// ...: the panels follow the lobe, whose scale is w / 0.25, so a narrow lobe is resolved and the
// smooth tail costs a few panels.
template <typename F>
double IntegrateGeometric(double w, double upper, F&& f) {
  const GaussLegendreRule& rule = Rule16();
  double sum = IntegrateComposite(rule, 0.0, std::min(w, upper), 1, f);
  for (double a = w; a < upper; a *= 2.0)
    sum += IntegrateComposite(rule, a, std::min(2 * a, upper), 1, f);
  return sum;
}

double RawInner(const PlanLobe& a, const PlanLobe& b) {
  const double w = 0.25 * std::min(LobeWidth(a), LobeWidth(b));
  return 2.0 * kPi * IntegrateGeometric(w, kPi / 2, [&](double t) {
           if (t >= kPi / 2) return 0.0;
           const double c = std::cos(t), s = std::sin(0.5 * t);
           return KernelAt(a, c, s) * KernelAt(b, c, s) * std::sin(t);
         });
}

double RawNorm(const PlanLobe& a) {
  return 2.0 * kPi * IntegrateGeometric(0.25 * LobeWidth(a), kPi / 2, [&](double t) {
           return KernelAt(a, t) * std::sin(t);
         });
}

// Lobe families: the interpolation coordinate X (increasing with lobe width) of file comment.
double FamilyX(Lobe lobe, double value) {
  return lobe == Lobe::kGgx ? std::log(value) : -std::log(value + 1.0);
}
double FamilyValue(Lobe lobe, double x) {
  return lobe == Lobe::kGgx ? std::exp(x) : std::exp(-x) - 1.0;
}

std::string Short(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

const char* ParamName(Lobe lobe) {
  switch (lobe) {
    case Lobe::kGgx:
      return "roughness";
    case Lobe::kPhong:
      return "exponent";
    case Lobe::kBlinn:
      return "shininess";
  }
  return "?";
}

int BytesPerChannel(PixelType pixel) { return pixel == PixelType::kHalf ? 2 : 4; }

std::int64_t CubeBytes(int size, PixelType pixel) {
  return std::int64_t{6} * size * size * 3 * BytesPerChannel(pixel);
}

Profile ResolvedSpecularProfile(Profile p, Lobe lobe, bool opencl) {
  return p == Profile::kDefault ? DefaultSpecularProfile(lobe, opencl) : p;
}

double EstimateMs(Profile profile, int out_size, int src_size) {
  const double out = 6.0 * out_size * out_size;
  if (profile == Profile::kReference) {
    return 1e3 * out * 6.0 * src_size * src_size / kReferencePairsPerSecond;
  }
  return 1e3 * out * kGatherSecondsPerTexel;
}

// One family's nodes (X coordinates, ascending) from its points and ranges.
struct FamilyInput {
  std::vector<double> points;                     // X of discrete values
  std::vector<std::pair<double, double>> ranges;  // [X lo, X hi]
};

class FamilyPlanner {
 public:
  // Chains are placed against kChainMargin x budget: the blend distance is checked at
  // kBlendChecks points per pair, and its maximum between two checked points can be slightly
  // higher (measured: < 1 % over the checked maximum on the ranges of plan_test).
  FamilyPlanner(Lobe lobe, double budget)
      : lobe_(lobe), budget_(budget), chain_budget_(kChainMargin * budget) {}

  PlanLobe At(double x) const { return LobeForValue(lobe_, FamilyValue(lobe_, x)); }
  double Distance(double x, double node) const { return LobeDistance(At(x), At(node)); }
  double MaxBlend(double a, double b) const {
    double worst = 0.0;
    const PlanLobe la = At(a), lb = At(b);
    for (int k = 1; k <= kBlendChecks; ++k) {
      const double t = static_cast<double>(k) / (kBlendChecks + 1);
      worst = std::max(worst, BlendDistance(At(a + t * (b - a)), la, lb, t));
    }
    return worst;
  }

  std::vector<double> Nodes(FamilyInput in) const {
    std::sort(in.ranges.begin(), in.ranges.end());
    std::vector<std::pair<double, double>> merged;
    for (const auto& r : in.ranges) {
      if (!merged.empty() && r.first <= merged.back().second) {
        merged.back().second = std::max(merged.back().second, r.second);
      } else {
        merged.push_back(r);
      }
    }
    std::vector<double> points;
    for (double p : in.points) {
      bool inside = false;
      for (const auto& r : merged) inside |= p >= r.first && p <= r.second;
      if (!inside) points.push_back(p);
    }
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());

    std::vector<double> nodes;
    std::size_t pi = 0, ri = 0;
    while (pi < points.size() || ri < merged.size()) {
      const bool take_point =
          ri >= merged.size() || (pi < points.size() && points[pi] < merged[ri].first);
      if (take_point) {
        const double x = points[pi];
        if (!nodes.empty() && Distance(x, nodes.back()) <= budget_) {
          ++pi;
          continue;
        }
        // The widest of the next points (before the next range) that still serves x.
        std::size_t best = pi;
        for (std::size_t q = pi + 1; q < points.size(); ++q) {
          if (ri < merged.size() && points[q] >= merged[ri].first) break;
          if (Distance(x, points[q]) > budget_) break;
          best = q;
        }
        Add(nodes, points[best]);
        pi = best + 1;
        continue;
      }
      const auto [lo, hi] = merged[ri++];
      double a = lo;
      if (!nodes.empty() && Distance(lo, nodes.back()) <= budget_) {
        a = nodes.back();  // the chain blends on from the level that already serves lo
      } else {
        Add(nodes, lo);
      }
      while (a < hi) {
        double b;
        if (MaxBlend(a, hi) <= chain_budget_) {
          b = hi;
        } else {
          double good = a, bad = hi;
          for (int it = 0; it < 40; ++it) {
            const double mid = 0.5 * (good + bad);
            (MaxBlend(a, mid) <= chain_budget_ ? good : bad) = mid;
          }
          b = good;
          if (b - a < 1e-9) {
            throw EngineError(ErrorCode::kInvalidSpec,
                              "scene.error_budget: " + Short(budget_) +
                                  " cannot be met by blending two levels of the " +
                                  std::string(LobeName(lobe_)) + " range; loosen it");
          }
        }
        Add(nodes, b);
        a = b;
      }
    }
    return nodes;
  }

 private:
  void Add(std::vector<double>& nodes, double x) const {
    if (nodes.size() >= static_cast<std::size_t>(kMaxPlannedLevels)) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        "scene.error_budget: " + Short(budget_) + " needs more than " +
                            std::to_string(kMaxPlannedLevels) + " " + std::string(LobeName(lobe_)) +
                            " levels; loosen it");
    }
    nodes.push_back(x);
  }

  Lobe lobe_;
  double budget_;
  double chain_budget_;
};

struct PlanInputs {
  const SceneJob* scene;
  int face;
  PixelType pixel;
  bool opencl;
};

ScenePlan PlanWithBudget(const PlanInputs& in, double budget) {
  const SceneJob& scene = *in.scene;
  ScenePlan plan;
  plan.error_budget = budget;
  plan.probe_face_size = in.face;
  plan.pixel = in.pixel;
  plan.opencl = in.opencl;
  plan.profile = scene.profile;
  plan.edge_fixup = scene.seamless ? EdgeFixup::kNone : EdgeFixup::kWarp;
  const double r_texel = std::sqrt(1.0 / in.face);

  bool need_mirror = false;
  FamilyInput inputs[3];
  for (const SceneMaterial& m : scene.materials) {
    const int f = static_cast<int>(m.lobe);
    need_mirror |= m.mirror;
    for (double v : m.values) {
      if (m.lobe == Lobe::kGgx && v == 0.0) {
        need_mirror = true;
      } else {
        inputs[f].points.push_back(FamilyX(m.lobe, v));
      }
    }
    if (m.range_min) {
      double lo = *m.range_min, hi = *m.range_max;
      if (m.lobe == Lobe::kGgx && lo == 0.0) {
        need_mirror = true;
        lo = std::min(r_texel, hi);
      }
      if (m.lobe == Lobe::kGgx && hi == 0.0) continue;
      double xa = FamilyX(m.lobe, lo), xb = FamilyX(m.lobe, hi);
      if (xa > xb) std::swap(xa, xb);
      inputs[f].ranges.push_back({xa, xb});
    }
  }

  // Levels: the mirror, then ggx, phong, blinn nodes in ascending width.
  std::vector<double> nodes[3];
  int first_index[3] = {0, 0, 0};
  int mirror_index = -1;
  if (need_mirror) {
    PlannedLevel l;
    l.family = Lobe::kGgx;
    l.mirror = true;
    l.size = in.face;
    l.bytes = CubeBytes(l.size, in.pixel);
    mirror_index = 0;
    plan.levels.push_back(l);
  }
  for (Lobe lobe : {Lobe::kGgx, Lobe::kPhong, Lobe::kBlinn}) {
    const int f = static_cast<int>(lobe);
    nodes[f] = FamilyPlanner(lobe, budget).Nodes(inputs[f]);
    first_index[f] = static_cast<int>(plan.levels.size());
    const Profile profile = ResolvedSpecularProfile(scene.profile, lobe, in.opencl);
    for (double x : nodes[f]) {
      PlannedLevel l;
      l.family = lobe;
      l.value = FamilyValue(lobe, x);
      const PlanLobe pl = LobeForValue(lobe, l.value);
      l.size = PlannedSize(pl, budget, in.face, &l.capped);
      l.predicted_error = PredictedLevelError(pl, l.size);
      l.bytes = CubeBytes(l.size, in.pixel);
      l.estimated_ms = EstimateMs(profile, l.size, in.face);
      plan.levels.push_back(l);
    }
  }
  if (plan.levels.size() > static_cast<std::size_t>(kMaxPlannedLevels)) {
    throw EngineError(ErrorCode::kInvalidSpec, "scene.error_budget: " + Short(budget) +
                                                   " needs more than " +
                                                   std::to_string(kMaxPlannedLevels) + " levels");
  }

  // Material mappings.
  for (const SceneMaterial& m : scene.materials) {
    MaterialPlan mp;
    mp.name = m.name;
    mp.lobe = m.lobe;
    const int f = static_cast<int>(m.lobe);
    const FamilyPlanner fp(m.lobe, budget);
    const std::vector<double>& xs = nodes[f];
    if (need_mirror && (m.mirror || (m.lobe == Lobe::kGgx &&
                                     (std::count(m.values.begin(), m.values.end(), 0.0) > 0 ||
                                      (m.range_min && *m.range_min == 0.0))))) {
      mp.mirror_level = mirror_index;
    }
    // What the runtime samples for X = x: the nearest node if it is within budget, else the blend
    // of the two nodes around x.
    const auto map = [&](double x) {
      MaterialValueMapping v;
      v.value = FamilyValue(m.lobe, x);
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < xs.size(); ++k) {
        const double d = fp.Distance(x, xs[k]);
        if (d < best) {
          best = d;
          v.level = first_index[f] + static_cast<int>(k);
        }
      }
      v.distance = best;
      if (best <= budget) return v;
      for (std::size_t k = 0; k + 1 < xs.size(); ++k) {
        if (x >= xs[k] && x <= xs[k + 1]) {
          const double t = (x - xs[k]) / (xs[k + 1] - xs[k]);
          const double d = BlendDistance(fp.At(x), fp.At(xs[k]), fp.At(xs[k + 1]), t);
          if (d < best) {
            v.level = first_index[f] + static_cast<int>(k);
            v.level_b = v.level + 1;
            v.t = t;
            v.distance = d;
            best = d;
          }
        }
      }
      return v;
    };
    for (double value : m.values) {
      if (m.lobe == Lobe::kGgx && value == 0.0) {
        MaterialValueMapping v;
        v.level = mirror_index;
        mp.values.push_back(v);
      } else {
        mp.values.push_back(map(FamilyX(m.lobe, value)));
      }
    }
    if (m.range_min) {
      MaterialRangeMapping r;
      r.min = *m.range_min;
      r.max = *m.range_max;
      double lo = r.min;
      if (m.lobe == Lobe::kGgx && lo == 0.0) {
        r.levels.push_back(mirror_index);
        lo = std::min(r_texel, r.max);
      }
      if (!(m.lobe == Lobe::kGgx && r.max == 0.0)) {
        double xa = FamilyX(m.lobe, lo), xb = FamilyX(m.lobe, r.max);
        if (xa > xb) std::swap(xa, xb);
        for (std::size_t k = 0; k < xs.size(); ++k) {
          const bool inside = xs[k] >= xa && xs[k] <= xb;
          const bool below = k + 1 < xs.size() && xs[k] < xa && xs[k + 1] > xa;
          const bool above = k > 0 && xs[k] > xb && xs[k - 1] < xb;
          if (inside || below || above) r.levels.push_back(first_index[f] + static_cast<int>(k));
        }
        const int checks = kBlendChecks * std::max<int>(1, static_cast<int>(r.levels.size()));
        for (int k = 0; k <= checks; ++k) {
          const double x = xa + (xb - xa) * k / checks;
          r.max_distance = std::max(r.max_distance, map(x).distance);
        }
      }
      mp.range = r;
    }
    plan.materials.push_back(std::move(mp));
  }

  // Diffuse.
  plan.diffuse = scene.diffuse;
  if (scene.diffuse == SceneDiffuse::kSh) plan.sh_order = scene.sh_order;
  if (scene.diffuse == SceneDiffuse::kIrradiance) {
    const PlanLobe cosine{PlanLobe::Kind::kCosine};
    plan.irradiance_size = PlannedSize(cosine, budget, std::min(in.face, kMaxIrradianceSize));
    plan.irradiance_predicted_error = PredictedLevelError(cosine, plan.irradiance_size);
  }

  // LUTs for the models in use.
  bool ggx = false, phong = false;
  for (const SceneMaterial& m : scene.materials) {
    ggx |= m.lobe == Lobe::kGgx;
    phong |= m.lobe != Lobe::kGgx;
  }
  if (ggx) {
    // Measured: BakeDfgLut 128 x 128 takes ~1.5 s on one core of the 2-core machine.
    plan.luts.push_back({"ggx_dfg", kDfgLutSize, kDfgLutSize,
                         std::int64_t{kDfgLutSize} * kDfgLutSize * 3 * 4, 1500.0});
  }
  if (phong) {
    const AmbientBrdfAxes axes;
    plan.luts.push_back({"ambient_brdf", axes.mu_size, 2 * axes.shininess_size,
                         std::int64_t{axes.mu_size} * 2 * axes.shininess_size * 3 * 4, 300.0});
  }

  for (const PlannedLevel& l : plan.levels) {
    plan.bytes += l.bytes;
    plan.estimated_ms += l.estimated_ms;
  }
  if (plan.irradiance_size > 0) {
    plan.bytes += CubeBytes(plan.irradiance_size, in.pixel);
    const Profile p = scene.profile == Profile::kDefault
                          ? (in.opencl ? Profile::kHierarchical : Profile::kReference)
                          : scene.profile;
    plan.estimated_ms += EstimateMs(p, plan.irradiance_size, in.face);
  }
  if (plan.sh_order > 0) {
    plan.bytes += std::int64_t{plan.sh_order} * plan.sh_order * 3 * 4;
    plan.estimated_ms += 1e3 * 6.0 * in.face * in.face * plan.sh_order * plan.sh_order / 2e8;
  }
  for (const PlannedLut& l : plan.luts) {
    plan.bytes += l.bytes;
    plan.estimated_ms += l.estimated_ms;
  }
  return plan;
}

}  // namespace

PlanLobe LobeForValue(Lobe lobe, double value) {
  switch (lobe) {
    case Lobe::kGgx:
      return {PlanLobe::Kind::kGgx, 0.0, value * value};
    case Lobe::kPhong:
      return {PlanLobe::Kind::kPhong, value, 0.0};
    case Lobe::kBlinn:
      return {PlanLobe::Kind::kPhong, BlinnToPhongExponent(value), 0.0};
  }
  return {};
}

double LobeInner(const PlanLobe& a, const PlanLobe& b) {
  return RawInner(a, b) / (RawNorm(a) * RawNorm(b));
}

double LobeDistance(const PlanLobe& a, const PlanLobe& b) {
  // LobeInner of each pair, with each lobe's norm integrated once.
  const double na = RawNorm(a), nb = RawNorm(b);
  const double aa = RawInner(a, a) / (na * na), bb = RawInner(b, b) / (nb * nb);
  const double ab = RawInner(a, b) / (na * nb);
  return std::sqrt(std::max(0.0, aa - 2.0 * ab + bb) / aa);
}

double BlendDistance(const PlanLobe& x, const PlanLobe& a, const PlanLobe& b, double t) {
  const double nx = RawNorm(x), na = RawNorm(a), nb = RawNorm(b);
  const double xx = RawInner(x, x) / (nx * nx), xa = RawInner(x, a) / (nx * na),
               xb = RawInner(x, b) / (nx * nb);
  const double aa = RawInner(a, a) / (na * na), bb = RawInner(b, b) / (nb * nb),
               ab = RawInner(a, b) / (na * nb);
  const double u = 1.0 - t;
  const double d2 = xx - 2.0 * (u * xa + t * xb) + u * u * aa + 2.0 * u * t * ab + t * t * bb;
  return std::sqrt(std::max(0.0, d2) / xx);
}

double PredictedLevelError(const PlanLobe& lobe, int size) {
  // f(rho) = K(atan rho) on the tangent plane of a face centre; derivatives by central
  // differences with a step far below the lobe's scale (relative truncation ~ (delta / w)^2).
  const double w = LobeWidth(lobe);
  const double delta = 1e-3 * std::min(w, 1.0);
  const auto f = [&](double rho) { return KernelAt(lobe, std::atan(std::abs(rho))); };
  const auto num = [&](double rho) {
    const double f0 = f(rho), fp = f(rho + delta), fm = f(rho - delta);
    const double d2 = (fp - 2.0 * f0 + fm) / (delta * delta);
    const double g = (fp - fm) / (2.0 * delta) / rho;
    return rho *
           ((0.75 * d2 * d2 + 0.5 * d2 * g + 0.75 * g * g) / 180.0 + (d2 + g) * (d2 + g) / 36.0);
  };
  const auto den = [&](double rho) { return rho * f(rho) * f(rho); };
  const double upper = 1.0;  // the face: rho = tan(theta) <= 1 along the axes
  const double ratio = IntegrateGeometric(0.25 * std::min(w, 1.0), upper, num) /
                       IntegrateGeometric(0.25 * std::min(w, 1.0), upper, den);
  const double h = 2.0 / size;
  return 0.5 * h * h * std::sqrt(std::max(0.0, ratio));
}

int PlannedSize(const PlanLobe& lobe, double budget, int max_size, bool* capped) {
  int size = std::min(kMinPlannedSize, max_size);
  while (size < max_size && PredictedLevelError(lobe, size) > budget) size *= 2;
  size = std::min(size, max_size);
  if (capped) *capped = PredictedLevelError(lobe, size) > budget;
  return size;
}

ScenePlan PlanScene(const SceneJob& scene, int probe_face_size, PixelType pixel, bool opencl) {
  if (scene.materials.empty()) {
    throw EngineError(ErrorCode::kInvalidSpec, "scene.materials: give at least one material");
  }
  const PlanInputs in{&scene, probe_face_size, pixel, opencl};
  ScenePlan plan = PlanWithBudget(in, scene.error_budget);
  if (!scene.memory_budget_bytes || plan.bytes <= *scene.memory_budget_bytes) return plan;
  // Over the memory budget: the tightest error budget whose plan fits (bisection in log budget;
  // bytes fall as the budget loosens, since sizes and level counts do).
  const std::int64_t cap = *scene.memory_budget_bytes;
  const double loosest = 0.5;
  std::string msg = "scene.memory_budget_bytes: the plan needs " + std::to_string(plan.bytes) +
                    " bytes at error_budget " + Short(scene.error_budget) + ", over " +
                    std::to_string(cap);
  std::int64_t loose_bytes = 0;
  try {
    loose_bytes = PlanWithBudget(in, loosest).bytes;
  } catch (const EngineError&) {
    loose_bytes = std::numeric_limits<std::int64_t>::max();
  }
  if (loose_bytes > cap) {
    msg += "; nothing fits: even error_budget " + Short(loosest) + " needs " +
           std::to_string(loose_bytes) + " bytes";
    if (!plan.levels.empty() && plan.levels.front().mirror) {
      msg += " (the mirror level alone is " + std::to_string(plan.levels.front().bytes) + ")";
    }
  } else {
    double lo = std::log(scene.error_budget), hi = std::log(loosest);
    for (int it = 0; it < 30; ++it) {
      const double mid = 0.5 * (lo + hi);
      bool fits = false;
      try {
        fits = PlanWithBudget(in, std::exp(mid)).bytes <= cap;
      } catch (const EngineError&) {
      }
      (fits ? hi : lo) = mid;
    }
    const ScenePlan fit = PlanWithBudget(in, std::exp(hi));
    msg += "; it fits with error_budget >= " + Short(std::exp(hi)) + " (" +
           std::to_string(fit.bytes) + " bytes)";
  }
  throw EngineError(ErrorCode::kInvalidSpec, msg);
}

std::vector<Job> ExpandPlan(const ScenePlan& plan, const Job& base) {
  std::vector<Job> jobs;
  for (Lobe lobe : {Lobe::kGgx, Lobe::kPhong, Lobe::kBlinn}) {
    SpecularJob s;
    s.lobe = lobe;
    s.profile = plan.profile;
    s.edge_fixup = plan.edge_fixup;
    s.size = plan.probe_face_size;
    for (const PlannedLevel& l : plan.levels) {
      if (l.family != lobe) continue;
      SpecularLevelJob level;
      if (lobe == Lobe::kGgx) level.roughness = l.mirror ? 0.0 : l.value;
      if (lobe == Lobe::kPhong) level.exponent = l.value;
      if (lobe == Lobe::kBlinn) level.shininess = l.value;
      level.size = l.size;
      s.levels.push_back(level);
    }
    if (s.levels.empty()) continue;
    Job j;
    j.input = base.input;
    j.pixel = base.pixel;
    j.specular = std::move(s);
    jobs.push_back(std::move(j));
  }
  if (jobs.empty()) {
    Job j;
    j.input = base.input;
    j.pixel = base.pixel;
    jobs.push_back(std::move(j));
  }
  if (plan.diffuse == SceneDiffuse::kSh) {
    ShJob sh;
    sh.order = plan.sh_order;
    jobs.front().sh = sh;
  } else if (plan.diffuse == SceneDiffuse::kIrradiance) {
    IrradianceJob irr;
    irr.size = plan.irradiance_size;
    irr.profile = plan.profile;
    jobs.front().irradiance = irr;
  }
  return jobs;
}

nlohmann::json PlanJson(const ScenePlan& plan) {
  nlohmann::json levels = nlohmann::json::array();
  for (const PlannedLevel& l : plan.levels) {
    nlohmann::json j = {{"family", l.mirror ? "mirror" : LobeName(l.family)},
                        {"size", l.size},
                        {"bytes", l.bytes},
                        {"predicted_error", l.predicted_error},
                        {"estimated_ms", l.estimated_ms}};
    if (!l.mirror) j[ParamName(l.family)] = l.value;
    if (l.capped) j["capped"] = true;
    levels.push_back(j);
  }
  nlohmann::json materials = nlohmann::json::object();
  for (const MaterialPlan& m : plan.materials) {
    nlohmann::json j = {{"lobe", LobeName(m.lobe)}};
    if (m.mirror_level) j["mirror_level"] = *m.mirror_level;
    nlohmann::json values = nlohmann::json::array();
    for (const MaterialValueMapping& v : m.values) {
      nlohmann::json e = {{ParamName(m.lobe), v.value}, {"distance", v.distance}};
      if (v.level_b < 0) {
        e["level"] = v.level;
      } else {
        e["levels"] = {v.level, v.level_b};
        e["t"] = v.t;
      }
      values.push_back(e);
    }
    if (!values.empty()) j["values"] = values;
    if (m.range) {
      j["range"] = {{"min", m.range->min},
                    {"max", m.range->max},
                    {"levels", m.range->levels},
                    {"max_distance", m.range->max_distance}};
    }
    materials[m.name] = j;
  }
  nlohmann::json luts = nlohmann::json::array();
  for (const PlannedLut& l : plan.luts) {
    luts.push_back({{"model", l.model},
                    {"width", l.width},
                    {"height", l.height},
                    {"bytes", l.bytes},
                    {"estimated_ms", l.estimated_ms}});
  }
  nlohmann::json j = {
      {"error_budget", plan.error_budget},
      {"probe_face_size", plan.probe_face_size},
      {"edge_fixup", EdgeFixupName(plan.edge_fixup)},
      {"levels", levels},
      {"materials", materials},
      {"luts", luts},
      {"bytes", plan.bytes},
      {"estimated_ms", plan.estimated_ms},
      {"runtime_mapping",
       {{"formula",
         "a value x between the nodes x_m < x_{m+1} of its chain samples (1 - t) L_m + t L_{m+1}, "
         "t = (ln u(x) - ln u(x_m)) / (ln u(x_{m+1}) - ln u(x_m)); a listed value samples its "
         "level(s) with weight t on the second"},
        {"constants",
         {{"u_ggx", "roughness"},
          {"u_phong", "exponent + 1"},
          {"u_blinn", "shininess + 1"},
          {"ggx_mirror_roughness", std::sqrt(1.0 / plan.probe_face_size)},
          {"ggx_below_mirror_roughness",
           "t = roughness / ggx_mirror_roughness between the mirror level and the first node"}}}}},
      {"lobe_distance", "|K_a - K_b| / |K_a| on the sphere (normalised L2; engine/planner/plan.h)"},
      {"size_rule",
       "smallest power of two >= 4 whose bilinear point-light error at a face centre is <= "
       "error_budget, at most the probe face size (engine/planner/plan.h)"}};
  switch (plan.diffuse) {
    case SceneDiffuse::kNone:
      j["diffuse"] = {{"type", "none"}};
      break;
    case SceneDiffuse::kSh:
      j["diffuse"] = {{"type", "sh"}, {"order", plan.sh_order}};
      break;
    case SceneDiffuse::kIrradiance:
      j["diffuse"] = {{"type", "irradiance"},
                      {"size", plan.irradiance_size},
                      {"predicted_error", plan.irradiance_predicted_error}};
      break;
  }
  return j;
}

std::string PlanText(const ScenePlan& plan) {
  std::string t;
  char buf[256];
  std::snprintf(buf, sizeof buf, "plan: error budget %s, probe face %d, edge fix-up %s\n",
                Short(plan.error_budget).c_str(), plan.probe_face_size,
                std::string(EdgeFixupName(plan.edge_fixup)).c_str());
  t += buf;
  t += "level  family  value       size  bytes       predicted  est. ms\n";
  for (std::size_t i = 0; i < plan.levels.size(); ++i) {
    const PlannedLevel& l = plan.levels[i];
    std::snprintf(buf, sizeof buf, "%-6zu %-7s %-11s %-5d %-11lld %-10s %.1f%s\n", i,
                  l.mirror ? "mirror" : std::string(LobeName(l.family)).c_str(),
                  l.mirror ? "-" : Short(l.value).c_str(), l.size, static_cast<long long>(l.bytes),
                  Short(l.predicted_error).c_str(), l.estimated_ms,
                  l.capped ? "  (capped at the probe face size)" : "");
    t += buf;
  }
  if (plan.diffuse == SceneDiffuse::kSh) {
    std::snprintf(buf, sizeof buf, "diffuse: sh order %d\n", plan.sh_order);
    t += buf;
  } else if (plan.diffuse == SceneDiffuse::kIrradiance) {
    std::snprintf(buf, sizeof buf, "diffuse: irradiance %d (predicted %s)\n", plan.irradiance_size,
                  Short(plan.irradiance_predicted_error).c_str());
    t += buf;
  } else {
    t += "diffuse: none\n";
  }
  for (const PlannedLut& l : plan.luts) {
    std::snprintf(buf, sizeof buf, "lut: %s %dx%d, %lld bytes\n", l.model.c_str(), l.width,
                  l.height, static_cast<long long>(l.bytes));
    t += buf;
  }
  for (const MaterialPlan& m : plan.materials) {
    t += "material " + m.name + " (" + std::string(LobeName(m.lobe)) + "):";
    if (m.mirror_level) t += " mirror -> level " + std::to_string(*m.mirror_level) + ";";
    for (const MaterialValueMapping& v : m.values) {
      t += " " + Short(v.value) + " -> level " + std::to_string(v.level);
      if (v.level_b >= 0) t += "+" + std::to_string(v.level_b) + " (t " + Short(v.t) + ")";
      t += " (d " + Short(v.distance) + ");";
    }
    if (m.range) {
      t += " range [" + Short(m.range->min) + ", " + Short(m.range->max) + "] -> levels";
      for (int l : m.range->levels) t += " " + std::to_string(l);
      t += " (max d " + Short(m.range->max_distance) + ")";
    }
    t += "\n";
  }
  std::snprintf(buf, sizeof buf, "total: %zu levels, %lld bytes, estimated %.0f ms\n",
                plan.levels.size(), static_cast<long long>(plan.bytes), plan.estimated_ms);
  t += buf;
  return t;
}

void AppendSceneKeyText(const SceneJob& scene, std::string& t) {
  const auto line = [&t](const std::string& k, const std::string& v) { t += k + "=" + v + "\n"; };
  static constexpr const char* kDiffuse[] = {"none", "sh", "irradiance"};
  line("scene.material_count", std::to_string(scene.materials.size()));
  for (std::size_t i = 0; i < scene.materials.size(); ++i) {
    const SceneMaterial& m = scene.materials[i];
    const std::string p = "scene.materials[" + std::to_string(i) + "].";
    line(p + "name", m.name);  // the manifest maps names to levels, so names change the bytes
    line(p + "lobe", std::string(LobeName(m.lobe)));
    std::string values;
    for (double v : m.values) values += (values.empty() ? "" : ",") + ExactNumber(v);
    line(p + "values", values);
    line(p + "range", m.range_min ? ExactNumber(*m.range_min) + "," + ExactNumber(*m.range_max) : "absent");
    line(p + "mirror", m.mirror ? "true" : "false");
  }
  line("scene.diffuse", kDiffuse[static_cast<int>(scene.diffuse)]);
  if (scene.diffuse == SceneDiffuse::kSh) line("scene.sh_order", std::to_string(scene.sh_order));
  line("scene.seamless", scene.seamless ? "true" : "false");
  line("scene.error_budget", ExactNumber(scene.error_budget));
  line("scene.memory_budget_bytes",
       scene.memory_budget_bytes ? std::to_string(*scene.memory_budget_bytes) : "absent");
  line("scene.profile", std::string(ProfileName(scene.profile)));
}

}  // namespace probebake::engine
