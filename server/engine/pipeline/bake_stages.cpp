#include "engine/pipeline/bake_stages.h"

#include <algorithm>
#include <chrono>
#include <string_view>

#include "engine/base/digest.h"
#include "engine/base/errors.h"
#include "engine/filters/reference.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/runtime.h"
#include "engine/pipeline/budget.h"
#include "engine/pipeline/canonical_key.h"
#include "engine/pipeline/phong_bake.h"

namespace probebake::engine {

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The control one stage's filters run with: Check() and Progress() go to the job's control,
// Fraction() (the OpenCL dispatch loop's, which knows no stage) becomes this stage's Progress().
// The fraction a stage reports never decreases (a budget retry gathers again from 0, the reference
// reports its own batches), and it is passed on in steps of at least kStep, so a stage posts at
// most 1 / kStep events however many dispatches it runs.
class StageControl final : public JobControl {
 public:
  StageControl(JobControl& job, std::string_view name, int stage, int stages)
      : job_(job), name_(name), stage_(stage), stages_(stages) {
    job_.Progress(name_, stage_, stages_, 0.0);
  }
  void Progress(std::string_view name, int stage, int stages, double fraction) override {
    if (name == name_ && stage == stage_ && stages == stages_) {
      Fraction(fraction);
    } else {
      job_.Progress(name, stage, stages, fraction);
    }
  }
  void Fraction(double fraction) override {
    fraction = std::clamp(fraction, 0.0, 1.0);
    if (fraction < last_ + kStep && fraction < 1.0) return;
    if (fraction <= last_) return;
    last_ = fraction;
    job_.Progress(name_, stage_, stages_, fraction);
  }
  void Check() override { job_.Check(); }

 private:
  static constexpr double kStep = 0.01;
  JobControl& job_;
  std::string_view name_;
  int stage_, stages_;
  double last_ = 0.0;
};

// Documented bounds of the fixed OpenCL profiles (README, "Profiles"; each is the limit a unit
// test enforces on the probes and the hard cases). The hierarchical profiles take their bound from
// the spec's error budget (`tolerance`).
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

// Renders job.preview from `result`'s outputs and the probe into result.preview, timing it as
// result.timings_ms["preview"].
void RenderBakePreview(const Probe& probe, const Job& job, BakeResult& result,
                       EngineContext& context, JobControl& control) {
  const auto t0 = Clock::now();
  CheckPreviewJob(job, context.opencl != nullptr);
  PreviewInputs in;
  in.source = &probe.cube;
  for (const SpecularLevelResult& l : result.specular) in.levels.push_back(&l.cube);
  // The preview shades through the manifest's own record of the mapping, so a bake whose
  // manifest disagrees with what its levels hold cannot preview correctly by accident.
  in.lod = result.specular_lod ? result.specular_lod->ToManifest() : nlohmann::json();
  if (result.irradiance) in.irradiance = &*result.irradiance;
  if (result.sh) in.sh = &*result.sh;
  in.lobe = job.specular ? job.specular->lobe : Lobe::kGgx;
  result.preview = RenderPreview(*job.preview, in, *context.opencl, context.executor, control);
  result.timings_ms["preview"] = MsSince(t0);
}

}  // namespace

BakeResult BakeStages(const Probe& probe, Job job, EngineContext& context, JobControl& control) {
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
  // The irradiance plan for its budget decides how fine the pyramid's irradiance moments go.
  const bool irradiance_plan = job.irradiance && job.irradiance->profile == Profile::kHierarchical;
  opencl::IrradianceBudgetPlan irradiance_budget;
  if (irradiance_plan) {
    irradiance_budget = opencl::IrradiancePlanForTolerance(
        job.irradiance->tolerance.value_or(kDefaultIrradianceTolerance), probe.cube.size);
  }
  std::optional<opencl::DeviceSource> device;
  if (context.opencl &&
      (job.sh || (job.irradiance && NeedsOpenCl(job.irradiance->profile)) ||
       (job.specular && specular_filtered && NeedsOpenCl(job.specular->profile)))) {
    // Irradiance moments down to the retry's plan (a quarter of the budget: the face doubles),
    // so a retry needs no second device source.
    device.emplace(*context.opencl, probe.cube, executor,
                   irradiance_plan
                       ? std::min(2 * irradiance_budget.options.terminator_face, probe.cube.size)
                       : 0);
  }
  result.timings_ms["prepare"] = MsSince(t0);
  double estimate_ms = 0.0;

  if (job.irradiance) {
    t0 = Clock::now();
    ++stage;
    StageControl stage_control(control, "irradiance", stage, stages);
    const ReferenceLobe lobe{ReferenceKernel::kCosine};
    const int size = job.irradiance->size;
    switch (job.irradiance->profile) {
      case Profile::kHierarchical: {
        // BakeForBudget (budget.h); the retry plan's moments are in the device source.
        const double budget = *job.irradiance->tolerance;
        result.irradiance_error = BakeForBudget(
            budget,
            [&](double tolerance) {
              return opencl::IrradiancePlanForTolerance(tolerance, probe.cube.size);
            },
            [](const opencl::IrradianceBudgetPlan& a, const opencl::IrradianceBudgetPlan& b) {
              return a.options.terminator_face == b.options.terminator_face;
            },
            [&](const opencl::IrradianceBudgetPlan& plan) {
              result.irradiance =
                  opencl::IrradianceGather(*device, size, plan.options, stage_control);
            },
            [&](int samples) {
              const auto te = Clock::now();
              ErrorEstimate e = MeasureAgainstBruteForce(
                  *device, lobe, *result.irradiance, samples, budget,
                  "irradiance.tolerance: the spec's error budget (docs/opencl.md)");
              estimate_ms += MsSince(te);
              return e;
            });
        break;
      }
      case Profile::kBruteForce:
        result.irradiance = opencl::BruteForceCube(*device, lobe, size, stage_control);
        result.irradiance_error = StaticEstimate("relative_rms", kBruteForceBound, "reference",
                                                 "tests/unit/opencl_brute_force_test.cpp");
        break;
      default:
        result.irradiance = ReferenceFilterCube(source, lobe, size, executor, stage_control,
                                                "irradiance", stage, stages);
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
      StageControl stage_control(control, "specular", stage, stages);
      // One path for every level, profile and fix-up (phong_bake.h).
      const LevelFilterContext lc{probe.cube,
                                  reference ? &source : nullptr,
                                  device ? &*device : nullptr,
                                  executor,
                                  stage_control,
                                  stage,
                                  stages,
                                  i};
      LevelFilterResult fr = FilterSpecularLevel(*job.specular, level, lc);
      SpecularLevelResult lr;
      lr.kernel = level.kernel;
      lr.cube = std::move(fr.cube);
      lr.error_estimate = std::move(fr.error_estimate);
      estimate_ms += fr.estimate_ms;
      result.specular.push_back(std::move(lr));
    }
    result.specular_lod = BakedSpecularLod(*job.specular, result.specular);  // bake_result.h
    result.timings_ms["specular"] = MsSince(t0);
  }
  if (estimate_ms > 0.0) result.timings_ms["error_estimate"] = estimate_ms;
  control.Check();
  if (job.preview) RenderBakePreview(probe, job, result, context, control);
  result.job = std::move(job);
  return result;
}

}  // namespace probebake::engine
