#include "engine/pipeline/phong_bake.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <map>
#include <mutex>
#include <numbers>
#include <tuple>

#include "engine/base/errors.h"
#include "engine/math/lod.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/phong_gather.h"
#include "engine/pipeline/budget.h"

namespace probebake::engine {

namespace {

// Documented bound of the brute-force path (bake_stages.cpp; the same test establishes it).
constexpr double kBruteForceBound = 1e-4;
// Where PointLightBound puts its lights on face 0, per axis, in the texels of the light's grid
// of face t: {texel index as a fraction of t, position inside the texel}. They lie in the lower
// half of the face (the profiles share the face's eight symmetries, so the other halves mirror
// them) and inside texels, never on a boundary: the edge texel at its outer rim and its centre,
// then texels out to the centre at their far rim, centre and near rim.
constexpr std::array<std::array<double, 2>, 6> kSpotAxis = {
    {{0.0, 0.02}, {0.0, 0.5}, {0.125, 0.98}, {0.25, 0.5}, {0.375, 0.02}, {0.5, -0.02}}};
// Memoised bounds kept at most (a daemon sees a few level specs; the memo is dropped beyond).
constexpr std::size_t kPointLightMemoMax = 4096;

void CheckDivides(const CubeMap& source, int size, std::size_t index, const char* what) {
  if (size > source.size || source.size % size != 0) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.levels[" + std::to_string(index) + "].size: " + what + " size " +
                          std::to_string(size) + " must divide the probe's face size " +
                          std::to_string(source.size));
  }
}

ErrorEstimate Measure(const LevelFilterContext& ctx, const ReferenceLobe& lobe, const CubeMap& out,
                      const std::vector<glm::dvec3>& directions, double bound,
                      const char* bound_source, int samples = kErrorSamples) {
  ErrorEstimate e;
  e.bound = bound;
  e.bound_source = bound_source;
  const std::vector<std::size_t> texels = ErrorSampleTexels(out.size, samples);
  const std::vector<glm::dvec3> all = directions.empty() ? CubeDirections(out.size) : directions;
  std::vector<glm::dvec3> dirs;
  for (std::size_t t : texels) dirs.push_back(all[t]);
  std::vector<std::array<double, 3>> ref;
  if (ctx.device) {
    e.against = "brute_force: the reference definition in float32 on OpenCL (within 1e-4 of it)";
    ref = opencl::BruteForceAt(*ctx.device, lobe, dirs);
  } else {
    e.against = "reference";
    SourceTexels local;
    const SourceTexels* src = ctx.texels;
    if (!src) {
      local = MakeSourceTexels(ctx.source);
      src = &local;
    }
    for (const glm::dvec3& d : dirs) ref.push_back(ReferenceFilterAt(*src, lobe, d));
  }
  ScoreSampledTexels(out, texels, ref, e);
  return e;
}

CubeMap FromLanes(int size, const std::vector<std::array<double, 3>>& v) {
  CubeMap out(size);
  for (std::size_t t = 0; t < out.TexelCount(); ++t)
    for (int c = 0; c < 3; ++c) out.texels[t * 3 + c] = static_cast<float>(v[t][c]);
  return out;
}

// A cube of face `size` whose texel t is the seamless bilinear read of `cube` at directions[t].
CubeMap SampleCubeAt(const CubeMap& cube, int size, const std::vector<glm::dvec3>& directions) {
  CubeMap out(size);
  for (std::size_t t = 0; t < directions.size(); ++t) {
    const auto v = SampleCubeSeamless(cube, directions[t]);
    for (int c = 0; c < 3; ++c) out.texels[t * 3 + c] = static_cast<float>(v[c]);
  }
  return out;
}

opencl::DeviceSource& Device(const LevelFilterContext& ctx, Profile profile) {
  if (!ctx.device) {
    throw EngineError(ErrorCode::kDevice, "specular.profile: \"" +
                                              std::string(ProfileName(profile)) +
                                              "\" runs on OpenCL, and no OpenCL device is there");
  }
  return *ctx.device;
}

