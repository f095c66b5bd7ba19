#include "engine/bake.h"

#include <chrono>
#include <cstdio>
#include <fstream>

#include "engine/containers/containers.h"
#include "engine/digest.h"
#include "engine/errors.h"
#include "engine/image.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "engine/plan_bake.h"
#include "engine/phong_bake.h"
#include "engine/reference.h"

namespace probebake::engine {

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string Num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

CubeMap MirrorLevel(const CubeMap& source, int size, std::size_t index) {
  if (size > source.size || source.size % size != 0) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.levels[" + std::to_string(index) + "].size: a mirror level's size " +
                          std::to_string(size) + " must divide the probe's face size " +
                          std::to_string(source.size));
  }
  return ReduceTo(source, size);
}

}  // namespace

std::string CanonicalKeyText(const Job& job, const std::string& probe_digest,
                             const EngineIdentity& identity) {
  // One "field=value" line per field, in this fixed order; numbers as %.17g (round-trips a
  // double exactly). The job is encoded as requested: every default that does not depend on the
  // probe is filled in here (profiles from the device, the SH window width), a default that does
  // depend on it (face and level sizes) is encoded as "auto", which the probe digest decides.
  // Fields that cannot change this bake are left out: the window width without a window, the
  // level parameters of other lobes, and every field of an output that is not asked for.
  const bool opencl = !identity.kernel_digest.empty();
  const auto size_or_auto = [](const std::optional<int>& v) {
    return v ? std::to_string(*v) : std::string("auto");
  };
  const auto opt_num = [](const std::optional<double>& v) { return v ? Num(*v) : "absent"; };
  std::string t = "probebake.key/2\n";
  const auto line = [&t](const std::string& k, const std::string& v) { t += k + "=" + v + "\n"; };
  line("probe", probe_digest);
  line("engine", identity.engine_version);
  line("kernels", identity.kernel_digest);
  line("build_options", identity.build_options);
  line("device", identity.device);
  line("driver", identity.driver);
  line("input.layout", std::string(LayoutName(job.input.layout)));
  line("input.face_size", size_or_auto(job.input.face_size));
  line("input.rotation_deg", Num(job.input.rotation_deg));
  line("input.sanitize", std::string(SanitizePolicyName(job.input.sanitize)));
  line("input.max_value", Num(job.input.max_value));
  line("pixel", std::string(PixelTypeName(job.pixel)));
  if (job.irradiance) {
    Profile profile = job.irradiance->profile;
    if (profile == Profile::kDefault) profile = opencl ? Profile::kHierarchical : Profile::kReference;
    line("irradiance.size", std::to_string(job.irradiance->size));
    line("irradiance.profile", std::string(ProfileName(profile)));
  }
  if (job.sh) {
    line("sh.order", std::to_string(job.sh->order));
    line("sh.window", std::string(ShWindowName(job.sh->window)));
    if (job.sh->window != ShWindow::kNone)
      line("sh.window_width", Num(job.sh->window_width.value_or(job.sh->order)));
  }
  if (job.specular) {
    const SpecularJob& s = *job.specular;
    Profile profile = s.profile;
    if (profile == Profile::kDefault) profile = DefaultSpecularProfile(s.lobe, opencl);
    line("specular.lobe", std::string(LobeName(s.lobe)));
    line("specular.profile", std::string(ProfileName(profile)));
    line("specular.edge_fixup", std::string(EdgeFixupName(s.edge_fixup)));
    line("specular.size", size_or_auto(s.size));
    if (profile == Profile::kPhong || profile == Profile::kBentPhong)
      line("specular.cutoff_epsilon", Num(s.cutoff_epsilon.value_or(kDefaultPhongCutoffEpsilon)));
    line("specular.level_count", std::to_string(s.levels.size()));
    for (std::size_t i = 0; i < s.levels.size(); ++i) {
      const SpecularLevelJob& l = s.levels[i];
      const std::string p = "specular.levels[" + std::to_string(i) + "].";
      line(p + "size", size_or_auto(l.size));
      switch (s.lobe) {
        case Lobe::kGgx: line(p + "roughness", opt_num(l.roughness)); break;
        case Lobe::kPhong: line(p + "exponent", opt_num(l.exponent)); break;
        case Lobe::kBlinn: line(p + "shininess", opt_num(l.shininess)); break;
      }
    }
  }
  t += OutputsKeyText(job.outputs);  // containers/containers.h
  if (job.preview) t += PreviewKeyText(*job.preview);  // engine/preview_job.h
  if (job.scene) AppendSceneKeyText(*job.scene, t);  // engine/plan.h
  return t;
}

