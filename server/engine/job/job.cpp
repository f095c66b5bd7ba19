#include "engine/job/job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/base/errors.h"
#include "engine/math/shininess.h"

namespace probebake::engine {

std::string_view LayoutName(Layout v) {
  switch (v) {
    case Layout::kAuto:
      return "auto";
    case Layout::kLatLong:
      return "latlong";
    case Layout::kCubeStack:
      return "cube_stack";
    case Layout::kCrossH:
      return "cross_h";
    case Layout::kCrossV:
      return "cross_v";
    case Layout::kFaces:
      return "faces";
  }
  return "?";
}
std::string_view LobeName(Lobe v) {
  switch (v) {
    case Lobe::kGgx:
      return "ggx";
    case Lobe::kPhong:
      return "phong";
    case Lobe::kBlinn:
      return "blinn";
  }
  return "?";
}
std::string_view ProfileName(Profile v) {
  switch (v) {
    case Profile::kDefault:
      return "default";
    case Profile::kReference:
      return "reference";
    case Profile::kHierarchical:
      return "hierarchical";
    case Profile::kBruteForce:
      return "brute_force";
    case Profile::kPhong:
      return "phong";
    case Profile::kBentPhong:
      return "bent_phong";
    case Profile::kBox:
      return "box";
    case Profile::kGaussian:
      return "gaussian";
  }
  return "?";
}
std::string_view EdgeFixupName(EdgeFixup v) {
  switch (v) {
    case EdgeFixup::kNone:
      return "none";
    case EdgeFixup::kBlend:
      return "blend";
    case EdgeFixup::kBlend2:
      return "blend2";
    case EdgeFixup::kBent:
      return "bent";
    case EdgeFixup::kWarp:
      return "warp";
  }
  return "?";
}
std::string_view PixelTypeName(PixelType v) { return v == PixelType::kHalf ? "half" : "float"; }
std::string_view ShWindowName(ShWindow v) {
  switch (v) {
    case ShWindow::kNone:
      return "none";
    case ShWindow::kHanning:
      return "hanning";
    case ShWindow::kLanczos:
      return "lanczos";
  }
  return "?";
}
std::string_view SanitizePolicyName(SanitizePolicy v) {
  return v == SanitizePolicy::kStrict ? "strict" : "clamp";
}

double BlinnToPhongExponent(double shininess) { return FittedPhongExponentForBlinn(shininess); }


int LevelSizeForExponent(double p, int max_size) {
  const double want = 4.0 * std::sqrt(std::max(p, 0.0));
  int size = 1;
  while (size < want && size < max_size) size *= 2;
  return std::clamp(size, 1, max_size);
}

bool NeedsOpenCl(Profile p) {
  return p == Profile::kHierarchical || p == Profile::kBruteForce || p == Profile::kPhong ||
         p == Profile::kBentPhong;
}

bool IsPhongFamily(Profile p) {
  return p == Profile::kPhong || p == Profile::kBentPhong || p == Profile::kBox ||
         p == Profile::kGaussian;
}

Profile DefaultSpecularProfile(Lobe lobe, bool opencl) {
  if (!opencl) return Profile::kReference;
  return lobe == Lobe::kGgx ? Profile::kHierarchical : Profile::kPhong;
}

bool PhongLevelIsMirror(double exponent, int top_size) {
  return exponent > static_cast<double>(top_size) * static_cast<double>(top_size);
}

int BoxLevelSizeForExponent(double p, int max_size) {
  const double want = std::round(0.5 * std::log2(std::max(p, 1.0)));
  const int e = static_cast<int>(std::clamp(want, 0.0, 30.0));
  return std::clamp(1 << e, 1, max_size);
}

namespace {

std::string Num6(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

void RequireDevice(Profile p, bool opencl, const char* field) {
  if (NeedsOpenCl(p) && !opencl) {
    throw EngineError(ErrorCode::kDevice,
                      std::string(field) + ": \"" + std::string(ProfileName(p)) +
                          "\" runs on OpenCL, and no OpenCL device is configured");
  }
}

// The error budget of the profiles that plan for one (IsBudgeted): the default when the spec gives
// none; the other profiles have no budget to spend (their bounds are fixed, docs/opencl.md) and
// drop it.
void ResolveTolerance(Profile p, double fallback, const char* output,
                      std::optional<double>& tolerance) {
  if (!IsBudgeted(p)) {
    tolerance.reset();
  } else if (!tolerance) {
    tolerance = fallback;
  } else if (!(*tolerance >= kMinTolerance && *tolerance <= kMaxTolerance)) {
    throw EngineError(ErrorCode::kInvalidSpec, std::string(output) +
                                                   ".tolerance: " + std::to_string(*tolerance) +
                                                   " is outside [0.0001, 0.1]");
  }
}

// A fixed LOD mapping's levels (SpecularJob::lod_mapping): a mip chain from spec.size, level i
// holding the parameter the mapping reads at level i. Explicit levels must agree with it.
void PlaceFixedMappingLevels(SpecularJob& spec) {
  const LodMapping mapping = spec.lod_mapping;
  const std::string name = "\"" + std::string(LodMappingName(mapping)) + "\"";
  const bool ggx_mapping = mapping == LodMapping::kUe4 || mapping == LodMapping::kFilament;
  if (ggx_mapping != (spec.lobe == Lobe::kGgx)) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.lod_mapping: " + name + " maps " +
                          (ggx_mapping ? "GGX roughness" : "Phong exponents or Blinn shininess") +
                          " (lobe is \"" + std::string(LobeName(spec.lobe)) + "\")");
  }
  const int top = *spec.size;
  if (top < 2 || (top & (top - 1)) != 0) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.size: the " + name +
                          " mapping reads a mip chain, so the top face size must be a power of "
                          "two of at least 2 (it is " +
                          std::to_string(top) + ")");
  }
  const int chain = FixedMappingLevelCount(LodMapping::kUe4, top);  // down to 1 x 1
  const int count = spec.levels.empty() ? FixedMappingLevelCount(mapping, top)
                                        : static_cast<int>(spec.levels.size());
  if (count < 2 || count > chain || count > kMaxSpecularLevels) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.levels: the " + name + " mapping needs 2 to " +
                          std::to_string(std::min(chain, kMaxSpecularLevels)) +
                          " levels of a mip chain from " + std::to_string(top) + " (it has " +
                          std::to_string(count) + ")");
  }
  if (mapping == LodMapping::kUe4 && count < 3) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.levels: the \"ue4\" mapping puts roughness 1 on the second-last "
                      "level, so a chain of " +
                          std::to_string(count) +
                          " has no level below roughness 1 (give at least 3 levels)");
  }
  const LodParameter parameter = spec.lobe == Lobe::kGgx     ? LodParameter::kRoughness
                                 : spec.lobe == Lobe::kPhong ? LodParameter::kPhongExponent
                                                             : LodParameter::kBlinnShininess;
  const SpecularLod lod = FixedSpecularLod(mapping, parameter, top, count);
  spec.levels.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    SpecularLevelJob& level = spec.levels[static_cast<std::size_t>(i)];
    const std::string field = "specular.levels[" + std::to_string(i) + "]";
    const int size = top >> i;
    if (level.size && *level.size != size) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        field + ".size: the " + name + " mapping reads level " + std::to_string(i) +
                            " as mip " + std::to_string(i) + " of the chain, " + "face size " +
                            std::to_string(size) + " (it is " + std::to_string(*level.size) + ")");
    }
    level.size = size;
    const double want = lod.values[static_cast<std::size_t>(i)];
    std::optional<double>& given = spec.lobe == Lobe::kGgx     ? level.roughness
                                   : spec.lobe == Lobe::kPhong ? level.exponent
                                                               : level.shininess;
    if (given) {
      // The value the formula reads there, to 1e-3 in the warped parameter (roughness, or log2
      // of an exponent or shininess), and reaching level i: a value in a clamped, flat stretch
      // of the formula (UE4's below roughness 0.001) reaches the level without being its lobe.
      const bool same_value =
          std::abs(LodWarp(parameter, *given) - LodWarp(parameter, want)) <=
          1e-3 * (parameter == LodParameter::kRoughness ? 1.0 : 1.0 / std::log(2.0));
      if (!same_value || !(std::abs(lod.LevelFor(*given) - i) <= 1e-3 || *given == want)) {
        throw EngineError(ErrorCode::kInvalidSpec,
                          field + "." + std::string(LodParameterName(parameter)) + ": the " + name +
                              " mapping reads level " + std::to_string(i) + " at " +
                              std::string(LodParameterName(parameter)) + " " + Num6(want) +
                              ", and " + Num6(*given) + " maps to level " +
                              Num6(lod.LevelFor(*given)) +
                              " (leave the value out and the bake places it)");
      }
    }
    given = want;
  }
}

}  // namespace