// A budgeted level (job.h IsBudgeted): `gather` with the GGX plan for the spec's budget
// (gather_plan.h GgxPlanForTolerance at the lobe's `alpha`), through BakeForBudget (budget.h).
// `plan_matters` is false where the gather does not use the plan (a Phong lobe of p <
// kPhongDirectBelow is summed directly), so a retry would bake the same bytes.
template <typename Gather>
void BakeLevelForBudget(const LevelFilterContext& ctx, const ReferenceLobe& lobe,
                        const std::vector<glm::dvec3>& dirs, const SpecularJob& spec, double alpha,
                        bool plan_matters, LevelFilterResult& r, Gather gather) {
  const double budget = spec.tolerance.value_or(kDefaultSpecularTolerance);
  double estimate_ms = 0.0;
  r.error_estimate = BakeForBudget(
      budget,
      [&](double tolerance) {
        return opencl::GgxPlanForTolerance(tolerance, alpha, ctx.source.size);
      },
      [&](const opencl::GgxBudgetPlan& a, const opencl::GgxBudgetPlan& b) {
        return !plan_matters ||
               (a.finest_level == b.finest_level && a.options.opening == b.options.opening &&
                a.options.horizon_face == b.options.horizon_face);
      },
      [&](const opencl::GgxBudgetPlan& plan) { r.cube = gather(plan.options); },
      [&](int samples) {
        const auto te = std::chrono::steady_clock::now();
        ErrorEstimate e =
            Measure(ctx, lobe, r.cube, dirs, budget,
                    "specular.tolerance: the spec's error budget (docs/opencl.md)", samples);
        estimate_ms +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - te)
                .count();
        return e;
      });
  r.estimate_ms += estimate_ms;
}

}  // namespace

std::vector<glm::dvec3> SpecularFilterDirections(const SpecularJob& spec, int size) {
  if (spec.profile == Profile::kBentPhong) {
    EdgeFixupOptions options;
    options.bent = kBentPhongOptions;
    return FixupFilterDirections(EdgeFixup::kBent, size, options);
  }
  if (spec.edge_fixup == EdgeFixup::kBent || spec.edge_fixup == EdgeFixup::kWarp)
    return FixupFilterDirections(spec.edge_fixup, size);
  return {};
}

CubeMap GaussianProfileLevel(const CubeMap& source, double p, int size, Executor& executor,
                             const std::vector<glm::dvec3>& directions) {
  const int w = source.size % (2 * size) == 0 ? 2 * size : size;
  const CubeMap base = ReduceTo(source, w);
  // The lobe's variance 1 / p (rad^2 per axis at the face centre), less what the final step adds
  // at a texel centre: the box of the reduction to the level's texels, 1 / (3 N^2) (at W = 2N the
  // same as a bilinear read of the W face there: its boxes plus the taps' spread at phase 1/2).
  // A read at moved directions (bent / warp) adds between 1 / (12 N^2) and that.
  const double last = 1.0 / (3.0 * size * size);
  const double var = p > 0.0 ? std::max(0.0, 1.0 / p - last) : 1e18;
  const double sigma = std::sqrt(var) * w / 2.0;
  // Taps to 4 sigma (the truncated kernel keeps 99.9 % of its variance; 3 sigma would keep 97 %).
  const int radius = static_cast<int>(std::clamp(std::ceil(4.0 * sigma), 0.0, w - 1.0));
  std::vector<double> taps(static_cast<std::size_t>(radius) + 1);
  for (int k = 0; k <= radius; ++k)
    taps[k] = sigma > 0.0 ? std::exp(-0.5 * k * k / (sigma * sigma)) : (k == 0 ? 1.0 : 0.0);
  // Normalised convolution with the texels' solid angles: blur(L Omega) / blur(Omega), both
  // separable, taps beyond the face dropped (per face: the profile's seams stay). Weighting by
  // Omega removes the talk's "error in Dw"; dropping the outside taps keeps an edge texel from
  // counting several times.
  const std::vector<double> omega = FaceSolidAngles(w);
  const std::size_t face_texels = static_cast<std::size_t>(w) * w;
  CubeMap out(w);
  std::vector<double> a(face_texels * 4), b(a.size());  // one face, RGB Omega and Omega
  for (int f = 0; f < 6; ++f) {
    const float* face = &base.texels[f * face_texels * 3];
    // A face that is zero stays zero (PointLightBound lights one face).
    if (std::all_of(face, face + face_texels * 3, [](float v) { return v == 0.0f; })) continue;
    for (std::size_t t = 0; t < face_texels; ++t) {
      for (int c = 0; c < 3; ++c) a[t * 4 + c] = face[t * 3 + c] * omega[t];
      a[t * 4 + 3] = omega[t];
    }
    const auto pass = [&](const std::vector<double>& in, std::vector<double>& dst, bool along_i) {
      executor.ParallelFor(static_cast<std::size_t>(w), 4, [&](std::size_t lo, std::size_t hi) {
        for (std::size_t line = lo; line < hi; ++line) {
          const auto at = [&](int x) { return (along_i ? line * w + x : x * w + line) * 4; };
          for (int x = 0; x < w; ++x) {
            double acc[4] = {0, 0, 0, 0};
            for (int y = std::max(0, x - radius); y <= std::min(w - 1, x + radius); ++y) {
              const double t = taps[static_cast<std::size_t>(std::abs(y - x))];
              const double* src = &in[at(y)];
              for (int c = 0; c < 4; ++c) acc[c] += t * src[c];
            }
            double* o = &dst[at(x)];
            for (int c = 0; c < 4; ++c) o[c] = acc[c];
          }
        }
      });
    };
    pass(a, b, true);
    pass(b, a, false);
    float* o = &out.texels[f * face_texels * 3];
    for (std::size_t t = 0; t < face_texels; ++t)
      for (int c = 0; c < 3; ++c) o[t * 3 + c] = static_cast<float>(a[t * 4 + c] / a[t * 4 + 3]);
  }
  if (directions.empty()) return ReduceTo(out, size);
  return SampleCubeAt(out, size, directions);
}