EngineIdentity IdentityFor(const opencl::Runtime* runtime) {
  EngineIdentity id;
  if (!runtime) return id;
  id.kernel_digest = std::string(runtime->kernel_digest());
  id.build_options = runtime->build_options();
  id.device = runtime->device_name();
  id.driver = runtime->driver_version();
  return id;
}

namespace {

// Parameters of the OpenCL profiles: the measured defaults (docs/opencl.md). They decide output
// bytes, so they are constants of the engine version, not per-bake options.
struct OpenClOptions {
  opencl::GgxPlanOptions ggx;
  opencl::IrradiancePlanOptions irradiance;
  int error_samples = 32;  // texels per approximate output measured against brute_force
};

// Documented bounds of the OpenCL profiles (README, "Profiles"; each is the limit a unit test
// enforces on the probes and the hard cases, and the benchmark measures on 256-face probes).
constexpr double kHierarchicalGgxBound = 5e-3;
constexpr double kHierarchicalIrradianceBound = 1e-3;
constexpr double kBruteForceBound = 1e-4;
constexpr double kShBound = 1e-6;

// `count` output texels spread over the cube by a fixed generator (the same for every bake of
// the same size, so the manifest is reproducible).
// Measures `out` against the float32 brute force (the reference definition, which matches the
// float64 reference to kBruteForceBound) on sampled texels.
ErrorEstimate MeasureAgainstBruteForce(opencl::DeviceSource& device, const ReferenceLobe& lobe,
                                       const CubeMap& out, int samples, double bound,
                                       const char* bound_source) {
  ErrorEstimate e;
  e.against = "brute_force: the reference definition in float32 on OpenCL (within 1e-4 of it)";
  e.bound = bound;
  e.bound_source = bound_source;
  if (samples <= 0) return e;
  const std::vector<std::size_t> texels = ErrorSampleTexels(out.size, samples);
  const std::vector<glm::dvec3> all = CubeDirections(out.size);
  std::vector<glm::dvec3> dirs;
  for (std::size_t t : texels) dirs.push_back(all[t]);
  ScoreSampledTexels(out, texels, opencl::BruteForceAt(device, lobe, dirs), e);
  return e;
}

ErrorEstimate StaticEstimate(const char* metric, double bound, const char* against,
                             const char* source) {
  ErrorEstimate e;
  e.metric = metric;
  e.bound = bound;
  e.against = against;
  e.bound_source = source;
  return e;
}

}  // namespace

