// Engine-side job description: what to bake, in engine types. The service and the command line
// convert the proto spec into a Job at the edge (server/service/spec_convert.h); the engine never
// sees protobuf. Resolve() fills every default that depends on the probe, after which the job is
// canonical: equal resolved jobs bake equal bytes, and the cache key is built from it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/job/outputs_job.h"
#include "engine/job/preview_job.h"
#include "engine/math/lod.h"
#include "engine/math/shininess.h"  // GgxEquivalentPhongExponent, used with the level sizes
#include "engine/math/sh.h"

namespace probebake::engine {

enum class Layout { kAuto, kLatLong, kCubeStack, kCrossH, kCrossV, kFaces };
enum class SanitizePolicy { kClamp, kStrict };
enum class Lobe { kGgx, kPhong, kBlinn };
// kDefault is resolved to the best available profile for the output by Resolve().
//   kReference:    the float64 brute force on the CPU (reference.h), the oracle.
//   kHierarchical: OpenCL gather over a moment pyramid of the source
//   (engine/hierarchy/gather_plan.h);
//                  GGX levels and irradiance; the default for both when an OpenCL device is there.
//   kBruteForce:   the reference definition in float32 on OpenCL, with compensated sums.
// The Phong family (lobes phong and blinn; docs/phong.md, engine/pipeline/phong_bake.h):
//   kPhong:        OpenCL gather of the spherical Phong kernel over the moment pyramid, across
//                  faces, with an angular cutoff; the default for phong / blinn with a device.
//   kBentPhong:    kPhong evaluated at bent output directions (the talk's bent Phong kernel).
//   kBox:          solid-angle box reduction of the source to the level size (the talk's box
//   chain). kGaussian:     per-face separable 2D Gaussian blur, clamped at face edges (seams and
//   all).
enum class Profile {
  kDefault,
  kReference,
  kHierarchical,
  kBruteForce,
  kPhong,
  kBentPhong,
  kBox,
  kGaussian
};
enum class EdgeFixup { kNone, kBlend, kBlend2, kBent, kWarp };
enum class PixelType { kFloat, kHalf };

std::string_view LayoutName(Layout v);
std::string_view LobeName(Lobe v);
std::string_view ProfileName(Profile v);
std::string_view EdgeFixupName(EdgeFixup v);
std::string_view PixelTypeName(PixelType v);
std::string_view ShWindowName(ShWindow v);
std::string_view SanitizePolicyName(SanitizePolicy v);

inline constexpr double kDefaultMaxValue = 1e9;
inline constexpr int kDefaultIrradianceSize = 32;
inline constexpr int kDefaultShOrder = 3;
inline constexpr int kMaxFaceSize = 8192;
inline constexpr int kMaxIrradianceSize = 1024;
inline constexpr int kMaxSpecularLevels = 16;

struct InputOptions {
  Layout layout = Layout::kAuto;
  std::optional<int> face_size;
  double rotation_deg = 0.0;
  SanitizePolicy sanitize = SanitizePolicy::kClamp;
  double max_value = kDefaultMaxValue;
};

// Error budgets of the hierarchical profiles (relative RMS against the reference; docs/opencl.md,
// "Error budget"): the range a spec may ask for and the defaults.
// Below 1e-4 a budget can be neither planned for (the far term at the largest opening is 2.8e-5)
// nor checked (the estimates' brute force is within 1e-4 of the reference).
inline constexpr double kMinTolerance = 1e-4;
inline constexpr double kMaxTolerance = 0.1;
inline constexpr double kDefaultSpecularTolerance = 1e-3;
inline constexpr double kDefaultIrradianceTolerance = 1e-3;
// The profiles whose plan follows an error budget: hierarchical (GGX, irradiance), phong and
// bent_phong (the same pyramid plan under the Phong kernel).
constexpr bool IsBudgeted(Profile p) {
  return p == Profile::kHierarchical || p == Profile::kPhong || p == Profile::kBentPhong;
}

struct IrradianceJob {
  int size = kDefaultIrradianceSize;
  Profile profile = Profile::kDefault;
  // The hierarchical profile's error budget; Resolve fills the default and clears it for the
  // other profiles.
  std::optional<double> tolerance;
};

struct ShJob {
  int order = kDefaultShOrder;
  ShWindow window = ShWindow::kNone;
  std::optional<double> window_width;  // default: order
};

// The kernel of one specular level, exactly as the manifest describes it.
struct LevelKernel {
  enum class Type { kMirror, kGgx, kPhong } type = Type::kMirror;
  double alpha = 0.0;               // GGX alpha = roughness^2
  double roughness = 0.0;           // GGX perceptual roughness
  double exponent = 0.0;            // Phong exponent
  std::optional<double> shininess;  // Blinn-Phong shininess, when the level was given as one
};

struct SpecularLevelJob {
  std::optional<double> roughness;
  std::optional<double> exponent;
  std::optional<double> shininess;
  std::optional<int> size;
  // Filled by Resolve():
  LevelKernel kernel;
};

struct SpecularJob {
  Lobe lobe = Lobe::kGgx;
  std::optional<int> size;
  Profile profile = Profile::kDefault;
  EdgeFixup edge_fixup = EdgeFixup::kNone;
  std::vector<SpecularLevelJob> levels;
  // Angular cutoff tolerance of the phong / bent_phong profiles (engine/pipeline/phong_bake.h):
  // source regions where every output's kernel is below epsilon times its peak are left out.
  // Default kDefaultPhongCutoffEpsilon.
  std::optional<double> cutoff_epsilon;
  // The hierarchical profile's error budget per level; Resolve fills the default and clears it
  // for the other profiles.
  std::optional<double> tolerance;
  // The runtime LOD mapping the bake serves (engine/math/lod.h). kFitted: the levels are the
  // spec's and the manifest's mapping is fitted to them. A fixed mapping (an engine's own shader
  // formula) places the levels where that formula reads them: Resolve fills each level's
  // parameter and size (a mip chain from `size`), and an explicit value that the formula does not
  // read at its level is a spec error naming the field.
  LodMapping lod_mapping = LodMapping::kFitted;
};

inline constexpr double kDefaultPhongCutoffEpsilon = 1e-6;

// A scene description (README, "The scene"): what will sample the probe. The planner
// (engine/planner/plan.h) turns it into the irradiance / SH / specular outputs; a job with a scene
// has none of those itself.
enum class SceneDiffuse { kNone, kSh, kIrradiance };
struct SceneMaterial {
  std::string name;
  Lobe lobe = Lobe::kGgx;
  std::vector<double> values;       // roughness (ggx), exponent (phong), shininess (blinn)
  std::optional<double> range_min;  // a range of the same parameter, both ends inclusive
  std::optional<double> range_max;
  bool mirror = false;  // needs the mirror reflection (the source itself)
};
struct SceneJob {
  std::vector<SceneMaterial> materials;
  SceneDiffuse diffuse = SceneDiffuse::kSh;
  int sh_order = kDefaultShOrder;
  bool seamless = true;
  double error_budget = 0.01;                       // relative RMS per level
  std::optional<std::int64_t> memory_budget_bytes;  // texel bytes of everything planned
  Profile profile = Profile::kDefault;              // for every planned output
};

struct Job {
  InputOptions input;
  std::optional<IrradianceJob> irradiance;
  std::optional<ShJob> sh;
  std::optional<SpecularJob> specular;
  PixelType pixel = PixelType::kFloat;
  std::optional<OutputsJob> outputs;  // container files beside the EXR files (absent: none)
  std::optional<SceneJob> scene;      // set: irradiance, sh and specular are derived by the planner
  std::optional<PreviewJob>
      preview;  // preview renders and shading error (engine/preview/preview.h)
};

// Blinn-Phong shininess -> Phong exponent: the fitted L2 match of the two normalised lobes at
// normal incidence (shininess.h FittedPhongExponentForBlinn; s / p -> 4 for large s, 9.8 at s = 1).
double BlinnToPhongExponent(double shininess);

// Face size for a lobe with equivalent Phong exponent p: the smallest power of two with at least
// two texels per lobe standard deviation (1 / sqrt(p) radians) at the face centre, i.e.
// S = 2^ceil(log2(4 sqrt(p))), clamped to [1, max_size].
int LevelSizeForExponent(double p, int max_size);

// True for the profiles that run on OpenCL.
bool NeedsOpenCl(Profile p);

// True for the profiles that filter the Phong lobe only (phong, bent_phong, box, gaussian).
bool IsPhongFamily(Profile p);

// The profile an empty `specular.profile` resolves to: hierarchical (ggx) or phong (phong,
// blinn) with an OpenCL device, reference without one.
Profile DefaultSpecularProfile(Lobe lobe, bool opencl);

// The mirror rule of the fast Phong-family profiles: a level whose lobe standard deviation
// 1 / sqrt(p) is below half a texel of the top level at the face centre (1 / top_size), i.e.
// p > top_size^2, is the source itself ("type": "mirror"; docs/phong.md).
bool PhongLevelIsMirror(double exponent, int top_size);

// The box profile's level size N = 2^round(log2 sqrt(p)), clamped to [1, max_size]: the lobe's
// variance 1 / p then lies between those of the level's own box reduction, 1 / (3 N^2), and of its
// halving read at N, 4 / N^2, the two mips BoxProfileLevel (phong_bake.h) blends.
int BoxLevelSizeForExponent(double p, int max_size);

// Fills the defaults that depend on the probe's face size and turns each level into its kernel.
// Profile defaults: with an OpenCL device (`opencl`), irradiance and GGX levels get kHierarchical,
// Phong/Blinn levels kPhong; without one, kReference. Phong-family profiles apply the mirror rule
// (PhongLevelIsMirror) and the box profile its own level sizes. Throws EngineError(kInvalidSpec)
// naming the field for combinations a spec validator cannot see (a profile that does not support
// the lobe), EngineError(kDevice) for an OpenCL profile asked for where there is no OpenCL device.
void Resolve(Job& job, int probe_face_size, bool opencl = true);

// The checks of a job's preview section that need the rest of the job but not the probe: a
// specular section with levels (or a scene), the column list of the bake's lobe, levels a runtime
// LOD mapping can follow (kInvalidSpec). The spec parser calls it.
void CheckPreviewSpec(const Job& job);
// CheckPreviewSpec and an OpenCL device (kDevice). Resolve() calls it.
void CheckPreviewJob(const Job& job, bool opencl);

// Number of stages a bake of `job` runs: irradiance, sh, one per specular level. 0 for a scene
// job, whose stages are those of the jobs its plan expands to: the plan needs the probe's face
// size, and BakeScene (plan_bake.h) counts them.
int StageCount(const Job& job);

}  // namespace probebake::engine