CubeMap BoxProfileLevel(const CubeMap& source, double p, int size,
                        const std::vector<glm::dvec3>& directions) {
  // The box mips that can be read at this size: the level's own reduction, then halvings of it.
  std::vector<CubeMap> mips;
  mips.push_back(ReduceTo(source, size));
  while (mips.back().size % 2 == 0) mips.push_back(ReduceTo(mips.back(), mips.back().size / 2));
  const std::vector<glm::dvec3> dirs = directions.empty() ? CubeDirections(size) : directions;
  // The per-axis variance (face units, = rad^2 at the face centre) of the kernel a texel gets from
  // mip m read bilinearly at its direction is the texels' boxes, (2 / m)^2 / 12, plus the two
  // taps' spread at the read's phase f per axis, f (1 - f) (2 / m)^2; averaged over the level's
  // texels (one blend weight for the whole level: per-texel weights would follow the phase and
  // ripple with the period of the coarser mip). Non-decreasing in the mip: the box alone
  // quadruples per halving, the spread is at most (2 / m)^2 / 4.
  std::vector<double> variance;
  for (const CubeMap& mip : mips) {
    const int m = mip.size;
    const auto spread_at = [m](double c) {
      const double x = (c + 1.0) * 0.5 * m - 0.5;
      const double f = x - std::floor(x);
      return f * (1.0 - f);
    };
    double spread = 0.0;  // mean over the texels of the per-axis f (1 - f)
    if (directions.empty()) {
      // Texel centres: the phase repeats every size / m texels along each axis, alike on every
      // face and both axes.
      const int r = size / m;
      for (int i = 0; i < r; ++i) spread += spread_at(2.0 * (i + 0.5) / size - 1.0) / r;
    } else {
      for (const glm::dvec3& d : dirs) {
        const FaceCoords fc = VectorToFaceCoords(d);
        spread += 0.5 * (spread_at(fc.sc) + spread_at(fc.tc));
      }
      spread /= static_cast<double>(dirs.size());
    }
    variance.push_back(4.0 / (static_cast<double>(m) * m) * (1.0 / 12.0 + spread));
  }
  const auto read = [&](std::size_t k) {
    if (k == 0 && directions.empty()) return mips[0];  // its texels at their own centres
    return SampleCubeAt(mips[k], size, dirs);
  };
  const double target = p > 0.0 ? 1.0 / p : std::numeric_limits<double>::infinity();
  std::size_t k = 0;
  while (k + 1 < mips.size() && variance[k + 1] <= target) ++k;
  CubeMap out = read(k);
  if (k + 1 == mips.size() || target <= variance[k]) return out;
  // Blend with the next mip so that the mixture's variance is 1 / p (a mixture of two kernels
  // centred on the same point has the weighted sum of their variances).
  const double wc = std::min(1.0, (target - variance[k]) / (variance[k + 1] - variance[k]));
  const CubeMap coarse = read(k + 1);
  for (std::size_t t = 0; t < out.texels.size(); ++t) {
    out.texels[t] = static_cast<float>((1.0 - wc) * out.texels[t] + wc * coarse.texels[t]);
  }
  return out;
}

