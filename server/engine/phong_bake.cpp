#include "engine/phong_bake.h"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>

#include "engine/errors.h"
#include "engine/lod.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/phong_gather.h"

namespace probebake::engine {

namespace {

// Output texels per approximate level measured for error_estimate (as bake.cpp's OpenCL levels).
constexpr int kErrorSamples = 32;
// Documented bounds of the GGX and brute-force paths (bake.cpp; the same tests establish them).
constexpr double kHierarchicalGgxBound = 5e-3;
constexpr double kBruteForceBound = 1e-4;

bool MovesDirections(const SpecularJob& spec) {
  return spec.profile == Profile::kBentPhong || spec.edge_fixup == EdgeFixup::kBent ||
         spec.edge_fixup == EdgeFixup::kWarp;
}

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
                      const char* bound_source) {
  ErrorEstimate e;
  e.bound = bound;
  e.bound_source = bound_source;
  const std::vector<std::size_t> texels = ErrorSampleTexels(out.size, kErrorSamples);
  const std::vector<glm::dvec3> all =
      directions.empty() ? CubeDirections(out.size) : directions;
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

opencl::DeviceSource& Device(const LevelFilterContext& ctx, Profile profile) {
  if (!ctx.device) {
    throw EngineError(ErrorCode::kDevice, "specular.profile: \"" +
                                              std::string(ProfileName(profile)) +
                                              "\" runs on OpenCL, and no OpenCL device is there");
  }
  return *ctx.device;
}

}  // namespace

bool HandlesSpecularLevel(const SpecularJob& spec) {
  return IsPhongFamily(spec.profile) || spec.edge_fixup != EdgeFixup::kNone;
}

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

CubeMap GaussianProfileLevel(const CubeMap& source, double p, int size, Executor& executor) {
  const int w = source.size % (2 * size) == 0 ? 2 * size : size;
  const CubeMap base = ReduceTo(source, w);
  // Lobe standard deviation 1 / sqrt(p) rad over a texel of 2 / W rad at the face centre.
  const double sigma = p > 0.0 ? w / (2.0 * std::sqrt(p)) : 1e9;
  const int radius = std::clamp(static_cast<int>(std::ceil(3.0 * sigma)), 0, w - 1);
  std::vector<double> taps(static_cast<std::size_t>(radius) + 1);
  for (int k = 0; k <= radius; ++k) taps[k] = std::exp(-0.5 * k * k / (sigma * sigma));
  CubeMap tmp(w), out(w);
  // Rows then columns; taps outside the face are clamped to the edge texel (per face: seams).
  const auto pass = [&](const CubeMap& in, CubeMap& dst, bool along_i) {
    executor.ParallelFor(std::size_t{6} * w, 4, [&](std::size_t lo, std::size_t hi) {
      for (std::size_t row = lo; row < hi; ++row) {
        const int f = static_cast<int>(row / w), line = static_cast<int>(row % w);
        for (int x = 0; x < w; ++x) {
          double acc[3] = {0, 0, 0}, wsum = 0.0;
          for (int k = -radius; k <= radius; ++k) {
            const int y = std::clamp(x + k, 0, w - 1);
            const double t = taps[static_cast<std::size_t>(std::abs(k))];
            const float* s = along_i ? in.Texel(f, y, line) : in.Texel(f, line, y);
            for (int c = 0; c < 3; ++c) acc[c] += t * s[c];
            wsum += t;
          }
          float* o = along_i ? dst.Texel(f, x, line) : dst.Texel(f, line, x);
          for (int c = 0; c < 3; ++c) o[c] = static_cast<float>(acc[c] / wsum);
        }
      }
    });
  };
  pass(base, tmp, true);
  pass(tmp, out, false);
  return ReduceTo(out, size);
}

LevelFilterResult FilterSpecularLevel(const SpecularJob& spec, const SpecularLevelJob& level,
                                      const LevelFilterContext& ctx) {
  LevelFilterResult r;
  const int size = *level.size;
  const LevelKernel& k = level.kernel;
  if (k.type == LevelKernel::Type::kMirror) {
    CheckDivides(ctx.source, size, ctx.index, "a mirror level's");
    r.cube = ReduceTo(ctx.source, size);
    ApplyEdgeFixup(r.cube, spec.edge_fixup);
    return r;
  }
  const ReferenceLobe lobe = LobeForLevel(k);
  const std::vector<glm::dvec3> dirs = SpecularFilterDirections(spec, size);
  if (MovesDirections(spec) && (spec.profile == Profile::kBox || spec.profile == Profile::kGaussian)) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.edge_fixup: \"" + std::string(EdgeFixupName(spec.edge_fixup)) +
                          "\" moves output directions, which the \"" +
                          std::string(ProfileName(spec.profile)) +
                          "\" profile cannot (use none, blend or blend2)");
  }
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
      const opencl::GgxPlanOptions options;
      r.cube = dirs.empty()
                   ? opencl::GgxGather(device, k.alpha, size, options, ctx.control)
                   : opencl::GgxGatherAt(device, k.alpha, size, dirs, options, ctx.control);
      r.error_estimate = Measure(ctx, lobe, r.cube, dirs, kHierarchicalGgxBound,
                                 "tests/unit/opencl_ggx_test.cpp, bench/");
      break;
    }
    case Profile::kPhong:
    case Profile::kBentPhong: {
      opencl::DeviceSource& device = Device(ctx, spec.profile);
      opencl::PhongGatherOptions options;
      options.cutoff_epsilon = spec.cutoff_epsilon.value_or(kDefaultPhongCutoffEpsilon);
      r.cube = opencl::PhongGather(device, k.exponent, size, dirs, options, ctx.control);
      r.error_estimate = Measure(ctx, lobe, r.cube, dirs, kPhongProfileBound,
                                 "tests/unit/opencl_phong_test.cpp, docs/phong.md");
      break;
    }
    case Profile::kBox:
      CheckDivides(ctx.source, size, ctx.index, "a box level's");
      r.cube = ReduceTo(ctx.source, size);
      r.error_estimate = Measure(ctx, lobe, r.cube, dirs, kBoxProfileBound,
                                 "tests/unit/phong_profiles_test.cpp, docs/phong.md");
      break;
    case Profile::kGaussian:
      CheckDivides(ctx.source, size, ctx.index, "a gaussian level's");
      r.cube = GaussianProfileLevel(ctx.source, k.exponent, size, ctx.executor);
      r.error_estimate = Measure(ctx, lobe, r.cube, dirs, kGaussianProfileBound,
                                 "tests/unit/phong_profiles_test.cpp, docs/phong.md");
      break;
    case Profile::kDefault:
      throw EngineError(ErrorCode::kInternal, "FilterSpecularLevel: unresolved profile");
  }
  ApplyEdgeFixup(r.cube, spec.edge_fixup);
  return r;
}

