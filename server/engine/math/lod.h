// Runtime LOD mappings: which (fractional) mip level a shader samples for a given lobe, and the
// inverse the baker uses to know what each level must hold (docs/formulas.md 4.4 and 5.4, the
// talk's S28). Bake and shader must use the same function; each mapping serialises its formula and
// constants for the manifest's "specular.lod" ({"formula": ..., "constants": {...}}).
//
// Level indices: 0 is the top (largest) level, level_count - 1 the smallest.
//
// 1. Resolution-matched Phong chain: level m (face size N_m = w / 2^m) holds the Phong exponent
//    whose lobe it can represent. The engine's size rule (job.h LevelSizeForExponent: two texels
//    per lobe standard deviation 1/sqrt(p) at the face centre, S >= 4 sqrt(p)) gives
//    p_m = (N_m / 4)^2, i.e. level = log2 w - 1/2 log2 p - 2 at the nodes. Between two levels the
//    shader blends trilinearly, (1 - t) P_m + t P_{m+1}; which t best stands for an exponent p
//    between p_{m+1} and p_m is fitted, not assumed:
//      * each level is modelled as a normalised Phong lobe of its effective exponent: the stored
//        exponent widened by the bilinear reconstruction of the level's texels (a tent of width
//        D = 2 / N_m adds variance D^2 / 6 per axis to the lobe's 1/p):
//        1 / p_eff = 1 / p_m + D^2 / 6;
//      * t*(p) minimises the L2 distance between K_p and (1 - t) K_m + t K_{m+1} (normalised
//        lobes on the sphere, <K_p, K_q> = (p + 1)(q + 1) / (2 pi (p + q + 1))), which by
//        Cauchy-Schwarz bounds the error for any environment; in closed form
//        t* = <K_p - K_m, K_{m+1} - K_m> / |K_{m+1} - K_m|^2;
//      * a*(p) = m + t*(p) is regressed (least squares over log-spaced p) on the form
//        a = log2 w - k log2 p + c of docs/formulas.md 4.4; the residual max |a - a*| (in levels)
//        is kept with the fit.
//    FitResolutionMatchedLod does this for any list of level exponents (so also for a spec's own
//    levels; a box level holds its exponent by construction, phong_bake.h BoxProfileLevel).
// 2. Gloss chain (ModifiedCubeMapGen / cmft): level m of M holds p_m = 2^(GS g_m + GB),
//    g_m = 1 - m / (M - 1); the shader inverse is a(x) = (M - 1)(1 - (log2 x - GB) / GS). When the
//    chain is indexed by Blinn shininess the level holds the Phong exponent fitted to
//    s_m = 2^(GS g_m + GB) (shininess.h), and a() takes s.
// 3. GGX, UE4's ComputeReflectionCaptureMipFromRoughness (the chosen mapping):
//      level_from_1x1 = R - S log2(max(r, 0.001)),  level = (M - 1) - level_from_1x1
//    with R = 1 (REFLECTION_CAPTURE_ROUGHEST_MIP), S = 1.2 (..._ROUGHNESS_MIP_SCALE), r the
//    perceptual roughness and M the level count (UE4's CubemapMaxMip is that count); the inverse
//    (bake side) is r = 2^((R - level_from_1x1) / S). Roughness 1 lands on the 2 x 2 level.
#pragma once

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

namespace probebake::engine {

// Normalised-lobe inner product <K_p, K_q> on the sphere (K_p = (p+1)/(2 pi) max(0, cos)^p).
double PhongLobeInner(double p, double q);

// The exponents of the engine's resolution-matched Phong chain: p_m = (N_m / 4)^2.
std::vector<double> PhongChainExponents(int top_size, int level_count);
// The exponent with the bilinear reconstruction of a level of face size n: 1/(1/p + (2/n)^2/6).
double WithBilinearReconstruction(double p, int face_size);

// a*(p): the fractional level whose trilinear blend is the L2-closest to K_p, given the
// effective exponent of each level (strictly decreasing). Clamped to [0, levels - 1].
double OptimalLevelForExponent(std::span<const double> level_exponents, double p);

struct ResolutionMatchedLod {
  int top_size = 0;           // w, face size of level 0
  int level_count = 0;        // M
  double slope = 0.5;         // k
  double offset = -2.0;       // c
  double max_residual = 0.0;  // max |a - a*| over the fitted range, in levels
  // level = clamp(log2 w - k log2 p + c, 0, M - 1)
  double LevelForExponent(double p) const;
  // p = 2^((log2 w + c - level) / k), unclamped
  double ExponentForLevel(double level) const;
  // Blinn shininess through the fitted exponent (shininess.h).
  double LevelForShininess(double s) const;
  double ShininessForLevel(double level) const;
  nlohmann::json ToManifest() const;
};

// Fits the form above for a chain of `level_exponents` (as stored; strictly decreasing, one per
// level, level 0 of face size top_size, each next level half the size). With
// `add_bilinear` the effective exponents are WithBilinearReconstruction(p_m, N_m).
// samples_per_level log-spaced p per level interval enter the regression.
ResolutionMatchedLod FitResolutionMatchedLod(int top_size, std::span<const double> level_exponents,
                                             bool add_bilinear = true, int samples_per_level = 32);

struct GlossChainLod {
  int level_count = 0;         // M >= 2
  double gloss_scale = 10.0;   // GS
  double gloss_bias = 1.0;     // GB
  bool blinn_indexed = false;  // the values x are Blinn shininess (else Phong exponents)
  // x_m = 2^(GS (1 - m/(M-1)) + GB)
  double ValueForLevel(double level) const;
  // a(x) = (M-1)(1 - (log2 x - GB)/GS), clamped to [0, M-1]
  double LevelForValue(double x) const;
  // The Phong exponent the level must be filtered with.
  double PhongExponentForLevel(double level) const;
  nlohmann::json ToManifest() const;
};

struct GgxLod {
  int level_count = 0;           // M
  double roughest_level = 1.0;   // R
  double roughness_scale = 1.2;  // S
  // level = clamp((M - 1) - (R - S log2(max(r, 0.001))), 0, M - 1)
  double LevelForRoughness(double roughness) const;
  // r = 2^((R - ((M - 1) - level)) / S), unclamped
  double RoughnessForLevel(double level) const;
  nlohmann::json ToManifest() const;
};

}  // namespace probebake::engine
