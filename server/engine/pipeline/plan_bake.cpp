#include "engine/pipeline/plan_bake.h"

#include <chrono>
#include <fstream>
#include <memory>
#include <algorithm>
#include <set>

#include "engine/base/digest.h"
#include "engine/base/errors.h"
#include "engine/pipeline/bake_stages.h"
#include "engine/pipeline/canonical_key.h"
#include "engine/preview/preview.h"

namespace probebake::engine {

namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Progress of one sub-bake reported as stages of the whole scene bake.
class StageOffsetControl final : public JobControl {
 public:
  StageOffsetControl(JobControl& inner, int offset, int total)
      : inner_(inner), offset_(offset), total_(total) {}
  void Progress(std::string_view name, int stage, int, double fraction) override {
    inner_.Progress(name, offset_ + stage, total_, fraction);
  }
  void Check() override { inner_.Check(); }

 private:
  JobControl& inner_;
  int offset_;
  int total_;
};

// The stages of a scene bake: each expanded job's, then one per LUT.
int SceneStageCount(const ScenePlan& plan, const std::vector<Job>& jobs) {
  int total = static_cast<int>(plan.luts.size());
  for (const Job& j : jobs) total += StageCount(j);
  return total;
}

}  // namespace

int BakeStageCount(const Job& job, int face_size, bool opencl) {
  if (job.scene) {
    const ScenePlan plan = PlanScene(*job.scene, face_size, job.pixel, opencl);
    return SceneStageCount(plan, ExpandPlan(plan, job));
  }
  Job resolved = job;
  Resolve(resolved, face_size, opencl);
  return StageCount(resolved);
}

