#include "engine/bake.h"

#include <chrono>
#include <cstdio>
#include <fstream>

#include "engine/digest.h"
#include "engine/errors.h"
#include "engine/image.h"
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
  std::string t = "probebake.key/1\n";
  const auto line = [&t](const std::string& k, const std::string& v) { t += k + "=" + v + "\n"; };
  line("probe", probe_digest);
  line("engine", identity.engine_version);
  line("kernels", identity.kernel_digest);
  line("build_options", identity.build_options);
  line("device", identity.device);
  line("driver", identity.driver);
  line("input.face_size", std::to_string(job.input.face_size.value_or(0)));
  line("input.rotation_deg", Num(job.input.rotation_deg));
  line("input.sanitize", std::string(SanitizePolicyName(job.input.sanitize)));
  line("input.max_value", Num(job.input.max_value));
  line("pixel", std::string(PixelTypeName(job.pixel)));
  if (job.irradiance) {
    line("irradiance.size", std::to_string(job.irradiance->size));
    line("irradiance.profile", std::string(ProfileName(job.irradiance->profile)));
  }
  if (job.sh) {
    line("sh.order", std::to_string(job.sh->order));
    line("sh.window", std::string(ShWindowName(job.sh->window)));
    if (job.sh->window != ShWindow::kNone) line("sh.window_width", Num(job.sh->window_width.value_or(0)));
  }
  if (job.specular) {
    const SpecularJob& s = *job.specular;
    line("specular.lobe", std::string(LobeName(s.lobe)));
    line("specular.profile", std::string(ProfileName(s.profile)));
    line("specular.edge_fixup", std::string(EdgeFixupName(s.edge_fixup)));
    for (std::size_t i = 0; i < s.levels.size(); ++i) {
      const SpecularLevelJob& l = s.levels[i];
      const std::string p = "specular.levels[" + std::to_string(i) + "].";
      line(p + "size", std::to_string(l.size.value_or(0)));
      switch (l.kernel.type) {
        case LevelKernel::Type::kMirror: line(p + "kernel", "mirror"); break;
        case LevelKernel::Type::kGgx: line(p + "kernel", "ggx:" + Num(l.kernel.alpha)); break;
        case LevelKernel::Type::kPhong: line(p + "kernel", "phong:" + Num(l.kernel.exponent)); break;
      }
    }
  }
  return t;
}

BakeResult Bake(const Probe& probe, Job job, EngineContext& context, JobControl& control) {
  Executor& executor = context.executor;
  const EngineIdentity& identity = context.identity;
  Resolve(job, probe.cube.size);
  BakeResult result;
  result.probe_digest = probe.digest;
  result.layout = probe.layout;
  result.probe_width = probe.width;
  result.probe_height = probe.height;
  result.face_size = probe.cube.size;
  result.sanitized = probe.sanitized;
  result.key = Sha256Hex(CanonicalKeyText(job, probe.digest, identity));

  const int stages = (job.irradiance ? 1 : 0) + (job.sh ? 1 : 0) +
                     (job.specular ? static_cast<int>(job.specular->levels.size()) : 0);
  int stage = 0;
  control.Check();
  auto t0 = Clock::now();
  const SourceTexels source = MakeSourceTexels(probe.cube);
  result.timings_ms["prepare"] = MsSince(t0);

  if (job.irradiance) {
    t0 = Clock::now();
    ++stage;
    control.Progress("irradiance", stage, stages, 0.0);
    result.irradiance = ReferenceFilterCube(source, ReferenceLobe{ReferenceKernel::kCosine},
                                            job.irradiance->size, executor, control, "irradiance",
                                            stage, stages);
    result.timings_ms["irradiance"] = MsSince(t0);
  }
  if (job.sh) {
    t0 = Clock::now();
    ++stage;
    control.Progress("sh", stage, stages, 0.0);
    ShCoefficients sh = ReferenceShProject(source, job.sh->order, executor);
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
      if (level.kernel.type == LevelKernel::Type::kMirror) {
        lr.cube = MirrorLevel(probe.cube, *level.size, i);
      } else {
        lr.cube = ReferenceFilterCube(source, LobeForLevel(level.kernel), *level.size, executor,
                                      control, "specular", stage, stages);
      }
      result.specular.push_back(std::move(lr));
    }
    result.timings_ms["specular"] = MsSince(t0);
  }
  control.Check();
  result.job = std::move(job);
  return result;
}

namespace {

nlohmann::json KernelJson(const LevelKernel& k) {
  switch (k.type) {
    case LevelKernel::Type::kMirror:
      return {{"type", "mirror"}, {"alpha", 0.0}, {"roughness", 0.0}};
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
  }
  if (result.sh) {
    m["sh"] = {{"order", result.sh->order},
               {"basis", "real orthonormal, no Condon-Shortley phase, index l(l+1)+m"},
               {"window", ShWindowName(job.sh->window)},
               {"radiance", ShJson(*result.sh)},
               {"irradiance", ShJson(ShIrradianceForm(*result.sh))}};
    if (job.sh->window != ShWindow::kNone) m["sh"]["window_width"] = *job.sh->window_width;
  }
  if (job.specular) {
    nlohmann::json levels = nlohmann::json::array();
    for (std::size_t i = 0; i < result.specular.size(); ++i) {
      const std::string file = "specular_" + std::to_string(i) + ".exr";
      half_clamped += WriteCubeExr(dir + "/" + file, result.specular[i].cube, job.pixel);
      levels.push_back({{"file", file},
                        {"size", result.specular[i].cube.size},
                        {"kernel", KernelJson(result.specular[i].kernel)}});
    }
    m["specular"] = {{"lobe", LobeName(job.specular->lobe)},
                     {"profile", ProfileName(job.specular->profile)},
                     {"edge_fixup", EdgeFixupName(job.specular->edge_fixup)},
                     {"levels", levels}};
  }
  if (job.pixel == PixelType::kHalf) m["half_clamped"] = half_clamped;
  m["timings_ms"] = result.timings_ms;
  const std::string path = dir + "/manifest.json";
  std::ofstream out(path);
  out << m.dump(2) << "\n";
  if (!out.flush()) throw EngineError(ErrorCode::kIo, path + ": write failed");
  return m;
}

}  // namespace probebake::engine
