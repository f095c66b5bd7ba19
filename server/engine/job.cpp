#include "engine/job.h"

#include <algorithm>
#include <cmath>

#include "engine/errors.h"

namespace probebake::engine {

std::string_view LayoutName(Layout v) {
  switch (v) {
    case Layout::kAuto: return "auto";
    case Layout::kLatLong: return "latlong";
    case Layout::kCubeStack: return "cube_stack";
    case Layout::kCrossH: return "cross_h";
    case Layout::kCrossV: return "cross_v";
    case Layout::kFaces: return "faces";
  }
  return "?";
}
std::string_view LobeName(Lobe v) {
  switch (v) {
    case Lobe::kGgx: return "ggx";
    case Lobe::kPhong: return "phong";
    case Lobe::kBlinn: return "blinn";
  }
  return "?";
}
std::string_view ProfileName(Profile v) {
  switch (v) {
    case Profile::kDefault: return "default";
    case Profile::kReference: return "reference";
    case Profile::kHierarchical: return "hierarchical";
    case Profile::kBruteForce: return "brute_force";
  }
  return "?";
}
std::string_view EdgeFixupName(EdgeFixup v) {
  switch (v) {
    case EdgeFixup::kNone: return "none";
    case EdgeFixup::kBlend: return "blend";
    case EdgeFixup::kBlend2: return "blend2";
    case EdgeFixup::kBent: return "bent";
    case EdgeFixup::kWarp: return "warp";
  }
  return "?";
}
std::string_view PixelTypeName(PixelType v) { return v == PixelType::kHalf ? "half" : "float"; }
std::string_view ShWindowName(ShWindow v) {
  switch (v) {
    case ShWindow::kNone: return "none";
    case ShWindow::kHanning: return "hanning";
    case ShWindow::kLanczos: return "lanczos";
  }
  return "?";
}
std::string_view SanitizePolicyName(SanitizePolicy v) {
  return v == SanitizePolicy::kStrict ? "strict" : "clamp";
}

double BlinnToPhongExponent(double shininess) { return shininess / 4.0; }

double GgxEquivalentPhongExponent(double alpha) {
  const double a2 = std::max(alpha * alpha, 1e-12);
  return std::max(0.0, (2.0 / a2 - 2.0) / 4.0);
}

int LevelSizeForExponent(double p, int max_size) {
  const double want = 4.0 * std::sqrt(std::max(p, 0.0));
  int size = 1;
  while (size < want && size < max_size) size *= 2;
  return std::clamp(size, 1, max_size);
}

bool NeedsOpenCl(Profile p) { return p == Profile::kHierarchical || p == Profile::kBruteForce; }

namespace {

void RequireDevice(Profile p, bool opencl, const char* field) {
  if (NeedsOpenCl(p) && !opencl) {
    throw EngineError(ErrorCode::kDevice, std::string(field) + ": \"" +
                                              std::string(ProfileName(p)) +
                                              "\" runs on OpenCL, and no OpenCL device is configured");
  }
}

}  // namespace

void Resolve(Job& job, int probe_face_size, bool opencl) {
  if (!job.input.face_size) job.input.face_size = probe_face_size;
  if (job.irradiance) {
    if (job.irradiance->profile == Profile::kDefault) {
      job.irradiance->profile = opencl ? Profile::kHierarchical : Profile::kReference;
    }
    RequireDevice(job.irradiance->profile, opencl, "irradiance.profile");
  }
  if (job.sh && !job.sh->window_width) job.sh->window_width = job.sh->order;
  if (!job.specular) return;
  SpecularJob& spec = *job.specular;
  if (spec.profile == Profile::kDefault) {
    spec.profile = opencl && spec.lobe == Lobe::kGgx ? Profile::kHierarchical : Profile::kReference;
  }
  if (spec.profile == Profile::kHierarchical && spec.lobe != Lobe::kGgx) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "specular.profile: \"hierarchical\" filters the ggx lobe only (lobe is \"" +
                          std::string(LobeName(spec.lobe)) + "\")");
  }
  RequireDevice(spec.profile, opencl, "specular.profile");
  if (!spec.size) spec.size = probe_face_size;
  const int max_size = *spec.size;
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
    level.kernel = k;
    if (!level.size) {
      level.size = k.type == LevelKernel::Type::kMirror ? max_size
                                                         : LevelSizeForExponent(p_equiv, max_size);
    }
  }
}

}  // namespace probebake::engine