int StageCount(const Job& job) {
  int specular = job.specular ? static_cast<int>(job.specular->levels.size()) : 0;
  // A fixed LOD mapping with no listed levels places its chain from the size (Resolve).
  if (job.specular && specular == 0 && job.specular->lod_mapping != LodMapping::kFitted &&
      job.specular->size) {
    specular = FixedMappingLevelCount(job.specular->lod_mapping, *job.specular->size);
  }
  return (job.irradiance ? 1 : 0) + (job.sh ? 1 : 0) + specular;
}

void Resolve(Job& job, int probe_face_size, bool opencl) {
  if (!job.input.face_size) job.input.face_size = probe_face_size;
  CheckPreviewJob(job, opencl);
  if (job.irradiance) {
    if (job.irradiance->profile == Profile::kDefault) {
      job.irradiance->profile = opencl ? Profile::kHierarchical : Profile::kReference;
    }
    if (IsPhongFamily(job.irradiance->profile)) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        "irradiance.profile: \"" +
                            std::string(ProfileName(job.irradiance->profile)) +
                            "\" is a specular Phong profile (use reference, hierarchical or "
                            "brute_force)");
    }
    RequireDevice(job.irradiance->profile, opencl, "irradiance.profile");
    ResolveTolerance(job.irradiance->profile, kDefaultIrradianceTolerance, "irradiance",
                     job.irradiance->tolerance);
  }
  if (job.sh && !job.sh->window_width) job.sh->window_width = job.sh->order;
  if (!job.specular) return;
  SpecularJob& spec = *job.specular;
  if (spec.profile == Profile::kDefault) spec.profile = DefaultSpecularProfile(spec.lobe, opencl);
  if (IsPhongFamily(spec.profile) && spec.lobe == Lobe::kGgx) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.profile: \"" + std::string(ProfileName(spec.profile)) +
                          "\" filters the phong and blinn lobes only (lobe is \"ggx\")");
  }
  if (spec.profile == Profile::kBentPhong &&
      (spec.edge_fixup == EdgeFixup::kBent || spec.edge_fixup == EdgeFixup::kWarp)) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.edge_fixup: \"" + std::string(EdgeFixupName(spec.edge_fixup)) +
                          "\" moves the output directions, which \"bent_phong\" already bends "
                          "(use none, blend or blend2 with it)");
  }
  if (spec.profile == Profile::kHierarchical && spec.lobe != Lobe::kGgx) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.profile: \"hierarchical\" filters the ggx lobe only (lobe is \"" +
                          std::string(LobeName(spec.lobe)) + "\")");
  }
  RequireDevice(spec.profile, opencl, "specular.profile");
  ResolveTolerance(spec.profile, kDefaultSpecularTolerance, "specular", spec.tolerance);
  if (spec.profile == Profile::kPhong || spec.profile == Profile::kBentPhong) {
    if (!spec.cutoff_epsilon) spec.cutoff_epsilon = kDefaultPhongCutoffEpsilon;
  } else {
    spec.cutoff_epsilon.reset();
  }
  if (!spec.size) spec.size = probe_face_size;
  const int max_size = *spec.size;
  if (spec.lod_mapping != LodMapping::kFitted) PlaceFixedMappingLevels(spec);
  for (std::size_t i = 0; i < spec.levels.size(); ++i) {
    SpecularLevelJob& level = spec.levels[i];
    const std::string field = "specular.levels[" + std::to_string(i) + "]";
    LevelKernel k;
    double p_equiv = 0.0;
    switch (spec.lobe) {
      case Lobe::kGgx:
        if (!level.roughness || level.exponent || level.shininess) {
          throw EngineError(ErrorCode::kInvalidSpec,
                            field + ": a ggx level gives `roughness` (and nothing else)");
        }
        k.roughness = *level.roughness;
        k.alpha = k.roughness * k.roughness;
        k.type = k.alpha == 0.0 ? LevelKernel::Type::kMirror : LevelKernel::Type::kGgx;
        p_equiv = GgxEquivalentPhongExponent(k.alpha);
        break;
      case Lobe::kPhong:
        if (!level.exponent || level.roughness || level.shininess) {
          throw EngineError(ErrorCode::kInvalidSpec,
                            field + ": a phong level gives `exponent` (and nothing else)");
        }
        k.type = LevelKernel::Type::kPhong;
        k.exponent = *level.exponent;
        p_equiv = k.exponent;
        break;
      case Lobe::kBlinn:
        if (!level.shininess || level.roughness || level.exponent) {
          throw EngineError(ErrorCode::kInvalidSpec,
                            field + ": a blinn level gives `shininess` (and nothing else)");
        }
        k.type = LevelKernel::Type::kPhong;
        k.shininess = *level.shininess;
        k.exponent = BlinnToPhongExponent(*level.shininess);
        p_equiv = k.exponent;
        break;
    }
    const bool fast_phong = IsPhongFamily(spec.profile);
    if (fast_phong && PhongLevelIsMirror(k.exponent, max_size)) k.type = LevelKernel::Type::kMirror;
    level.kernel = k;
    if (!level.size && spec.profile == Profile::kBox && k.type == LevelKernel::Type::kPhong) {
      level.size = BoxLevelSizeForExponent(p_equiv, max_size);
    }
    if (!level.size) {
      level.size =
          k.type == LevelKernel::Type::kMirror ? max_size : LevelSizeForExponent(p_equiv, max_size);
    }
  }
}