BakeResult Bake(const Probe& probe, Job job, EngineContext& context, JobControl& control) {
  if (job.scene) return BakeScene(probe, std::move(job), context, control);  // engine/plan_bake.h
  Executor& executor = context.executor;
  const EngineIdentity& identity = context.identity;
  // The key encodes the job as requested (before the probe's defaults are filled in), so a cache
  // can compute it from the input bytes without decoding the probe.
  const std::string key = Sha256Hex(CanonicalKeyText(job, probe.digest, identity));
  Resolve(job, probe.cube.size, context.opencl != nullptr);
  BakeResult result;
  result.probe_digest = probe.digest;
  result.layout = probe.layout;
  result.probe_width = probe.width;
  result.probe_height = probe.height;
  result.face_size = probe.cube.size;
  result.sanitized = probe.sanitized;
  result.key = key;

  const int stages = StageCount(job);
  int stage = 0;
  control.Check();
  auto t0 = Clock::now();
  // The CPU reference's float64 texel arrays, only when a reference output needs them.
  bool specular_filtered = false;
  if (job.specular) {
    for (const SpecularLevelJob& l : job.specular->levels)
      specular_filtered |= l.kernel.type != LevelKernel::Type::kMirror;
  }
  const bool reference =
      (job.irradiance && job.irradiance->profile == Profile::kReference) ||
      (job.specular && specular_filtered && job.specular->profile == Profile::kReference) ||
      (job.sh && !context.opencl);
  SourceTexels source;
  if (reference) source = MakeSourceTexels(probe.cube);
  const OpenClOptions cl;
  std::optional<opencl::DeviceSource> device;
  if (context.opencl &&
      (job.sh || (job.irradiance && NeedsOpenCl(job.irradiance->profile)) ||
       (job.specular && specular_filtered && NeedsOpenCl(job.specular->profile)))) {
    const bool irradiance = job.irradiance && job.irradiance->profile == Profile::kHierarchical;
    device.emplace(*context.opencl, probe.cube, executor,
                   irradiance ? cl.irradiance.terminator_face : 0);
  }
  result.timings_ms["prepare"] = MsSince(t0);
  double estimate_ms = 0.0;

  if (job.irradiance) {
    t0 = Clock::now();
    ++stage;
    control.Progress("irradiance", stage, stages, 0.0);
    const ReferenceLobe lobe{ReferenceKernel::kCosine};
    const int size = job.irradiance->size;
    switch (job.irradiance->profile) {
      case Profile::kHierarchical: {
        result.irradiance = opencl::IrradianceGather(*device, size, cl.irradiance, control);
        const auto te = Clock::now();
        result.irradiance_error =
            MeasureAgainstBruteForce(*device, lobe, *result.irradiance, cl.error_samples,
                                     kHierarchicalIrradianceBound, "tests/unit/opencl_irradiance_test.cpp");
        estimate_ms += MsSince(te);
        break;
      }
      case Profile::kBruteForce:
        result.irradiance = opencl::BruteForceCube(*device, lobe, size, control);
        result.irradiance_error = StaticEstimate("relative_rms", kBruteForceBound, "reference",
                                                 "tests/unit/opencl_brute_force_test.cpp");
        break;
      default:
        result.irradiance = ReferenceFilterCube(source, lobe, size, executor, control, "irradiance",
                                                stage, stages);
        break;
    }
    result.timings_ms["irradiance"] = MsSince(t0);
  }
  if (job.sh) {
    t0 = Clock::now();
    ++stage;
    control.Progress("sh", stage, stages, 0.0);
    ShCoefficients sh;
    if (device) {
      sh = opencl::ShProject(*device, job.sh->order);
      result.sh_error = StaticEstimate("max_abs_error_over_L00", kShBound, "reference",
                                       "tests/unit/opencl_sh_test.cpp");
    } else {
      sh = ReferenceShProject(source, job.sh->order, executor);
    }
    const double width = job.sh->window_width.value_or(job.sh->order);
    for (int l = 0; l < sh.order; ++l) {
      const double w = ShWindowFactor(job.sh->window, width, l);
      for (int m = -l; m <= l; ++m)
        for (double& v : sh.c[l * (l + 1) + m]) v *= w;
    }
    result.sh = std::move(sh);
    result.timings_ms["sh"] = MsSince(t0);
  }
  if (job.specular) {
    t0 = Clock::now();
    for (std::size_t i = 0; i < job.specular->levels.size(); ++i) {
      const SpecularLevelJob& level = job.specular->levels[i];
      ++stage;
      control.Check();
      control.Progress("specular", stage, stages, 0.0);
      SpecularLevelResult lr;
      lr.kernel = level.kernel;
      const ReferenceLobe lobe = LobeForLevel(level.kernel);
      if (HandlesSpecularLevel(*job.specular)) {  // phong_bake.h
        const LevelFilterContext lc{probe.cube, reference ? &source : nullptr,
                                    device ? &*device : nullptr, executor, control, stage, stages,
                                    i};
        LevelFilterResult fr = FilterSpecularLevel(*job.specular, level, lc);
        lr.cube = std::move(fr.cube);
        lr.error_estimate = std::move(fr.error_estimate);
      } else if (level.kernel.type == LevelKernel::Type::kMirror) {
        lr.cube = MirrorLevel(probe.cube, *level.size, i);
      } else if (job.specular->profile == Profile::kHierarchical) {
        lr.cube = opencl::GgxGather(*device, level.kernel.alpha, *level.size, cl.ggx, control);
        const auto te = Clock::now();
        lr.error_estimate = MeasureAgainstBruteForce(*device, lobe, lr.cube, cl.error_samples,
                                                     kHierarchicalGgxBound,
                                                     "tests/unit/opencl_ggx_test.cpp, bench/");
        estimate_ms += MsSince(te);
      } else if (job.specular->profile == Profile::kBruteForce) {
        lr.cube = opencl::BruteForceCube(*device, lobe, *level.size, control);
        lr.error_estimate = StaticEstimate("relative_rms", kBruteForceBound, "reference",
                                           "tests/unit/opencl_brute_force_test.cpp");
      } else {
        lr.cube = ReferenceFilterCube(source, lobe, *level.size, executor, control, "specular",
                                      stage, stages);
      }
      result.specular.push_back(std::move(lr));
    }
    result.timings_ms["specular"] = MsSince(t0);
  }
  if (estimate_ms > 0.0) result.timings_ms["error_estimate"] = estimate_ms;
  control.Check();
  if (job.preview) RenderBakePreview(probe, job, result, context, control);  // engine/preview.h
  result.job = std::move(job);
  return result;
}