nlohmann::json SpecularLodManifest(const SpecularJob& spec,
                                   const std::vector<SpecularLevelResult>& levels) {
  const int m = static_cast<int>(levels.size());
  if (m == 0) return nlohmann::json::object();
  if (spec.lobe == Lobe::kGgx) {
    GgxLod lod;
    lod.level_count = m;
    return lod.ToManifest();
  }
  std::vector<double> p;
  bool chain = m >= 2;
  for (int i = 0; i < m; ++i) {
    p.push_back(levels[i].kernel.exponent);
    if (i > 0) {
      chain = chain && levels[i].cube.size * 2 == levels[i - 1].cube.size && p[i] < p[i - 1];
    }
    chain = chain && p[i] > 0.0;
  }
  const int top = levels[0].cube.size;
  if (chain) {
    const bool box = spec.profile == Profile::kBox;
    const std::vector<double> fit_p = box ? BoxChainExponents(top, m) : p;
    nlohmann::json j = FitResolutionMatchedLod(top, fit_p, !box).ToManifest();
    j["fit"] = box ? "box chain, p_m = N_m^2 (variance-matched, bilinear included)"
                   : "the levels' exponents, widened by bilinear reconstruction";
    return j;
  }
  nlohmann::json table = nlohmann::json::array();
  for (int i = 0; i < m; ++i) {
    nlohmann::json e = {{"level", i}, {"size", levels[i].cube.size}, {"exponent", p[i]}};
    if (levels[i].kernel.shininess) e["shininess"] = *levels[i].kernel.shininess;
    table.push_back(e);
  }
  return {{"formula",
           "table: level i holds the Phong exponent levels[i].exponent (the levels do not form a "
           "halving chain of decreasing exponents, so no fitted mapping)"},
          {"constants", {{"level_count", m}, {"levels", table}}}};
}

}  // namespace probebake::engine
