#include "service/spec_convert.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <span>

#include "contract/spec_json.h"
#include "engine/base/errors.h"
#include "service/plan_convert.h"
#include "service/spec_checks.h"

namespace probebake::service {

using engine::EngineError;
using engine::ErrorCode;

namespace {

using spec_checks::CheckRange;
using spec_checks::Choose;
using spec_checks::Fail;
using spec_checks::Fmt;

int CheckSize(const std::string& field, std::uint32_t v, int hi) {
  if (v < 1 || v > static_cast<std::uint32_t>(hi)) {
    Fail(field, std::to_string(v) + " is outside [1, " + std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

constexpr engine::Profile kIrradianceProfiles[] = {
    engine::Profile::kReference, engine::Profile::kHierarchical, engine::Profile::kBruteForce};
constexpr engine::Profile kSpecularProfiles[] = {
    engine::Profile::kReference, engine::Profile::kHierarchical, engine::Profile::kBruteForce,
    engine::Profile::kPhong,     engine::Profile::kBentPhong,    engine::Profile::kBox,
    engine::Profile::kGaussian};

// The profile named `v` among `accepted` (kDefault for ""), else a failure listing them.
engine::Profile ParseProfile(const std::string& field, const std::string& v,
                             std::span<const engine::Profile> accepted) {
  if (v.empty()) return engine::Profile::kDefault;
  std::vector<std::string> names;
  for (const engine::Profile p : accepted) {
    if (v == engine::ProfileName(p)) return p;
    names.emplace_back(engine::ProfileName(p));
  }
  spec_checks::FailUnknownName(field, v, names);
}

// The values of the repeated string field `field` (`values`), each one of `choices`, none empty or
// listed twice; sorted. The error of an empty one lists the choices' names.
template <typename E>
std::vector<E> ParseDistinctList(const std::string& field,
                                 const google::protobuf::RepeatedPtrField<std::string>& values,
                                 std::initializer_list<std::pair<const char*, E>> choices) {
  std::string names;
  for (const auto& [name, v] : choices)
    names += std::string(names.empty() ? "" : ", ") + "\"" + name + "\"";
  std::vector<E> out;
  for (int i = 0; i < values.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (values[i].empty()) Fail(f, "empty (one of " + names + ")");
    const E e = Choose<E>(f, values[i], choices, choices.begin()->second);
    if (std::find(out.begin(), out.end(), e) != out.end())
      Fail(f, "\"" + values[i] + "\" is listed twice");
    out.push_back(e);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The `outputs` section (README, "Containers"). What a container needs from the rest of the job
// is checked by CheckOutputsNeeds once the job is complete.
engine::OutputsJob ParseOutputs(const v1::OutputsSpec& spec) {
  engine::OutputsJob out;
  out.containers = ParseDistinctList<engine::Container>("outputs.containers", spec.containers(),
                                                        {{"ktx2", engine::Container::kKtx2},
                                                         {"dds", engine::Container::kDds},
                                                         {"exr_mip", engine::Container::kExrMip},
                                                         {"gltf", engine::Container::kGltf},
                                                         {"sh_json", engine::Container::kShJson}});
  out.ktx2_format = Choose<engine::Ktx2Format>("outputs.ktx2_format", spec.ktx2_format(),
                                               {{"rgba16f", engine::Ktx2Format::kRgba16f},
                                                {"rgba32f", engine::Ktx2Format::kRgba32f},
                                                {"bc6h", engine::Ktx2Format::kBc6h},
                                                {"astc_4x4_hdr", engine::Ktx2Format::kAstc4x4Hdr}},
                                               engine::Ktx2Format::kRgba16f);
  out.dds_format = Choose<engine::Ktx2Format>("outputs.dds_format", spec.dds_format(),
                                              {{"rgba16f", engine::Ktx2Format::kRgba16f},
                                               {"rgba32f", engine::Ktx2Format::kRgba32f},
                                               {"bc6h", engine::Ktx2Format::kBc6h}},
                                              engine::Ktx2Format::kRgba16f);
  out.ktx2_supercompression = Choose<engine::Ktx2Supercompression>(
      "outputs.ktx2_supercompression", spec.ktx2_supercompression(),
      {{"none", engine::Ktx2Supercompression::kNone},
       {"zstd", engine::Ktx2Supercompression::kZstd}},
      engine::Ktx2Supercompression::kNone);
  out.mip_chain = Choose<engine::MipChain>(
      "outputs.mip_chain", spec.mip_chain(),
      {{"resample", engine::MipChain::kResample}, {"per_level", engine::MipChain::kPerLevel}},
      engine::MipChain::kResample);
  out.image_encodings =
      ParseDistinctList<engine::ImageEncoding>("outputs.image_encodings", spec.image_encodings(),
                                               {{"rgbm", engine::ImageEncoding::kRgbm},
                                                {"rgbd", engine::ImageEncoding::kRgbd},
                                                {"rgbe", engine::ImageEncoding::kRgbe},
                                                {"exr", engine::ImageEncoding::kExr}});
  out.image_layouts =
      ParseDistinctList<engine::ImageLayout>("outputs.image_layouts", spec.image_layouts(),
                                             {{"cube", engine::ImageLayout::kCube},
                                              {"equirect", engine::ImageLayout::kEquirect},
                                              {"octahedral", engine::ImageLayout::kOctahedral}});
  if (!out.image_layouts.empty() && out.image_encodings.empty()) {
    Fail("outputs.image_layouts", "needs outputs.image_encodings (the layouts of which images?)");
  }
  if (!out.image_encodings.empty() && out.image_layouts.empty()) {
    out.image_layouts.push_back(engine::ImageLayout::kCube);
  }
  if (spec.has_rgbm_range()) {
    out.rgbm_range = CheckRange("outputs.rgbm_range", spec.rgbm_range(), 1, 65504);
  }
  out.orientation = Choose<engine::Orientation>("outputs.orientation", spec.orientation(),
                                                {{"canonical", engine::Orientation::kCanonical},
                                                 {"filament", engine::Orientation::kFilament},
                                                 {"godot", engine::Orientation::kGodot},
                                                 {"threejs", engine::Orientation::kThreejs},
                                                 {"unity", engine::Orientation::kUnity},
                                                 {"unreal", engine::Orientation::kUnreal}},
                                                engine::Orientation::kCanonical);
  out.mirror = Choose<engine::MirrorAxis>("outputs.mirror", spec.mirror(),
                                          {{"none", engine::MirrorAxis::kNone},
                                           {"x", engine::MirrorAxis::kX},
                                           {"y", engine::MirrorAxis::kY},
                                           {"z", engine::MirrorAxis::kZ}},
                                          engine::MirrorAxis::kNone);
  return out;
}

void CheckOutputsNeeds(const engine::Job& job) {
  if (!job.outputs) return;
  if (job.scene && !job.outputs->containers.empty()) {
    Fail("outputs.containers",
         "not written for a \"scene\": its planned levels are per-material level sets, not one mip "
         "chain (bake the levels `probebake plan` prints as an explicit \"specular\" section to get "
         "containers)");
  }
  if (!job.outputs->image_encodings.empty()) {
    if (job.scene) {
      Fail("outputs.image_encodings",
           "not written for a \"scene\" (bake the planned levels as an explicit \"specular\" "
           "section to get images)");
    }
    if (!job.specular && !job.irradiance) {
      Fail("outputs.image_encodings", "needs `specular` or `irradiance`");
    }
  }
  const engine::OutputsJob& o = *job.outputs;
  const bool cube_images =
      !o.image_encodings.empty() && std::find(o.image_layouts.begin(), o.image_layouts.end(),
                                              engine::ImageLayout::kCube) != o.image_layouts.end();
  if ((o.orientation != engine::Orientation::kCanonical || o.mirror != engine::MirrorAxis::kNone) &&
      !o.Has(engine::Container::kKtx2) && !o.Has(engine::Container::kDds) && !cube_images) {
    Fail(
        o.orientation != engine::Orientation::kCanonical ? "outputs.orientation" : "outputs.mirror",
        "orients the cube files (\"ktx2\", \"dds\", images with layout \"cube\"), and none is "
        "requested (\"exr_mip\", \"gltf\" and the 2-D layouts keep their own orientation)");
  }
  // BC6H in DDS: Direct3D creates a block-compressed texture only with a top level whose sides are
  // multiples of 4 (docs/containers.md, "BC6H"); mips below 4 in such a chain are allowed. The
  // sizes known here are checked here; the ones Resolve derives, by WriteContainers.
  if (o.Has(engine::Container::kDds) && o.dds_format == engine::Ktx2Format::kBc6h) {
    const auto check = [](const std::string& field, int size) {
      if (size % 4 != 0) {
        Fail(field, std::to_string(size) +
                        " is not a multiple of 4, which a BC6H DDS file (outputs.dds_format "
                        "\"bc6h\") needs for its top level");
      }
    };
    if (job.irradiance) check("irradiance.size", job.irradiance->size);
    if (job.specular) {
      const bool per_level = o.mip_chain == engine::MipChain::kPerLevel;
      for (std::size_t i = 0; i < job.specular->levels.size() && (per_level || i == 0); ++i) {
        if (job.specular->levels[i].size)
          check("specular.levels[" + std::to_string(i) + "].size", *job.specular->levels[i].size);
      }
    }
  }
  for (const engine::Container c : job.outputs->containers) {
    const std::string f = "outputs.containers: \"" + std::string(engine::ContainerName(c)) + "\"";
    switch (c) {
      case engine::Container::kKtx2:
      case engine::Container::kDds:
      case engine::Container::kExrMip:
        if (!job.specular && !job.irradiance) Fail(f, "needs `specular` or `irradiance`");
        break;
      case engine::Container::kGltf:
        if (!job.specular) Fail(f, "needs `specular` (the extension's specular images)");
        if (!job.sh || job.sh->order < 3)
          Fail(f, "needs `sh` with order >= 3 (the extension's nine irradiance coefficients)");
        break;
      case engine::Container::kShJson:
        if (!job.sh) Fail(f, "needs `sh`");
        break;
    }
  }
}

}  // namespace

std::span<const engine::Profile> IrradianceProfiles() { return kIrradianceProfiles; }
std::span<const engine::Profile> SpecularProfiles() { return kSpecularProfiles; }

v1::BakeSpec ParseSpecJson(const std::string& json) {
  try {
    return contract::ParseSpecJson(json);
  } catch (const contract::BadInputError& e) {
    throw EngineError(ErrorCode::kInvalidSpec, e.what());
  }
}

std::string SpecToJson(const v1::BakeSpec& spec) { return contract::SpecToJson(spec); }

engine::Job ToEngineJob(const v1::BakeSpec& spec) {
  engine::Job job;
  if (spec.has_input()) {
    const auto& in = spec.input();
    job.input.layout = Choose<engine::Layout>("input.layout", in.layout(),
                                              {{"auto", engine::Layout::kAuto},
                                               {"latlong", engine::Layout::kLatLong},
                                               {"cube_stack", engine::Layout::kCubeStack},
                                               {"cross_h", engine::Layout::kCrossH},
                                               {"cross_v", engine::Layout::kCrossV},
                                               {"faces", engine::Layout::kFaces}},
                                              engine::Layout::kAuto);
    if (in.has_face_size()) {
      job.input.face_size = CheckSize("input.face_size", in.face_size(), engine::kMaxFaceSize);
    }
    if (in.has_rotation_deg()) {
      job.input.rotation_deg = CheckRange("input.rotation_deg", in.rotation_deg(), -360, 360);
    }
    job.input.sanitize = Choose<engine::SanitizePolicy>(
        "input.sanitize", in.sanitize(),
        {{"clamp", engine::SanitizePolicy::kClamp}, {"strict", engine::SanitizePolicy::kStrict}},
        engine::SanitizePolicy::kClamp);
    if (in.has_max_value()) {
      job.input.max_value = CheckRange("input.max_value", in.max_value(), 0, 3.4e38, true);
    }
  }
  if (spec.has_irradiance()) {
    engine::IrradianceJob irr;
    if (spec.irradiance().has_size()) {
      irr.size = CheckSize("irradiance.size", spec.irradiance().size(), engine::kMaxIrradianceSize);
    }
    irr.profile =
        ParseProfile("irradiance.profile", spec.irradiance().profile(), kIrradianceProfiles);
    if (spec.irradiance().has_tolerance()) {
      irr.tolerance = CheckRange("irradiance.tolerance", spec.irradiance().tolerance(),
                                 engine::kMinTolerance, engine::kMaxTolerance);
    }
    job.irradiance = irr;
  }
  if (spec.has_sh()) {
    engine::ShJob sh;
    if (spec.sh().has_order()) {
      const std::uint32_t o = spec.sh().order();
      if (o < 1 || o > static_cast<std::uint32_t>(engine::kMaxShOrder)) {
        Fail("sh.order", std::to_string(o) + " is outside [1, " +
                             std::to_string(engine::kMaxShOrder) + "]");
      }
      sh.order = static_cast<int>(o);
    }
    sh.window = Choose<engine::ShWindow>("sh.window", spec.sh().window(),
                                         {{"none", engine::ShWindow::kNone},
                                          {"hanning", engine::ShWindow::kHanning},
                                          {"lanczos", engine::ShWindow::kLanczos}},
                                         engine::ShWindow::kNone);
    if (spec.sh().has_window_width()) {
      sh.window_width = CheckRange("sh.window_width", spec.sh().window_width(), 0, 64, true);
    }
    job.sh = sh;
  }
  if (spec.has_specular()) {
    const auto& sp = spec.specular();
    engine::SpecularJob s;
    if (sp.lobe().empty()) Fail("specular.lobe", "missing (one of \"ggx\", \"phong\", \"blinn\")");
    s.lobe = Choose<engine::Lobe>(
        "specular.lobe", sp.lobe(),
        {{"ggx", engine::Lobe::kGgx}, {"phong", engine::Lobe::kPhong}, {"blinn", engine::Lobe::kBlinn}},
        engine::Lobe::kGgx);
    if (sp.has_size()) s.size = CheckSize("specular.size", sp.size(), engine::kMaxFaceSize);
    s.profile = ParseProfile("specular.profile", sp.profile(), kSpecularProfiles);
    s.edge_fixup = Choose<engine::EdgeFixup>("specular.edge_fixup", sp.edge_fixup(),
                                             {{"none", engine::EdgeFixup::kNone},
                                              {"blend", engine::EdgeFixup::kBlend},
                                              {"blend2", engine::EdgeFixup::kBlend2},
                                              {"bent", engine::EdgeFixup::kBent},
                                              {"warp", engine::EdgeFixup::kWarp}},
                                             engine::EdgeFixup::kNone);
    if (sp.has_cutoff_epsilon()) {
      s.cutoff_epsilon =
          CheckRange("specular.cutoff_epsilon", sp.cutoff_epsilon(), 0, 0.01, true);
    }
    if (sp.has_tolerance()) {
      s.tolerance = CheckRange("specular.tolerance", sp.tolerance(), engine::kMinTolerance,
                               engine::kMaxTolerance);
    }
    s.lod_mapping = Choose<engine::LodMapping>("specular.lod_mapping", sp.lod_mapping(),
                                               {{"fitted", engine::LodMapping::kFitted},
                                                {"ue4", engine::LodMapping::kUe4},
                                                {"filament", engine::LodMapping::kFilament},
                                                {"talk", engine::LodMapping::kTalk},
                                                {"cmft", engine::LodMapping::kCmft}},
                                               engine::LodMapping::kFitted);
    const bool placed = s.lod_mapping != engine::LodMapping::kFitted;
    if (placed) {
      const bool ggx_mapping = s.lod_mapping == engine::LodMapping::kUe4 ||
                               s.lod_mapping == engine::LodMapping::kFilament;
      if (ggx_mapping != (s.lobe == engine::Lobe::kGgx)) {
        Fail("specular.lod_mapping", "\"" + sp.lod_mapping() + "\" maps " +
                                         (ggx_mapping ? "GGX roughness" : "Phong exponents or Blinn shininess") +
                                         " (lobe is \"" + sp.lobe() + "\")");
      }
      if (s.size && (*s.size < 2 || (*s.size & (*s.size - 1)) != 0)) {
        Fail("specular.size", "the \"" + sp.lod_mapping() +
                                  "\" mapping reads a mip chain, so the top face size must be a "
                                  "power of two of at least 2 (it is " + std::to_string(*s.size) + ")");
      }
    }
    if ((sp.levels_size() < 1 && !placed) || sp.levels_size() > engine::kMaxSpecularLevels) {
      Fail("specular.levels", std::to_string(sp.levels_size()) + " levels; give 1 to " +
                                  std::to_string(engine::kMaxSpecularLevels));
    }
    for (int i = 0; i < sp.levels_size(); ++i) {
      const auto& l = sp.levels(i);
      const std::string f = "specular.levels[" + std::to_string(i) + "]";
      engine::SpecularLevelJob level;
      const char* wanted = s.lobe == engine::Lobe::kGgx     ? "roughness"
                           : s.lobe == engine::Lobe::kPhong ? "exponent"
                                                            : "shininess";
      const int given = l.has_roughness() + l.has_exponent() + l.has_shininess();
      const bool wrong = (s.lobe == engine::Lobe::kGgx && (l.has_exponent() || l.has_shininess())) ||
                         (s.lobe == engine::Lobe::kPhong && (l.has_roughness() || l.has_shininess())) ||
                         (s.lobe == engine::Lobe::kBlinn && (l.has_roughness() || l.has_exponent()));
      if (wrong || (given == 0 && !placed)) {
        Fail(f, std::string("a ") + std::string(engine::LobeName(s.lobe)) + " level gives `" +
                    wanted + "` and nothing else" +
                    (placed ? "" : " (only a fixed specular.lod_mapping places it)"));
      }
      if (l.has_roughness()) level.roughness = CheckRange(f + ".roughness", l.roughness(), 0, 1);
      if (l.has_exponent()) level.exponent = CheckRange(f + ".exponent", l.exponent(), 0, 1e6);
      if (l.has_shininess()) level.shininess = CheckRange(f + ".shininess", l.shininess(), 0, 4e6);
      if (l.has_size()) level.size = CheckSize(f + ".size", l.size(), engine::kMaxFaceSize);
      s.levels.push_back(level);
    }
    job.specular = s;
  }
  job.pixel = Choose<engine::PixelType>(
      "pixel", spec.pixel(),
      {{"float", engine::PixelType::kFloat}, {"half", engine::PixelType::kHalf}},
      engine::PixelType::kFloat);
  if (spec.has_scene()) {
    if (job.irradiance || job.sh || job.specular) {
      Fail("scene", "a spec with \"scene\" gives none of \"irradiance\", \"sh\", \"specular\" "
                    "(the planner derives them from the scene)");
    }
    job.scene = ToSceneJob(spec.scene());  // service/plan_convert.h
  }
  if (!job.scene && !job.irradiance && !job.sh && !job.specular) {
    Fail("spec", "asks for no output (give at least one of irradiance, sh, specular, scene)");
  }
  if (spec.has_outputs()) job.outputs = ParseOutputs(spec.outputs());
  if (spec.has_preview()) {
    const auto& pv = spec.preview();
    engine::PreviewJob p;
    if (pv.roughness_size()) p.roughness.assign(pv.roughness().begin(), pv.roughness().end());
    if (pv.metalness_size()) p.metalness.assign(pv.metalness().begin(), pv.metalness().end());
    if (pv.base_color_size()) {
      if (pv.base_color_size() != 3) Fail("preview.base_color", "needs three values (RGB)");
      for (int c = 0; c < 3; ++c) p.base_color[c] = pv.base_color(c);
    }
    if (pv.has_ao_row()) p.ao_row = pv.ao_row();
    p.ao.assign(pv.ao().begin(), pv.ao().end());
    if (pv.has_ao_roughness()) p.ao_roughness = pv.ao_roughness();
    if (pv.has_sphere_size()) p.sphere_size = static_cast<int>(std::min<std::uint32_t>(pv.sphere_size(), 1u << 20));
    if (pv.has_truth_face_size()) p.truth_face_size = static_cast<int>(std::min<std::uint32_t>(pv.truth_face_size(), 1u << 20));
    if (!pv.correction().empty()) {
      p.correction = Choose<const char*>(
          "preview.correction", pv.correction(),
          {{"none", "none"}, {"frostbite", "frostbite"}, {"fitted", "fitted"}}, "fitted");
    }
    p.exponent.assign(pv.exponent().begin(), pv.exponent().end());
    p.shininess.assign(pv.shininess().begin(), pv.shininess().end());
    job.preview = std::move(p);
    // ValidatePreview, then the checks that need the rest of the job (engine/job/job.h).
    engine::CheckPreviewSpec(job);
  }
  CheckOutputsNeeds(job);
  return job;
}

}  // namespace probebake::service