namespace {

nlohmann::json KernelJson(const LevelKernel& k) {
  switch (k.type) {
    case LevelKernel::Type::kMirror: {
      nlohmann::json j = {{"type", "mirror"}, {"alpha", 0.0}, {"roughness", 0.0}};
      // A Phong-family level turned into the source by the mirror rule keeps what was asked.
      if (k.exponent > 0.0) j["exponent"] = k.exponent;
      if (k.shininess) j["shininess"] = *k.shininess;
      return j;
    }
    case LevelKernel::Type::kGgx:
      return {{"type", "ggx"}, {"alpha", k.alpha}, {"roughness", k.roughness}};
    case LevelKernel::Type::kPhong: {
      nlohmann::json j = {{"type", "phong"}, {"exponent", k.exponent}};
      if (k.shininess) j["shininess"] = *k.shininess;
      return j;
    }
  }
  return {};
}

nlohmann::json EstimateJson(const ErrorEstimate& e) {
  nlohmann::json j = {{"metric", e.metric},
                      {"against", e.against},
                      {"bound", e.bound},
                      {"bound_source", e.bound_source},
                      {"samples", e.samples}};
  if (e.value) {
    j["value"] = *e.value;
    j["within_bound"] = *e.value <= e.bound;
  }
  if (e.max_texel) j["max_texel"] = *e.max_texel;
  return j;
}

// "where: measured ... over its bound ..." when an estimate exceeds its documented bound.
void WarnIfOverBound(const std::optional<ErrorEstimate>& e, const std::string& where,
                     nlohmann::json& warnings) {
  if (!e || !e->value || *e->value <= e->bound) return;
  char text[160];
  std::snprintf(text, sizeof text, ": measured error %.3g (%s, %d texels) is over its bound %.3g",
                *e->value, e->metric.c_str(), e->samples, e->bound);
  warnings.push_back(where + text + " (" + e->bound_source + ")");
}

nlohmann::json ShJson(const ShCoefficients& sh) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& c : sh.c) arr.push_back({c[0], c[1], c[2]});
  return arr;
}

}  // namespace

