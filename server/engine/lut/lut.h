// Precomputed BRDF tables: the GGX DFG ("environment BRDF") 2D LUT of the split sum, in its
// single- and multi-scatter forms (docs/formulas.md 5.1-5.2, 5.5), and tri-Ace's AmbientBRDF volume
// texture for Gotanda's normalised Blinn-Phong (docs/formulas.md 6).
//
// Both are integrals over the light direction l of a BRDF times n.l for a view v at mu = n.v,
// evaluated by the same deterministic quadrature, in the frame n = +z, v = (sqrt(1 - mu^2), 0, mu):
//
//   1. Change of variables l -> h (l = 2 (v.h) h - v, dl = 4 (v.h) dw_h), then h is written with
//      the inverse CDF of the lobe's NDF, exactly as importance sampling would do:
//        GGX:   xi = tan^2(theta_h) / (tan^2(theta_h) + alpha^2)   (pdf(h) = D(h) (n.h))
//        Blinn: xi = cos^(s+2)(theta_h)                           (pdf(h) ∝ (n.h)^(s+1))
//      so the integrand is the bounded importance-sampling estimator f cos / pdf(l). Instead of
//      Monte Carlo points, (xi, phi) is integrated by Gauss-Legendre on smooth pieces:
//   2. The polar variable is y = -log(1 - xi) for GGX (tan^2 theta_h = alpha^2 expm1(y)) and
//      y = -log(xi) for Blinn (cos theta_h = exp(-y / (s + 2))); in both the measure is
//      e^-y dy, which spreads the lobe over y ~ 1 whatever alpha or s (no clustering near 0 or 1).
//   3. With h = (sin t cos phi, sin t sin phi, cos t), n.l = 2 (v.h)(n.h) - mu = P cos(phi) + Q,
//      P = sin(2t) sqrt(1 - mu^2), Q = mu cos(2t): the support n.l > 0 is phi in
//      [-phi_max, phi_max], phi_max = acos(-Q / P), and the integrand is even in phi.
//      The support has kinks in t at t_a = pi/4 - theta_v/2 (below it every phi is inside) and
//      t_b = pi/4 + theta_v/2 (above it none), theta_v = acos(mu). Gotanda's 1/max(n.l, n.v)
//      adds a kink along n.l = mu, i.e. cos(phi_1) = mu tan(t) / sqrt(1 - mu^2), for t < theta_v.
//      Every piece between these breakpoints (in y and in phi) is integrated separately, and
//      each y piece is mapped by y = y0 + L (3u^2 - 2u^3), which turns the |y - y_break|^(3/2)
//      of a shrinking support into a smooth function of u. For GGX the phi range is further cut
//      where n.l = alpha 4^k, k = 0, 1, ... (the Smith term's branch points sit near n.l = 0 for
//      small alpha). So the Gauss-Legendre rules only see smooth integrands (accuracy: see
//      HemisphereQuadrature).
//
// Texel conventions (both tables): n.v axis mu_i = (i + 0.5) / width (texel centres, never 0);
// row j of the image (counted from the top, i.e. the first row in memory) holds the second axis at
// its texel centre (j + 0.5) / height. A shader samples (mu, axis value in [0, 1]) with bilinear
// filtering and clamp-to-edge; Lookup() below does exactly that on the CPU.
#pragma once

#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/base/executor.h"
#include "engine/job/job.h"

