#include "service/plan_convert.h"

#include <cmath>
#include <set>

#include "engine/base/errors.h"
#include "service/spec_checks.h"

namespace probebake::service {

namespace {

using spec_checks::CheckRange;
using spec_checks::Fail;
using spec_checks::Fmt;

}  // namespace

engine::SceneJob ToSceneJob(const v1::SceneSpec& scene) {
  engine::SceneJob job;
  if (scene.materials_size() < 1 || scene.materials_size() > 64) {
    Fail("scene.materials", std::to_string(scene.materials_size()) + " materials; give 1 to 64");
  }
  std::set<std::string> names;
  for (int i = 0; i < scene.materials_size(); ++i) {
    const v1::SceneMaterial& m = scene.materials(i);
    const std::string f = "scene.materials[" + std::to_string(i) + "]";
    engine::SceneMaterial out;
    if (m.name().empty() || m.name().size() > 128) Fail(f + ".name", "give 1 to 128 characters");
    if (!names.insert(m.name()).second) Fail(f + ".name", "\"" + m.name() + "\" is used twice");
    out.name = m.name();
    if (m.lobe() == "ggx") {
      out.lobe = engine::Lobe::kGgx;
    } else if (m.lobe() == "phong") {
      out.lobe = engine::Lobe::kPhong;
    } else if (m.lobe() == "blinn") {
      out.lobe = engine::Lobe::kBlinn;
    } else if (m.lobe().empty()) {
      Fail(f + ".lobe", "missing (one of \"ggx\", \"phong\", \"blinn\")");
    } else {
      spec_checks::FailUnknownName(f + ".lobe", m.lobe(), {"ggx", "phong", "blinn"});
    }
    // The parameter of the lobe, and the ones a material of this lobe must not give.
    struct Param {
      const char* name;
      engine::Lobe lobe;
      double hi;
      const google::protobuf::RepeatedField<double>& values;
      bool has_range;
      const v1::ValueRange& range;
    };
    const Param params[] = {
        {"roughness", engine::Lobe::kGgx, 1.0, m.roughness(), m.has_roughness_range(),
         m.roughness_range()},
        {"exponent", engine::Lobe::kPhong, 1e6, m.exponent(), m.has_exponent_range(),
         m.exponent_range()},
        {"shininess", engine::Lobe::kBlinn, 4e6, m.shininess(), m.has_shininess_range(),
         m.shininess_range()},
    };
    for (const Param& p : params) {
      const std::string pf = f + "." + p.name;
      if (p.lobe != out.lobe) {
        if (!p.values.empty() || p.has_range) {
          Fail(p.has_range ? pf + "_range" : pf,
               "a " + std::string(engine::LobeName(out.lobe)) + " material gives `" +
                   (out.lobe == engine::Lobe::kGgx     ? "roughness"
                    : out.lobe == engine::Lobe::kPhong ? "exponent"
                                                       : "shininess") +
                   "` (or its range), not `" + p.name + "`");
        }
        continue;
      }
      if (p.values.size() > 64) Fail(pf, "give at most 64 values");
      for (int k = 0; k < p.values.size(); ++k)
        out.values.push_back(CheckRange(pf + "[" + std::to_string(k) + "]", p.values[k], 0, p.hi));
      if (p.has_range) {
        const double lo = CheckRange(pf + "_range.min", p.range.min(), 0, p.hi);
        const double hi = CheckRange(pf + "_range.max", p.range.max(), 0, p.hi);
        if (lo > hi) Fail(pf + "_range", "min " + Fmt(lo) + " is above max " + Fmt(hi));
        out.range_min = lo;
        out.range_max = hi;
      }
    }
    out.mirror = m.has_mirror() && m.mirror();
    if (out.values.empty() && !out.range_min && !out.mirror) {
      Fail(f, "gives no value, no range and no mirror: nothing to bake for it");
    }
    job.materials.push_back(std::move(out));
  }
  if (scene.diffuse().empty() || scene.diffuse() == "sh") {
    job.diffuse = engine::SceneDiffuse::kSh;
  } else if (scene.diffuse() == "irradiance") {
    job.diffuse = engine::SceneDiffuse::kIrradiance;
  } else if (scene.diffuse() == "none") {
    job.diffuse = engine::SceneDiffuse::kNone;
  } else {
    spec_checks::FailUnknownName("scene.diffuse", scene.diffuse(), {"sh", "irradiance", "none"});
  }
  if (scene.has_sh_order()) {
    if (scene.sh_order() < 1 ||
        scene.sh_order() > static_cast<std::uint32_t>(engine::kMaxShOrder)) {
      Fail("scene.sh_order", std::to_string(scene.sh_order()) + " is outside [1, " +
                                 std::to_string(engine::kMaxShOrder) + "]");
    }
    if (job.diffuse != engine::SceneDiffuse::kSh) Fail("scene.sh_order", "needs diffuse \"sh\"");
    job.sh_order = static_cast<int>(scene.sh_order());
  }
  if (scene.has_seamless()) job.seamless = scene.seamless();
  if (scene.has_error_budget()) {
    const double e = scene.error_budget();
    if (!std::isfinite(e) || e <= 0.0 || e > 0.5)
      Fail("scene.error_budget", Fmt(e) + " is outside (0, 0.5]");
    job.error_budget = e;
  }
  if (scene.has_memory_budget_bytes()) {
    const std::uint64_t b = scene.memory_budget_bytes();
    if (b < 1 || b > (std::uint64_t{1} << 50)) {
      Fail("scene.memory_budget_bytes", std::to_string(b) + " is outside [1, 2^50]");
    }
    job.memory_budget_bytes = static_cast<std::int64_t>(b);
  }
  const std::string& p = scene.profile();
  if (p.empty()) {
    job.profile = engine::Profile::kDefault;
  } else if (p == "reference") {
    job.profile = engine::Profile::kReference;
  } else if (p == "brute_force") {
    job.profile = engine::Profile::kBruteForce;
  } else {
    // Empty: each output's default.
    spec_checks::FailUnknownName("scene.profile", p, {"reference", "brute_force"});
  }
  return job;
}

}  // namespace probebake::service