double PointLightBound(Profile profile, double p, int size, int source_size, EdgeFixup fixup,
                       Executor& executor) {
  if (profile != Profile::kBox && profile != Profile::kGaussian) {
    throw EngineError(ErrorCode::kInternal, "PointLightBound: box or gaussian only");
  }
  // The finest resolution the profile reads (a light inside one of its texels is reduced to
  // that texel whatever the source size): the level itself (box), the blur's face W (gaussian).
  const int t = profile == Profile::kGaussian && source_size % (2 * size) == 0 ? 2 * size : size;
  // Only bent / warp change what the bound sees (blend / blend2 act after it).
  const bool moves = fixup == EdgeFixup::kBent || fixup == EdgeFixup::kWarp;
  // A pure function of its arguments, asked again for every bake of the same level: memoised.
  using Key = std::tuple<Profile, double, int, int, EdgeFixup>;
  static std::mutex memo_mutex;
  static std::map<Key, double> memo;
  const Key key{profile, p, size, t, moves ? fixup : EdgeFixup::kNone};
  {
    const std::lock_guard lock(memo_mutex);
    if (const auto it = memo.find(key); it != memo.end()) return it->second;
  }
  const std::vector<glm::dvec3> directions =
      moves ? FixupFilterDirections(fixup, size) : std::vector<glm::dvec3>{};
  const double norm = (p + 1.0) / (2.0 * std::numbers::pi);
  const std::vector<glm::dvec3> out_dirs = directions.empty() ? CubeDirections(size) : directions;
  double worst = 0.0;
  // Per axis: the texel and the light's position in face fractions (u in (0, 1/2]).
  std::vector<std::pair<int, double>> axis;
  for (const auto& [index, inside] : kSpotAxis) {
    // The texel at that fraction of the face; a negative position is the near rim of the texel
    // before it (so the centre of the face is approached from both sides).
    int i = std::min(t - 1, static_cast<int>(index * t));
    double at = inside;
    if (at < 0.0) {
      if (i == 0) continue;
      --i;
      at += 1.0;
    }
    const std::pair<int, double> spot{i, (i + at) / t};
    if (std::find(axis.begin(), axis.end(), spot) == axis.end()) axis.push_back(spot);
  }
  std::vector<std::pair<std::size_t, std::size_t>> spots;  // (u, v) with u <= v
  for (std::size_t a = 0; a < axis.size(); ++a)
    for (std::size_t b = a; b < axis.size(); ++b) spots.emplace_back(a, b);
  const auto spot_error = [&](std::size_t n, Executor& inner) {
    const auto [i, u] = axis[spots[n].first];
    const auto [j, v] = axis[spots[n].second];
    // The light at the spot; the profile sees it in the texel that holds it (its reduction of
    // any finer source puts it there).
    const glm::dvec3 l = glm::normalize(FaceCoordsToVector(0, 2.0 * u - 1.0, 2.0 * v - 1.0));
    CubeMap light(t);
    const float radiance = static_cast<float>(1.0 / TexelSolidAngle(i, j, t));
    for (int c = 0; c < 3; ++c) light.Texel(0, i, j)[c] = radiance;
    const CubeMap out = profile == Profile::kBox
                            ? BoxProfileLevel(light, p, size, directions)
                            : GaussianProfileLevel(light, p, size, inner, directions);
    double e2 = 0.0, r2 = 0.0;
    for (std::size_t k = 0; k < out_dirs.size(); ++k) {
      const double c = glm::dot(out_dirs[k], l);
      const double ref = c > 0.0 ? norm * std::pow(c, p) : 0.0;
      const double d = out.texels[k * 3] - ref;
      e2 += d * d;
      r2 += ref * ref;
    }
    return r2 > 0.0 ? std::sqrt(e2 / r2) : 0.0;
  };
  std::vector<double> errors(spots.size(), 0.0);
  if (profile == Profile::kBox) {
    // Box levels are serial: the spots run side by side.
    executor.ParallelFor(spots.size(), 1, [&](std::size_t lo, std::size_t hi) {
      for (std::size_t n = lo; n < hi; ++n) errors[n] = spot_error(n, executor);
    });
  } else {
    for (std::size_t n = 0; n < spots.size(); ++n) errors[n] = spot_error(n, executor);
  }
  for (double e : errors) worst = std::max(worst, e);
  const std::lock_guard lock(memo_mutex);
  if (memo.size() >= kPointLightMemoMax) memo.clear();
  memo.emplace(key, worst);
  return worst;
}

