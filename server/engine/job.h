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

#include "engine/sh.h"

namespace probebake::engine {

enum class Layout { kAuto, kLatLong, kCubeStack, kCrossH, kCrossV, kFaces };
enum class SanitizePolicy { kClamp, kStrict };
enum class Lobe { kGgx, kPhong, kBlinn };
// kDefault is resolved to the best available profile for the output by Resolve().
//   kReference:    the float64 brute force on the CPU (reference.h), the oracle.
//   kHierarchical: OpenCL gather over a moment pyramid of the source (engine/opencl/gather_plan.h);
//                  GGX levels and irradiance; the default for both when an OpenCL device is there.
//   kBruteForce:   the reference definition in float32 on OpenCL, with compensated sums.
enum class Profile { kDefault, kReference, kHierarchical, kBruteForce };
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

struct IrradianceJob {
  int size = kDefaultIrradianceSize;
  Profile profile = Profile::kDefault;
};

struct ShJob {
  int order = kDefaultShOrder;
  ShWindow window = ShWindow::kNone;
  std::optional<double> window_width;  // default: order
};

// The kernel of one specular level, exactly as the manifest describes it.
struct LevelKernel {
  enum class Type { kMirror, kGgx, kPhong } type = Type::kMirror;
  double alpha = 0.0;                 // GGX alpha = roughness^2
  double roughness = 0.0;             // GGX perceptual roughness
  double exponent = 0.0;              // Phong exponent
  std::optional<double> shininess;    // Blinn-Phong shininess, when the level was given as one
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
};

struct Job {
  InputOptions input;
  std::optional<IrradianceJob> irradiance;
  std::optional<ShJob> sh;
  std::optional<SpecularJob> specular;
  PixelType pixel = PixelType::kFloat;
};

// Blinn-Phong shininess -> Phong exponent (README, "Blinn shininess"): p = s / 4, the
// small-angle match of cos^s(theta/2) and cos^p(theta) at normal incidence.
double BlinnToPhongExponent(double shininess);

// The equivalent Phong exponent of a GGX lobe of alpha (for level sizes only):
// Blinn s = 2 / alpha^2 - 2, then p = s / 4.
double GgxEquivalentPhongExponent(double alpha);

// Face size for a lobe with equivalent Phong exponent p: the smallest power of two with at least
// two texels per lobe standard deviation (1 / sqrt(p) radians) at the face centre, i.e.
// S = 2^ceil(log2(4 sqrt(p))), clamped to [1, max_size].
int LevelSizeForExponent(double p, int max_size);

// True for the profiles that run on OpenCL.
bool NeedsOpenCl(Profile p);

// Fills the defaults that depend on the probe's face size and turns each level into its kernel.
// Profile defaults: with an OpenCL device (`opencl`), irradiance and GGX levels get kHierarchical;
// without one, and for Phong/Blinn lobes, kReference. Throws EngineError(kInvalidSpec) naming the
// field for combinations a spec validator cannot see (a profile that does not support the lobe),
// EngineError(kDevice) for an OpenCL profile asked for where there is no OpenCL device.
void Resolve(Job& job, int probe_face_size, bool opencl = true);

}  // namespace probebake::engine
