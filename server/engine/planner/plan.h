// The scene planner: a scene's materials in, the minimal set of outputs that serves them out
// (README, "The scene"). No protobuf; the service converts the spec's `scene` into a SceneJob
// (job.h) and the bake expands the plan into ordinary jobs (plan_bake.cpp).
//
// Lobes. Every specular lobe the engine bakes is a radial kernel around the reflection direction
// r (CONVENTIONS, "What each output means"): with c = cos(theta) = r.w,
//   phong(p):   K ∝ max(0, c)^p               (blinn(s): the phong lobe of BlinnToPhongExponent(s))
//   ggx(alpha): K ∝ D(h) max(0, c),  (r.h)^2 = (1 + c) / 2
//   cosine:     K ∝ max(0, c)                 (the irradiance map)
// each normalised to integrate to 1 over the sphere. A filtered level is the spherical convolution
// of the environment with K, so everything below is a 1D integral over theta.
//
// Lobe distance. d(a, b) = |K_a - K_b| / |K_a|, the normalised L2 distance of the two kernels on
// the sphere, |f|^2 = 2 pi int f(theta)^2 sin(theta) dtheta. It is exactly the relative RMS
// difference (over the sphere) of the two filtered cubes for a point light, whose filtered image
// is the kernel itself. A point light has a flat angular power spectrum; natural probes have a
// falling one, which weights the low frequencies where two close lobes agree best, so for them
// the measured difference is smaller (the plan test measures it on a real probe).
//
// Merging and ranges. Within one lobe family, a discrete value is served by an existing level
// when d(value, level) <= budget; otherwise it gets a level (placed at the widest of the next
// values it can also serve, d <= budget for each). A range [lo, hi] is covered by a chain of
// levels lo = v_0 < v_1 < ... < v_k = hi, and the runtime blends the two levels around a value:
//   t = (ln x - ln x_m) / (ln x_{m+1} - ln x_m),  out = (1 - t) L_m + t L_{m+1}
// with x = roughness (ggx) or x = value + 1 (phong exponent, blinn shininess). Each next node is
// the widest one (bisection in ln x) for which the blended kernel (1 - t) K_m + t K_{m+1} stays
// within the budget of K_x for every x between the nodes (checked at kBlendChecks points).
// Families are never merged with each other (each has its own runtime lookup and LUT).
//
// Mirror. A ggx roughness of 0 or `mirror: true` needs the mirror level (the source at the
// probe's face size, no filter). A ggx range starting at 0 starts its chain at the mirror level
// and its first filtered node at r_texel = sqrt(1 / S_probe): a lobe of alpha < 1 / S_probe is
// narrower than a source texel at the face centre (the GGX lobe's angular half-width is ~alpha),
// so its filtered level is the source to within its own texel; below r_texel the runtime blends
// mirror -> first node with t = r / r_texel (not budget-checked: the lobes are sub-texel).
//
// Level size. A level of face size S is looked up by bilinear interpolation; its error against
// the exact filtered value at any direction is the interpolation error of the filtered function.
// For a point light at a face centre (the worst place: texels subtend the largest angle there)
// the filtered image on the face's tangent plane is f(rho) = K(atan rho); with texel pitch
// h = 2 / S, bilinear interpolation leaves e = -(h^2 / 2)(f_xx X + f_yy Y), X, Y = t(1 - t) of
// the texel coordinates, uniform over the texel (E[X^2] = 1/30, E[X Y] = 1/36), so
//   E[e^2] = (h^4 / 4) ((f_xx^2 + f_yy^2) / 180 + (f_xx + f_yy)^2 / 36)
// and, averaged over the azimuth of a radial f (f_xx = f'' cos^2 + (f'/rho) sin^2, ...),
//   e_rel(S) = (h^2 / 2) sqrt( int rho [ (3/4 f''^2 + 1/2 f'' g + 3/4 g^2) / 180
//                                         + (f'' + g)^2 / 36 ] drho / int rho f^2 drho ),
// g = f' / rho, over the face (rho <= 1). The planned size is the smallest power of two with
// e_rel(S) <= budget, at least kMinPlannedSize, at most the probe's face size (a level clamped
// there is marked `capped`: its error is then that of the source's own resolution). A tighter
// budget therefore gives larger sizes (e_rel falls like 1 / S^2). The plan test bakes levels at
// the planned sizes with the float64 reference and measures them at random directions with a
// seamless bilinear lookup (cubemap.h SampleCubeSeamless).
//
// Memory. Bytes are texel bytes: 6 S^2 x 3 channels x (4 float | 2 half) per level and the
// irradiance cube, plus the LUTs (RGB float). A plan over `memory_budget_bytes` is an error that
// names the loosest budget that would fit.
//
// Time. The estimate is pairs / rate for the float64 reference (every output texel times every
// source texel; rate kReferencePairsPerSecond, measured by bench/ on this project's 2-core
// machine: 5.1e10 pairs in ~60 s), kGatherSecondsPerTexel per output texel for the OpenCL
// profiles (docs/opencl.md: ~0.2 s for 1.3e5 output texels), plus the LUT bakes.
#pragma once