namespace probebake::engine {

// Gauss-Legendre orders of the quadrature above (per piece). With the defaults every value of
// either table on a 32 x 32 grid of its axes agrees with a rule of 24 (theta) x 32 (phi) nodes on
// quarter-width panels to < 4.5e-9 absolute (measured; lut_test checks < 1e-8 at sampled points).
struct HemisphereQuadrature {
  int theta_order = 12;  // nodes per y panel
  double y_panel = 1.0;  // panel width in y (the lobe spreads over y ~ 1)
  int phi_order = 10;    // nodes per phi piece
  double y_max = 45.0;   // e^-45 = 3e-20: the rest of the lobe is below any float's ulp
};

// ---------------------------------------------------------------------------------------------
// GGX DFG (split-sum environment BRDF, Karis 2013; Filament's DFV form)
//
//   A(mu, alpha) = integral_H D(h) V(l, v) (1 - F_c) (n.l) dl
//   B(mu, alpha) = integral_H D(h) V(l, v) F_c (n.l) dl,    F_c = (1 - v.h)^5
// so the single-scatter specular albedo for Schlick Fresnel is F0 A + f90 B, and E_ss = A + B is
// the white-furnace albedo (F = 1). V is Smith's visibility G / (4 (n.l)(n.v)):
//   height-correlated (Heitz 2014, Filament): V = 0.5 / (n.v sqrt((n.l)^2 (1-a2) + a2)
//                                                       + n.l sqrt((n.v)^2 (1-a2) + a2))
//   separable Schlick-Smith with k = alpha/2 (Karis's UE4 IBL LUT): G1(x) = x / (x (1-k) + k).
// Closed form at alpha = 0 (h = n, l the mirror direction, V = 1 / (4 mu^2)):
//   A = 1 - (1 - mu)^5, B = (1 - mu)^5.
// ---------------------------------------------------------------------------------------------
enum class SmithVisibility { kHeightCorrelated, kSchlickUe4 };

struct DfgValue {
  double a = 0.0;  // F0 scale
  double b = 0.0;  // f90 bias
};

// One point: mu = n.v in (0, 1], roughness = perceptual roughness in [0, 1] (alpha = roughness^2).
DfgValue IntegrateDfg(double mu, double roughness,
                      SmithVisibility visibility = SmithVisibility::kHeightCorrelated,
                      const HemisphereQuadrature& quadrature = {});

// Cosine-weighted average of E_ss = A + B over mu (Kulla & Conty 2017's E_avg):
//   E_avg(alpha) = 2 integral_0^1 E_ss(mu) mu dmu   (2 x 16-point Gauss-Legendre in u, mu = u^2).
double DfgAverageAlbedo(double roughness,
                        SmithVisibility visibility = SmithVisibility::kHeightCorrelated,
                        const HemisphereQuadrature& quadrature = {});

// The two stored forms (the LUT is baked once; the form only selects what the channels hold):
//   kSingleScatter: R = A, G = B, B = 0.
//       specular = LD(r) * (F0 * R + f90 * G)                                 (Karis 2013)
//   kMultiScatter:  R = B (the F_c-weighted part), G = A + B = E_ss, B = E_avg(roughness)
//                   (constant along each row).
//       FssEss = mix(R, G, F0) = F0 A + B (f90 = 1), Ess = G, Ems = 1 - G, and then either
//       Fdez-Aguera 2019:  Favg = F0 + (1 - F0)/21, Fms = FssEss Favg / (1 - Ems Favg),
//                          specular = FssEss LD + Fms Ems E/pi;
//       Filament:          specular = mix(R, G, F0) LD * (1 + F0 (1/G - 1));
//       Kulla-Conty 2017:  f_ms(mu_o, mu_i) = (1 - E(mu_o))(1 - E(mu_i)) / (pi (1 - E_avg)),
//                          E from G, E_avg from B.
//   Filament's DFV_Multiscatter stores the same R and G.
enum class DfgForm { kSingleScatter, kMultiScatter };

struct DfgLutOptions {
  int width = 128;   // mu axis
  int height = 128;  // perceptual roughness axis
  SmithVisibility visibility = SmithVisibility::kHeightCorrelated;
  HemisphereQuadrature quadrature;
};

struct DfgLut {
  int width = 0;
  int height = 0;
  SmithVisibility visibility = SmithVisibility::kHeightCorrelated;
  std::vector<double> a, b;   // row-major, height * width
  std::vector<double> e_avg;  // one per row
  double Mu(int i) const { return (i + 0.5) / width; }
  double Roughness(int j) const { return (j + 0.5) / height; }
  // Bilinear lookup with clamp-to-edge (what a shader's texture fetch returns).
  DfgValue Lookup(double mu, double roughness) const;
  // Interleaved RGB float pixels of one form, row 0 first.
  std::vector<float> Rgb(DfgForm form) const;
};

// Bakes the table (rows in parallel on `executor` if given).
DfgLut BakeDfgLut(const DfgLutOptions& options, Executor* executor = nullptr);

// The EXR (RGB, width x height, row j = roughness (j + 0.5)/height from the top).
std::string EncodeDfgLutExr(const DfgLut& lut, DfgForm form, PixelType pixel);

// Fdez-Aguera's multi-scatter split for a scalar F0 from a kMultiScatter texel (R, G):
// returns {FssEss, Fms * Ems}, the weights of LD and of E/pi. With F0 = 1 they sum to 1.
struct MultiScatterWeights {
  double single = 0.0;
  double multi = 0.0;
};
MultiScatterWeights FdezAgueraMultiScatter(double f0, double dfg_r, double dfg_g);

// ---------------------------------------------------------------------------------------------
// AmbientBRDF (tri-Ace S8; Gotanda 2010 normalised Blinn-Phong, Schlick Fresnel on v.h):
//   A(mu, s, F0) = integral_H K(s) F(F0, v.h) (n.h)^s / max(n.l, n.v) (n.l) dl
//   K(s) = (s + 2) / (4 pi (2 - 2^(-s/2)))                                  (exact)
// F = F0 + (1 - F0) F_c = F0 (1 - F_c) + F_c is affine in F0 and nothing else depends on F0, so
//   A = F0 a(mu, s) + b(mu, s),   a = integral K (1 - F_c)(n.h)^s (n.l)/max,  b = ... F_c ...
// exactly. A volume texture over (mu, s, F0) therefore needs exactly two F0 slices, F0 = 0 (= b)
// and F0 = 1 (= a + b): linear interpolation between them along W is exact, and more slices add
// nothing (they would only be needed for a Fresnel that is not affine in F0, e.g. from an IOR).
// The pair (a, b) is the same information as a 2-channel 2D texture (Karis's scale/bias form).
// Closed form at mu = 1, F0 = 1 (then max(n.l, n.v) = 1 and F = 1):
//   A = 2 (s + 2^(-s/2)) / ((2 - 2^(-s/2)) (s + 4)).
// ---------------------------------------------------------------------------------------------
double GotandaNormalization(double s);       // exact K(s)
double GotandaNormalizationFit(double s);    // published linear fit 0.0397436 s + 0.0856832
double AmbientBrdfAlbedoAtNormal(double s);  // the closed form above

struct AmbientBrdfValue {
  double a = 0.0;  // F0 scale
  double b = 0.0;  // bias
  double At(double f0) const { return f0 * a + b; }
};

// One point: mu = n.v in (0, 1], shininess s >= 0.
AmbientBrdfValue IntegrateAmbientBrdf(double mu, double s,
                                      const HemisphereQuadrature& quadrature = {});

// Axes: mu_i = (i + 0.5) / mu_size; shininess on a log scale, row k holds
// w_k = (k + 0.5) / shininess_size and log2 s = log2_s_max * w, i.e. s in [1, 2^log2_s_max]
// (default 2^17 = 131072, which covers the talk's 1e4-1e5 range). A shader samples at
// (mu, log2(s) / log2_s_max). F0 is the third axis: see AmbientBrdfTable::VolumeSlices().
struct AmbientBrdfAxes {
  int mu_size = 32;
  int shininess_size = 32;
  double log2_s_max = 17.0;
};

struct AmbientBrdfTable {
  AmbientBrdfAxes axes;
  std::vector<double> a, b;  // row-major, shininess_size rows of mu_size
  double Mu(int i) const { return (i + 0.5) / axes.mu_size; }
  double Shininess(int k) const;
  // Bilinear lookup in (mu, log2 s / log2_s_max) with clamp-to-edge, then F0 a + b.
  double Lookup(double mu, double s, double f0) const;
  // The volume texture: depth 2, slice 0 is F0 = 0 (b), slice 1 is F0 = 1 (a + b), each
  // shininess_size rows of mu_size, slice-major. With texel-centre addressing a shader samples
  // depth coordinate 0.25 + 0.5 F0, where trilinear filtering reproduces F0 a + b exactly.
  std::vector<float> VolumeSlices() const;
};

AmbientBrdfTable BakeAmbientBrdf(const AmbientBrdfAxes& axes = {},
                                 const HemisphereQuadrature& quadrature = {},
                                 Executor* executor = nullptr);

// kScaleBias: width mu_size, height shininess_size, R = a, G = b, B = a + b (= A at F0 = 1).
// kVolumeSlices: width mu_size, height 2 * shininess_size, the two slices of VolumeSlices()
// stacked top (F0 = 0) to bottom (F0 = 1), grey (R = G = B = A).
enum class AmbientBrdfLayout { kScaleBias, kVolumeSlices };
std::string EncodeAmbientBrdfExr(const AmbientBrdfTable& table, AmbientBrdfLayout layout,
                                 PixelType pixel);

// ---------------------------------------------------------------------------------------------
// A C / C++ header holding a table as text:
//   /* <comment> */
//   #define <SYMBOL>_WIDTH w, <SYMBOL>_HEIGHT h, <SYMBOL>_CHANNELS c
//   static const float <symbol>[h][w][c] = {...};
// Values are printed with 9 significant digits (%.9e), which round-trips every float exactly.
// `symbol` must be a C identifier (EngineError kInvalidSpec otherwise).
std::string LutToCHeader(std::string_view symbol, std::string_view comment, int width, int height,
                         int channels, std::span<const float> values);

// The DFG LUT in one form as a header (2 channels: R and G of the form; for kMultiScatter the
// E_avg column is emitted as a separate [height] array <symbol>_e_avg).
std::string DfgLutCHeader(const DfgLut& lut, DfgForm form, std::string_view symbol);

// The tables above depend on nothing but their options, so an engine context bakes each one once
// (default quadrature and visibility) and every later job reuses it: a batch or a daemon slot pays
// for a LUT on its first scene job only. Thread-safe; a caller asking for a table being baked
// waits for it.
class LutMemo {
 public:
  DfgLut Dfg(int width, int height, Executor* executor);
  AmbientBrdfTable AmbientBrdf(Executor* executor);

 private:
  std::mutex mutex_;
  std::map<std::pair<int, int>, DfgLut> dfg_;
  std::optional<AmbientBrdfTable> ambient_;
};

}  // namespace probebake::engine