BakeResult BakeScene(const Probe& probe, Job job, EngineContext& context, JobControl& control) {
  // The key is the scene job's own (CanonicalKeyText encodes the scene), not a sub-bake's.
  const std::string key = Sha256Hex(CanonicalKeyText(job, probe.digest, context.identity));
  CheckPreviewJob(job, context.opencl != nullptr);  // before any bake: refuse early
  auto extras = std::make_shared<SceneBakeExtras>();
  auto t0 = Clock::now();
  extras->plan = PlanScene(*job.scene, probe.cube.size, job.pixel, context.opencl != nullptr);
  const double plan_ms = MsSince(t0);
  std::vector<Job> jobs = ExpandPlan(extras->plan, job);
  const int total = SceneStageCount(extras->plan, jobs);

  BakeResult merged;
  Job merged_job;
  merged_job.input = job.input;
  merged_job.pixel = job.pixel;
  merged_job.outputs = job.outputs;
  merged_job.scene = job.scene;
  merged_job.preview = job.preview;
  // Per lobe family: its levels' range in merged.specular and its sub-bake's LOD mapping.
  struct Family {
    Lobe lobe = Lobe::kGgx;
    std::size_t first = 0, count = 0;
    std::optional<SpecularLod> lod;
  };
  std::vector<Family> families;
  int offset = 0;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    StageOffsetControl sub(control, offset, total);
    offset += StageCount(jobs[k]);
    BakeResult r = BakeStages(probe, std::move(jobs[k]), context, sub);
    if (k == 0) {
      merged.probe_digest = r.probe_digest;
      merged.layout = r.layout;
      merged.probe_width = r.probe_width;
      merged.probe_height = r.probe_height;
      merged.face_size = r.face_size;
      merged.sanitized = r.sanitized;
      merged.irradiance = std::move(r.irradiance);
      merged.irradiance_error = std::move(r.irradiance_error);
      merged.sh = std::move(r.sh);
      merged.sh_error = std::move(r.sh_error);
      merged_job.input = r.job.input;
      merged_job.irradiance = r.job.irradiance;
      merged_job.sh = r.job.sh;
      merged_job.specular = r.job.specular;
    } else if (r.job.specular) {
      if (!merged_job.specular) {
        merged_job.specular = r.job.specular;
      } else {
        for (const SpecularLevelJob& l : r.job.specular->levels)
          merged_job.specular->levels.push_back(l);
      }
    }
    if (r.job.specular) {
      for (std::size_t i = 0; i < r.job.specular->levels.size(); ++i)
        extras->level_profiles.push_back(r.job.specular->profile);
    }
    if (r.job.specular && !r.specular.empty()) {
      families.push_back(
          {r.job.specular->lobe, merged.specular.size(), r.specular.size(), r.specular_lod});
    }
    for (SpecularLevelResult& l : r.specular) merged.specular.push_back(std::move(l));
    for (const auto& [stage, ms] : r.timings_ms) merged.timings_ms[stage] += ms;
  }
  merged.timings_ms["plan"] = plan_ms;
  t0 = Clock::now();
  for (const PlannedLut& l : extras->plan.luts) {
    control.Check();
    control.Progress("lut", ++offset, total, 0.0);
    if (l.model == "ggx_dfg") {
      extras->dfg = context.luts->Dfg(l.width, l.height, &context.executor);
    } else {
      extras->ambient = context.luts->AmbientBrdf(&context.executor);
    }
  }
  if (!extras->plan.luts.empty()) merged.timings_ms["luts"] = MsSince(t0);
  control.Check();
  if (job.preview) {
    t0 = Clock::now();
    std::vector<PreviewResult> parts;
    const std::size_t count = std::min<std::size_t>(extras->plan.materials.size(),
                                                    static_cast<std::size_t>(kMaxScenePreviewMaterials));
    for (std::size_t k = 0; k < count; ++k) {
      const MaterialPlan& mp = extras->plan.materials[k];
      const Family* fam = nullptr;
      for (const Family& f : families)
        if (f.lobe == mp.lobe) fam = &f;
      if (!fam || !fam->lod) continue;
      // Columns: the material's values, or the planned chain of its range (its levels' own
      // values); the mirror (roughness 0) has no sphere.
      std::vector<double> columns;
      const auto push = [&](double x) {
        if (x > 0.0 && std::find(columns.begin(), columns.end(), x) == columns.end() &&
            columns.size() < static_cast<std::size_t>(kMaxPreviewDefaultColumns))
          columns.push_back(x);
      };
      for (const MaterialValueMapping& v : mp.values) push(v.value);
      if (mp.range) {
        for (int level : mp.range->levels) {
          const PlannedLevel& pl = extras->plan.levels[static_cast<std::size_t>(level)];
          if (!pl.mirror) push(pl.value);
        }
      }
      if (columns.empty()) continue;
      std::sort(columns.begin(), columns.end());
      if (mp.lobe != Lobe::kGgx) std::reverse(columns.begin(), columns.end());  // narrow first
      PreviewJob pj = *job.preview;
      pj.ao_row = false;
      pj.ao.clear();
      if (mp.lobe == Lobe::kGgx) pj.roughness = columns;
      if (mp.lobe == Lobe::kPhong) pj.exponent = columns;
      if (mp.lobe == Lobe::kBlinn) pj.shininess = columns;
      PreviewInputs in;
      in.source = &probe.cube;
      for (std::size_t i = fam->first; i < fam->first + fam->count; ++i)
        in.levels.push_back(&merged.specular[i].cube);
      in.lod = fam->lod->ToManifest();
      if (merged.irradiance) in.irradiance = &*merged.irradiance;
      if (merged.sh) in.sh = &*merged.sh;
      in.lobe = mp.lobe;
      in.name_prefix = mp.name + "_";
      PreviewResult part = RenderPreview(pj, in, *context.opencl, context.executor, control);
      for (PreviewMaterial& m : part.materials) m.scene_material = mp.name;
      parts.push_back(std::move(part));
    }
    if (parts.empty()) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        "preview: no material of the scene has a value to render (a mirror-only "
                        "scene has no preview spheres)");
    }
    merged.preview = StackPreviews(std::move(parts));
    merged.timings_ms["preview"] = MsSince(t0);
  }
  merged.job = std::move(merged_job);
  merged.key = key;
  merged.scene = std::move(extras);
  return merged;
}

