#include "engine/pipeline/canonical_key.h"

#include "engine/base/exact_number.h"
#include "engine/containers/containers.h"
#include "engine/planner/plan.h"

namespace probebake::engine {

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
  const auto opt_num = [](const std::optional<double>& v) { return v ? ExactNumber(*v) : "absent"; };
  std::string t = std::string(kCanonicalKeyFormat) + "\n";
  const auto line = [&t](const std::string& k, const std::string& v) { t += k + "=" + v + "\n"; };
  line("probe", probe_digest);
  line("engine", identity.engine_version);
  line("kernels", identity.kernel_digest);
  line("build_options", identity.build_options);
  line("device", identity.device);
  line("driver", identity.driver);
  line("input.layout", std::string(LayoutName(job.input.layout)));
  line("input.face_size", size_or_auto(job.input.face_size));
  line("input.rotation_deg", ExactNumber(job.input.rotation_deg));
  line("input.sanitize", std::string(SanitizePolicyName(job.input.sanitize)));
  line("input.max_value", ExactNumber(job.input.max_value));
  line("pixel", std::string(PixelTypeName(job.pixel)));
  if (job.irradiance) {
    Profile profile = job.irradiance->profile;
    if (profile == Profile::kDefault)
      profile = opencl ? Profile::kHierarchical : Profile::kReference;
    line("irradiance.size", std::to_string(job.irradiance->size));
    line("irradiance.profile", std::string(ProfileName(profile)));
    if (profile == Profile::kHierarchical) {
      line("irradiance.tolerance",
           ExactNumber(job.irradiance->tolerance.value_or(kDefaultIrradianceTolerance)));
    }
  }
  if (job.sh) {
    line("sh.order", std::to_string(job.sh->order));
    line("sh.window", std::string(ShWindowName(job.sh->window)));
    if (job.sh->window != ShWindow::kNone)
      line("sh.window_width", ExactNumber(job.sh->window_width.value_or(job.sh->order)));
  }
  if (job.specular) {
    const SpecularJob& s = *job.specular;
    Profile profile = s.profile;
    if (profile == Profile::kDefault) profile = DefaultSpecularProfile(s.lobe, opencl);
    line("specular.lobe", std::string(LobeName(s.lobe)));
    line("specular.profile", std::string(ProfileName(profile)));
    line("specular.edge_fixup", std::string(EdgeFixupName(s.edge_fixup)));
    line("specular.size", size_or_auto(s.size));
    line("specular.lod_mapping", std::string(LodMappingName(s.lod_mapping)));
    if (profile == Profile::kPhong || profile == Profile::kBentPhong)
      line("specular.cutoff_epsilon", ExactNumber(s.cutoff_epsilon.value_or(kDefaultPhongCutoffEpsilon)));
    if (IsBudgeted(profile))
      line("specular.tolerance", ExactNumber(s.tolerance.value_or(kDefaultSpecularTolerance)));
    line("specular.level_count", std::to_string(s.levels.size()));
    for (std::size_t i = 0; i < s.levels.size(); ++i) {
      const SpecularLevelJob& l = s.levels[i];
      const std::string p = "specular.levels[" + std::to_string(i) + "].";
      line(p + "size", size_or_auto(l.size));
      switch (s.lobe) {
        case Lobe::kGgx:
          line(p + "roughness", opt_num(l.roughness));
          break;
        case Lobe::kPhong:
          line(p + "exponent", opt_num(l.exponent));
          break;
        case Lobe::kBlinn:
          line(p + "shininess", opt_num(l.shininess));
          break;
      }
    }
  }
  t += OutputsKeyText(job.outputs);                    // containers/containers.h
  if (job.preview) t += PreviewKeyText(*job.preview);  // engine/job/preview_job.h
  if (job.scene) AppendSceneKeyText(*job.scene, t);    // engine/planner/plan.h
  return t;
}

}  // namespace probebake::engine