#include <cstdint>
#include <glm/vec3.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/cubemap/cubemap.h"
#include "engine/job/job.h"

namespace probebake::engine {

inline constexpr int kMinPlannedSize = 4;
inline constexpr int kBlendChecks = 16;
inline constexpr double kReferencePairsPerSecond = 8.5e8;
inline constexpr double kGatherSecondsPerTexel = 1.5e-6;
inline constexpr int kDfgLutSize = 128;

// A radial lobe as the planner sees it.
struct PlanLobe {
  enum class Kind { kCosine, kPhong, kGgx } kind = Kind::kPhong;
  double exponent = 0.0;  // phong
  double alpha = 0.0;     // ggx
};

// Normalised inner product <K_a, K_b> on the sphere (each K integrates to 1).
double LobeInner(const PlanLobe& a, const PlanLobe& b);
// d(a, b) = |K_a - K_b| / |K_a| (file comment).
double LobeDistance(const PlanLobe& a, const PlanLobe& b);
// |K_x - ((1 - t) K_a + t K_b)| / |K_x|.
double BlendDistance(const PlanLobe& x, const PlanLobe& a, const PlanLobe& b, double t);
// e_rel(S) of the file comment: the predicted relative RMS of a level of face size `size`.
double PredictedLevelError(const PlanLobe& lobe, int size);
// The smallest power of two >= kMinPlannedSize with PredictedLevelError <= budget, clamped to
// max_size (`capped` set when the rule asked for more).
int PlannedSize(const PlanLobe& lobe, double budget, int max_size, bool* capped = nullptr);

// The lobe a material value of `lobe` stands for (roughness / exponent / shininess).
PlanLobe LobeForValue(Lobe lobe, double value);

struct PlannedLevel {
  Lobe family = Lobe::kGgx;  // the lobe model of the material(s) it serves
  bool mirror = false;       // the source itself
  double value = 0.0;        // roughness / exponent / shininess of the level (0 for the mirror)
  int size = 0;
  bool capped = false;
  double predicted_error = 0.0;  // PredictedLevelError at `size` (0 for the mirror)
  std::int64_t bytes = 0;
  double estimated_ms = 0.0;
};

// How one material value (or a range) maps onto the levels. Level indices are positions in
// ScenePlan::levels, which is the order of the manifest's specular.levels.
struct MaterialValueMapping {
  double value = 0.0;
  int level = 0;     // one level (weight 1) ...
  int level_b = -1;  // ... or the blend of `level` and `level_b` with weight t on level_b
  double t = 0.0;
  double distance = 0.0;  // lobe (or blend) distance of what the runtime samples to the value
};
struct MaterialRangeMapping {
  double min = 0.0;
  double max = 0.0;
  std::vector<int> levels;    // the chain, in ascending lobe width
  double max_distance = 0.0;  // the largest blend distance over the range (checked points)
};
struct MaterialPlan {
  std::string name;
  Lobe lobe = Lobe::kGgx;
  std::vector<MaterialValueMapping> values;
  std::optional<MaterialRangeMapping> range;
  std::optional<int> mirror_level;
};

struct PlannedLut {
  std::string model;  // "ggx_dfg" or "ambient_brdf"
  int width = 0;
  int height = 0;
  std::int64_t bytes = 0;
  double estimated_ms = 0.0;
};

struct ScenePlan {
  double error_budget = 0.0;
  int probe_face_size = 0;
  PixelType pixel = PixelType::kFloat;
  std::vector<PlannedLevel> levels;
  std::vector<MaterialPlan> materials;
  SceneDiffuse diffuse = SceneDiffuse::kNone;
  int sh_order = 0;
  int irradiance_size = 0;  // for diffuse "irradiance"
  double irradiance_predicted_error = 0.0;
  EdgeFixup edge_fixup = EdgeFixup::kNone;
  Profile profile = Profile::kDefault;
  std::vector<PlannedLut> luts;
  std::int64_t bytes = 0;
  double estimated_ms = 0.0;
  bool opencl = false;
};

// Plans `scene` for a probe of face size `probe_face_size`. `opencl`: whether the default
// profiles run on OpenCL (changes only the time estimate). Throws EngineError(kInvalidSpec)
// naming the field (scene.materials[i]..., scene.memory_budget_bytes).
ScenePlan PlanScene(const SceneJob& scene, int probe_face_size, PixelType pixel, bool opencl);

// The ordinary jobs the plan bakes: one per lobe family in the order of the plan's levels (the
// mirror level goes with the ggx family), the diffuse outputs with the first. `base` gives the
// input options and the pixel type.
std::vector<Job> ExpandPlan(const ScenePlan& plan, const Job& base);

// The plan as JSON: levels (family, kernel value, size, bytes, predicted error), materials with
// their mappings, the runtime mapping formulas, diffuse, LUTs, totals. The manifest's `scene`.
nlohmann::json PlanJson(const ScenePlan& plan);
// A human-readable table of the same.
std::string PlanText(const ScenePlan& plan);

// The scene's lines of the cache key text (CanonicalKeyText, README "Cache key"), appended to t.
void AppendSceneKeyText(const SceneJob& scene, std::string& t);

}  // namespace probebake::engine