nlohmann::json WriteBakeOutputs(const BakeResult& result, const std::string& dir) {
  const Job& job = result.job;
  nlohmann::json m;
  m["schema"] = "probebake.manifest/1";
  m["key"] = result.key;
  m["engine"] = kEngineVersion;
  m["probe"] = {{"digest", result.probe_digest},
                {"layout", LayoutName(result.layout)},
                {"width", result.probe_width},
                {"height", result.probe_height},
                {"face_size", result.face_size},
                {"rotation_deg", job.input.rotation_deg},
                {"sanitize", SanitizePolicyName(job.input.sanitize)},
                {"max_value", job.input.max_value},
                {"sanitized",
                 {{"nan", result.sanitized.nan},
                  {"inf", result.sanitized.inf},
                  {"negative", result.sanitized.negative},
                  {"clamped", result.sanitized.clamped}}}};
  m["pixel"] = PixelTypeName(job.pixel);
  std::int64_t half_clamped = 0;
  if (result.irradiance) {
    const std::string file = "irradiance.exr";
    half_clamped += WriteCubeExr(dir + "/" + file, *result.irradiance, job.pixel);
    m["irradiance"] = {{"file", file},
                       {"size", result.irradiance->size},
                       {"profile", ProfileName(job.irradiance->profile)}};
    if (result.irradiance_error) m["irradiance"]["error_estimate"] = EstimateJson(*result.irradiance_error);
  }
  if (result.sh) {
    m["sh"] = {{"order", result.sh->order},
               {"basis", "real orthonormal, no Condon-Shortley phase, index l(l+1)+m"},
               {"window", ShWindowName(job.sh->window)},
               {"radiance", ShJson(*result.sh)},
               {"irradiance", ShJson(ShIrradianceForm(*result.sh))}};
    if (job.sh->window != ShWindow::kNone) m["sh"]["window_width"] = *job.sh->window_width;
    if (result.sh_error) m["sh"]["error_estimate"] = EstimateJson(*result.sh_error);
  }
  if (job.specular) {
    nlohmann::json levels = nlohmann::json::array();
    for (std::size_t i = 0; i < result.specular.size(); ++i) {
      const std::string file = "specular_" + std::to_string(i) + ".exr";
      half_clamped += WriteCubeExr(dir + "/" + file, result.specular[i].cube, job.pixel);
      levels.push_back({{"file", file},
                        {"size", result.specular[i].cube.size},
                        {"kernel", KernelJson(result.specular[i].kernel)}});
      if (result.specular[i].error_estimate) {
        levels.back()["error_estimate"] = EstimateJson(*result.specular[i].error_estimate);
      }
    }
    m["specular"] = {{"lobe", LobeName(job.specular->lobe)},
                     {"profile", ProfileName(job.specular->profile)},
                     {"edge_fixup", EdgeFixupName(job.specular->edge_fixup)},
                     {"levels", levels}};
    m["specular"]["lod"] = SpecularLodManifest(*job.specular, result.specular);  // phong_bake.h
  }
  nlohmann::json warnings = nlohmann::json::array();
  WarnIfOverBound(result.irradiance_error, "irradiance", warnings);
  WarnIfOverBound(result.sh_error, "sh", warnings);
  for (std::size_t i = 0; i < result.specular.size(); ++i) {
    WarnIfOverBound(result.specular[i].error_estimate,
                    "specular.levels[" + std::to_string(i) + "]", warnings);
  }
  if (!warnings.empty()) m["warnings"] = warnings;
  if (job.outputs) m["containers"] = WriteContainers(result, dir);  // containers/containers.h
  if (result.preview) m["preview"] = WritePreviewOutputs(*result.preview, dir);  // preview.h
  if (job.pixel == PixelType::kHalf) m["half_clamped"] = half_clamped;
  m["timings_ms"] = result.timings_ms;
  if (result.scene) WriteSceneOutputs(result, dir, m);  // engine/plan_bake.h
  const std::string path = dir + "/manifest.json";
  std::ofstream out(path);
  out << m.dump(2) << "\n";
  if (!out.flush()) throw EngineError(ErrorCode::kIo, path + ": write failed");
  return m;
}


std::vector<std::size_t> ErrorSampleTexels(int size, int count) {
  const std::size_t n = std::size_t{6} * static_cast<std::size_t>(size) * static_cast<std::size_t>(size);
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