void CheckPreviewJob(const Job& job, bool opencl) {
  if (!job.preview) return;
  CheckPreviewSpec(job);
  if (!opencl) {
    throw EngineError(ErrorCode::kDevice,
                      "preview: renders on OpenCL, and there is no OpenCL device (Debian: "
                      "pocl-opencl-icd)");
  }
}

void CheckPreviewSpec(const Job& job) {
  if (!job.preview) return;
  const PreviewJob& p = *job.preview;
  ValidatePreview(p);
  if (job.scene) {
    // Each material's spheres take its own lobe's columns (engine/preview/preview.h); the
    // preview's column lists are the single-lobe form.
    if (!p.exponent.empty() || !p.shininess.empty() || p.roughness != PreviewJob{}.roughness) {
      const char* field = !p.exponent.empty()    ? "exponent"
                          : !p.shininess.empty() ? "shininess"
                                                 : "roughness";
      throw EngineError(ErrorCode::kInvalidSpec,
                        std::string("preview.") + field +
                            ": a scene preview's columns are each material's own values (give "
                            "only metalness, base_color, sphere_size, truth_face_size)");
    }
  } else {
    if (!job.specular ||
        (job.specular->levels.empty() && job.specular->lod_mapping == LodMapping::kFitted)) {
      throw EngineError(ErrorCode::kInvalidSpec,
                        "preview: needs a specular section with at least one level, or a scene "
                        "(the preview lights its spheres with the specular levels)");
    }
    const Lobe lobe = job.specular->lobe;
    const std::string lobe_name(LobeName(lobe));
    const auto refuse = [&](const char* field, const char* wanted) {
      throw EngineError(ErrorCode::kInvalidSpec, std::string("preview.") + field +
                                                     ": the bake's lobe is \"" + lobe_name +
                                                     "\", whose columns are preview." + wanted);
    };
    const char* wanted = lobe == Lobe::kGgx     ? "roughness"
                         : lobe == Lobe::kPhong ? "exponent"
                                                : "shininess";
    if (lobe != Lobe::kPhong && !p.exponent.empty()) refuse("exponent", wanted);
    if (lobe != Lobe::kBlinn && !p.shininess.empty()) refuse("shininess", wanted);
    // The roughness list has a default; a non-default one on a phong or blinn bake was given.
    if (lobe != Lobe::kGgx && p.roughness != PreviewJob{}.roughness) refuse("roughness", wanted);
    // The preview shades through the manifest's mapping, which needs the levels in order of
    // increasing lobe width (lod.h FitSpecularLod): refused here, before anything is baked.
    const auto& levels = job.specular->levels;
    for (std::size_t i = 1; i < levels.size(); ++i) {
      const auto value = [&](const SpecularLevelJob& l) {
        const std::optional<double>& v = lobe == Lobe::kGgx     ? l.roughness
                                         : lobe == Lobe::kPhong ? l.exponent
                                                                : l.shininess;
        return v.value_or(0.0);
      };
      const LodParameter param = lobe == Lobe::kGgx     ? LodParameter::kRoughness
                                 : lobe == Lobe::kPhong ? LodParameter::kPhongExponent
                                                        : LodParameter::kBlinnShininess;
      if (job.specular->lod_mapping == LodMapping::kFitted &&
          !LodNodesIncrease(LodWarp(param, value(levels[i - 1])),
                            LodWarp(param, value(levels[i])))) {
        throw EngineError(ErrorCode::kInvalidSpec,
                          "specular.levels[" + std::to_string(i) + "]." + wanted +
                              ": a preview shades through the runtime LOD mapping, which needs "
                              "the levels in order of increasing lobe width (" +
                              (lobe == Lobe::kGgx ? "increasing roughness"
                                                  : "decreasing " + std::string(wanted)) +
                              ", distinct in float32)");
      }
    }
  }
}

}  // namespace probebake::engine
