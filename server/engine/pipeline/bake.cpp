#include "engine/pipeline/bake.h"

#include <cstdio>

#include "engine/containers/containers.h"
#include "engine/image/image.h"
#include "engine/pipeline/bake_stages.h"
#include "engine/pipeline/phong_bake.h"
#include "engine/pipeline/plan_bake.h"

namespace probebake::engine {

BakeResult Bake(const Probe& probe, Job job, EngineContext& context, JobControl& control) {
  if (job.scene) return BakeScene(probe, std::move(job), context, control);  // plan_bake.h
  return BakeStages(probe, std::move(job), context, control);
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
  if (e.predicted) j["predicted"] = *e.predicted;
  if (e.attempts > 0) j["attempts"] = e.attempts;
  if (e.plans_exhausted) j["plans_exhausted"] = true;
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

BakeOutputs EncodeBakeOutputs(const BakeResult& result, JobControl* control) {
  const Job& job = result.job;
  BakeOutputs outputs;
  OutputFiles& files = outputs.files;
  nlohmann::json& m = outputs.manifest;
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
    half_clamped += AddCubeExr(files, file, *result.irradiance, job.pixel, control);
    m["irradiance"] = {{"file", file},
                       {"size", result.irradiance->size},
                       {"profile", ProfileName(job.irradiance->profile)}};
    if (job.irradiance->tolerance) m["irradiance"]["tolerance"] = *job.irradiance->tolerance;
    if (result.irradiance_error)
      m["irradiance"]["error_estimate"] = EstimateJson(*result.irradiance_error);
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
      half_clamped += AddCubeExr(files, file, result.specular[i].cube, job.pixel, control);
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
    if (job.specular->tolerance) m["specular"]["tolerance"] = *job.specular->tolerance;
    if (result.specular_lod) m["specular"]["lod"] = result.specular_lod->ToManifest();
  }
  nlohmann::json warnings = nlohmann::json::array();
  WarnIfOverBound(result.irradiance_error, "irradiance", warnings);
  WarnIfOverBound(result.sh_error, "sh", warnings);
  for (std::size_t i = 0; i < result.specular.size(); ++i) {
    WarnIfOverBound(result.specular[i].error_estimate, "specular.levels[" + std::to_string(i) + "]",
                    warnings);
  }
  if (!warnings.empty()) m["warnings"] = warnings;
  if (job.outputs) m["containers"] = WriteContainers(result, files);  // containers/containers.h
  if (result.preview) m["preview"] = WritePreviewOutputs(*result.preview, files);  // preview.h
  if (job.pixel == PixelType::kHalf) m["half_clamped"] = half_clamped;
  m["timings_ms"] = result.timings_ms;
  if (result.scene) WriteSceneOutputs(result, files, m);  // engine/pipeline/plan_bake.h
  files.Add("manifest.json", m.dump(2) + "\n");
  return outputs;
}

nlohmann::json WriteBakeOutputs(const BakeResult& result, const std::string& dir) {
  BakeOutputs outputs = EncodeBakeOutputs(result);
  outputs.files.WriteTo(dir);
  return std::move(outputs.manifest);
}

}  // namespace probebake::engine