LevelFilterResult FilterSpecularLevel(const SpecularJob& spec, const SpecularLevelJob& level,
                                      const LevelFilterContext& ctx) {
  LevelFilterResult r;
  const int size = *level.size;
  const LevelKernel& k = level.kernel;
  const std::vector<glm::dvec3> dirs = SpecularFilterDirections(spec, size);
  if (k.type == LevelKernel::Type::kMirror) {
    CheckDivides(ctx.source, size, ctx.index, "a mirror level's");
    r.cube = ReduceTo(ctx.source, size);
    // bent / warp: the source at the moved directions (seamless bilinear).
    if (!dirs.empty()) r.cube = SampleCubeAt(r.cube, size, dirs);
    ApplyEdgeFixup(r.cube, spec.edge_fixup);
    return r;
  }
  const ReferenceLobe lobe = LobeForLevel(k);
  switch (spec.profile) {
    case Profile::kReference: {
      if (!ctx.texels) throw EngineError(ErrorCode::kInternal, "reference level without texels");
      EdgeFixupOptions options;
      r.cube = ReferenceFilterCubeWithFixup(*ctx.texels, lobe, size, spec.edge_fixup, options,
                                            ctx.executor, ctx.control, "specular", ctx.stage,
                                            ctx.stages);
      return r;  // ApplyEdgeFixup done by ReferenceFilterCubeWithFixup
    }
    case Profile::kBruteForce: {
      opencl::DeviceSource& device = Device(ctx, spec.profile);
      if (dirs.empty()) {
        r.cube = opencl::BruteForceCube(device, lobe, size, ctx.control);
      } else {
        r.cube = FromLanes(size, opencl::BruteForceAt(device, lobe, dirs));
      }
      ErrorEstimate e;
      e.against = "reference";
      e.bound = kBruteForceBound;
      e.bound_source = "tests/unit/opencl_brute_force_test.cpp";
      r.error_estimate = e;
      break;
    }
    case Profile::kHierarchical: {
      opencl::DeviceSource& device = Device(ctx, spec.profile);
      BakeLevelForBudget(
          ctx, lobe, dirs, spec, k.alpha, true, r, [&](const opencl::GgxPlanOptions& plan) {
            return dirs.empty()
                       ? opencl::GgxGather(device, k.alpha, size, plan, ctx.control)
                       : opencl::GgxGatherAt(device, k.alpha, size, dirs, plan, ctx.control);
          });
      break;
    }
    case Profile::kPhong:
    case Profile::kBentPhong: {
      // The pyramid plan of the lobe's GGX equivalent (PhongPlanAlpha) for the budget.
      opencl::DeviceSource& device = Device(ctx, spec.profile);
      opencl::PhongGatherOptions options;
      options.cutoff_epsilon = spec.cutoff_epsilon.value_or(kDefaultPhongCutoffEpsilon);
      BakeLevelForBudget(
          ctx, lobe, dirs, spec, opencl::PhongPlanAlpha(k.exponent),
          k.exponent >= opencl::kPhongDirectBelow, r, [&](const opencl::GgxPlanOptions& plan) {
            options.plan = plan;
            return opencl::PhongGather(device, k.exponent, size, dirs, options, ctx.control);
          });
      break;
    }
    case Profile::kBox:
    case Profile::kGaussian: {
      const bool box = spec.profile == Profile::kBox;
      CheckDivides(ctx.source, size, ctx.index, box ? "a box level's" : "a gaussian level's");
      r.cube = box ? BoxProfileLevel(ctx.source, k.exponent, size, dirs)
                   : GaussianProfileLevel(ctx.source, k.exponent, size, ctx.executor, dirs);
      const double bound = PointLightBound(spec.profile, k.exponent, size, ctx.source.size,
                                           spec.edge_fixup, ctx.executor);
      r.error_estimate =
          Measure(ctx, lobe, r.cube, dirs, bound,
                  "this level's point-light worst case (phong_bake.h PointLightBound)");
      break;
    }
    case Profile::kDefault:
      throw EngineError(ErrorCode::kInternal, "FilterSpecularLevel: unresolved profile");
  }
  ApplyEdgeFixup(r.cube, spec.edge_fixup);
  return r;
}

}  // namespace probebake::engine