void WriteSceneOutputs(const BakeResult& result, OutputFiles& out, nlohmann::json& m) {
  const SceneBakeExtras& x = *result.scene;
  m["scene"] = PlanJson(x.plan);
  if (m.contains("specular")) {
    nlohmann::json& levels = m["specular"]["levels"];
    std::set<std::string> lobes, profiles;
    for (std::size_t i = 0; i < levels.size() && i < x.plan.levels.size(); ++i) {
      const PlannedLevel& l = x.plan.levels[i];
      levels[i]["family"] = l.mirror ? "mirror" : LobeName(l.family);
      if (!l.mirror) lobes.insert(std::string(LobeName(l.family)));
      if (i < x.level_profiles.size()) {
        levels[i]["profile"] = ProfileName(x.level_profiles[i]);
        profiles.insert(std::string(ProfileName(x.level_profiles[i])));
      }
    }
    // One section holds every family's levels; each level's kernel says exactly what it is.
    if (lobes.size() > 1) m["specular"]["lobe"] = "mixed";
    if (profiles.size() > 1) m["specular"]["profile"] = "mixed";
  }
  nlohmann::json luts = nlohmann::json::array();
  if (x.dfg) {
    const std::string file = "lut_ggx_dfg.exr", header = "lut_ggx_dfg.h";
    out.Add(file, EncodeDfgLutExr(*x.dfg, DfgForm::kSingleScatter, PixelType::kFloat));
    out.Add(header, DfgLutCHeader(*x.dfg, DfgForm::kSingleScatter, "probebake_ggx_dfg"));
    luts.push_back({{"model", "ggx_dfg"},
                    {"file", file},
                    {"header", header},
                    {"symbol", "probebake_ggx_dfg"},
                    {"width", x.dfg->width},
                    {"height", x.dfg->height},
                    {"form",
                     "single_scatter: R = A (F0 scale), G = B (f90 bias), B = 0; "
                     "specular = LD (F0 R + f90 G)"},
                    {"visibility", "smith_height_correlated"},
                    {"axes",
                     "x: n.v = (i + 0.5) / width; y: perceptual roughness = (j + 0.5) / "
                     "height, row 0 at the top; bilinear, clamp to edge"}});
  }
  if (x.ambient) {
    const std::string file = "lut_ambient_brdf.exr", header = "lut_ambient_brdf.h";
    const AmbientBrdfAxes& a = x.ambient->axes;
    out.Add(file,
            EncodeAmbientBrdfExr(*x.ambient, AmbientBrdfLayout::kVolumeSlices, PixelType::kFloat));
    const std::vector<float> slices = x.ambient->VolumeSlices();
    out.Add(header,
            LutToCHeader("probebake_ambient_brdf",
                         "AmbientBRDF volume (Gotanda normalised Blinn-Phong): rows 0..h/2-1 "
                         "F0 = 0, rows h/2..h-1 F0 = 1; x: n.v, y: log2(s) / log2_s_max",
                         a.mu_size, 2 * a.shininess_size, 1, slices));
    luts.push_back({{"model", "ambient_brdf"},
                    {"file", file},
                    {"header", header},
                    {"symbol", "probebake_ambient_brdf"},
                    {"width", a.mu_size},
                    {"height", 2 * a.shininess_size},
                    {"log2_s_max", a.log2_s_max},
                    {"form",
                     "volume slices: top half F0 = 0, bottom half F0 = 1 (grey); "
                     "A(F0) = lerp(top, bottom, F0), exact since A is affine in F0"},
                    {"axes",
                     "x: n.v = (i + 0.5) / width; y within a slice: log2(s) / log2_s_max "
                     "= (k + 0.5) / (height / 2); depth coordinate 0.25 + 0.5 F0"}});
  }
  if (!luts.empty()) m["luts"] = luts;
}

}  // namespace probebake::engine
