#include "engine/lut/lut.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>

#include "engine/base/errors.h"
#include "engine/image/image.h"
#include "engine/math/quadrature.h"

namespace probebake::engine {

namespace {

constexpr double kPi = std::numbers::pi;

struct Rules {
  GaussLegendreRule theta;
  GaussLegendreRule phi;
};

Rules MakeRules(const HemisphereQuadrature& q) {
  if (q.theta_order < 1 || q.phi_order < 1 || !(q.y_panel > 0.0) || !(q.y_max > 0.0)) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "HemisphereQuadrature: orders must be >= 1 and y_panel, y_max > 0");
  }
  return {MakeGaussLegendre(q.theta_order), MakeGaussLegendre(q.phi_order)};
}

// Half-width of the set {phi : P cos(phi) + Q > T} (symmetric about 0), P >= 0.
double SupportHalfWidth(double p, double q, double t) {
  if (!(p > 0.0)) return q > t ? kPi : 0.0;
  const double x = (t - q) / p;
  if (x >= 1.0) return 0.0;
  if (x <= -1.0) return kPi;
  return std::acos(x);
}

// Gauss-Legendre over [lo, hi] of f(phi) (0 for an empty interval).
template <typename F>
void IntegratePhi(const GaussLegendreRule& rule, double lo, double hi, F&& f) {
  if (!(hi > lo)) return;
  const double half = 0.5 * (hi - lo), mid = 0.5 * (hi + lo);
  for (std::size_t k = 0; k < rule.x.size(); ++k) f(mid + half * rule.x[k], half * rule.w[k]);
}

// The polar part shared by both tables: integral over y in [0, y_end] of e^-y g(y) dy, with the
// y axis split at `breaks`, each piece mapped to u in [0, 1] and cut into panels of about
// q.y_panel in y. g(y, weight) accumulates.
template <typename G>
void IntegrateY(const Rules& rules, const HemisphereQuadrature& q, std::vector<double> breaks,
                double y_end, G&& g) {
  y_end = std::min(y_end, q.y_max);
  breaks.push_back(0.0);
  breaks.push_back(y_end);
  std::vector<double> ys;
  for (double b : breaks)
    if (b >= 0.0 && b <= y_end && std::isfinite(b)) ys.push_back(b);
  std::sort(ys.begin(), ys.end());
  for (std::size_t k = 0; k + 1 < ys.size(); ++k) {
    const double lo = ys[k], len = ys[k + 1] - ys[k];
    if (!(len > 0.0)) continue;
    // y = lo + len (3u^2 - 2u^3): where the phi-support starts or stops shrinking the phi-integral
    // behaves like |y - y_break|^(3/2); in u that becomes |u|^3, smooth enough for Gauss-Legendre.
    // dy/du = 6 len u (1 - u) peaks at 1.5 len, hence the 1.5 in the panel count.
    const int panels = std::max(1, static_cast<int>(std::ceil(1.5 * len / q.y_panel)));
    const double h = 1.0 / panels;
    for (int p = 0; p < panels; ++p) {
      const double mid = h * (p + 0.5);
      for (std::size_t n = 0; n < rules.theta.x.size(); ++n) {
        const double u = mid + 0.5 * h * rules.theta.x[n];
        const double y = lo + len * u * u * (3.0 - 2.0 * u);
        const double dy_du = 6.0 * len * u * (1.0 - u);
        g(y, 0.5 * h * rules.theta.w[n] * dy_du * std::exp(-y));
      }
    }
  }
}

double SmithVisibilityTerm(SmithVisibility kind, double n_dot_v, double n_dot_l, double alpha) {
  const double a2 = alpha * alpha;
  if (kind == SmithVisibility::kHeightCorrelated) {
    const double lambda_v = n_dot_l * std::sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    const double lambda_l = n_dot_v * std::sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    return 0.5 / (lambda_v + lambda_l);
  }
  const double k = 0.5 * alpha;
  const double g1v = n_dot_v / (n_dot_v * (1.0 - k) + k);
  const double g1l = n_dot_l / (n_dot_l * (1.0 - k) + k);
  return g1v * g1l / (4.0 * n_dot_l * n_dot_v);
}

double Pow5(double x) {
  const double x2 = x * x;
  return x2 * x2 * x;
}

DfgValue IntegrateDfgWith(const Rules& rules, const HemisphereQuadrature& q, double mu,
                          double roughness, SmithVisibility visibility) {
  mu = std::clamp(mu, 1e-9, 1.0);
  const double alpha = roughness * roughness;
  if (!(alpha > 0.0)) return {1.0 - Pow5(1.0 - mu), Pow5(1.0 - mu)};
  const double a2 = alpha * alpha;
  const double sv = std::sqrt(std::max(0.0, 1.0 - mu * mu));
  const double theta_v = std::acos(mu);
  // y(t) = log1p(tan^2 t / alpha^2).
  auto y_of = [&](double t) {
    const double tn = std::tan(t);
    return std::log1p(tn * tn / a2);
  };
  const double t_b = 0.25 * kPi + 0.5 * theta_v;
  const double y_end = t_b >= 0.5 * kPi ? q.y_max : y_of(t_b);
  DfgValue out;
  IntegrateY(rules, q, {y_of(0.25 * kPi - 0.5 * theta_v)}, y_end, [&](double y, double wy) {
    const double tan2 = a2 * std::expm1(y);
    const double c = 1.0 / std::sqrt(1.0 + tan2);
    const double sn = std::sqrt(tan2 / (1.0 + tan2));
    const double p = 2.0 * c * sn * sv, qq = mu * (c * c - sn * sn);
    double sa = 0.0, sb = 0.0;
    auto term = [&](double phi, double wphi) {
      const double v_dot_h = sv * sn * std::cos(phi) + mu * c;
      const double n_dot_l = std::max(0.0, 2.0 * v_dot_h * c - mu);
      if (!(n_dot_l > 0.0)) return;
      const double g =
          4.0 * SmithVisibilityTerm(visibility, mu, n_dot_l, alpha) * n_dot_l * v_dot_h / c;
      const double fc = Pow5(1.0 - v_dot_h);
      sa += wphi * (1.0 - fc) * g;
      sb += wphi * fc * g;
    };
    // V n.l has branch points at n.l = +-i alpha / sqrt(1 - a2) (from sqrt((n.l)^2 (1-a2) + a2)):
    // for small alpha they sit close to the edge n.l = 0 of the support, which would slow
    // Gauss-Legendre down there. The phi range is cut where n.l = 0, alpha, 4 alpha, 16 alpha ...,
    // so each piece is no longer than a few times its distance to the branch points.
    double hi = SupportHalfWidth(p, qq, 0.0);
    for (double t = alpha; hi > 0.0; t *= 4.0) {
      const double lo = t >= 1.0 ? 0.0 : std::min(hi, SupportHalfWidth(p, qq, t));
      IntegratePhi(rules.phi, lo, hi, term);
      hi = lo;
    }
    out.a += wy * sa / kPi;
    out.b += wy * sb / kPi;
  });
  return out;
}

AmbientBrdfValue IntegrateAmbientWith(const Rules& rules, const HemisphereQuadrature& q, double mu,
                                      double s) {
  mu = std::clamp(mu, 1e-9, 1.0);
  s = std::max(s, 0.0);
  const double sv = std::sqrt(std::max(0.0, 1.0 - mu * mu));
  const double theta_v = std::acos(mu);
  // y(t) = -(s + 2) log cos t.
  auto y_of = [&](double t) { return -(s + 2.0) * std::log(std::cos(t)); };
  const double t_b = 0.25 * kPi + 0.5 * theta_v;
  const double y_end = t_b >= 0.5 * kPi ? q.y_max : y_of(t_b);
  // 8 pi K(s) / (s + 2) = 2 / (2 - 2^(-s/2)): the constant of the estimator (header derivation).
  const double scale = 2.0 / (2.0 - std::exp2(-0.5 * s));
  AmbientBrdfValue out;
  IntegrateY(rules, q, {y_of(0.25 * kPi - 0.5 * theta_v), y_of(theta_v)}, y_end,
             [&](double y, double wy) {
               const double c = std::exp(-y / (s + 2.0));
               const double sn = std::sqrt(-std::expm1(-2.0 * y / (s + 2.0)));
               const double p = 2.0 * c * sn * sv, qq = mu * (c * c - sn * sn);
               const double phi_max = SupportHalfWidth(p, qq, 0.0);
               const double phi_1 = std::min(phi_max, SupportHalfWidth(p, qq, mu));
               double sa = 0.0, sb = 0.0;
               auto term = [&](double phi, double wphi) {
                 const double v_dot_h = sv * sn * std::cos(phi) + mu * c;
                 const double n_dot_l = std::max(0.0, 2.0 * v_dot_h * c - mu);
                 const double e = v_dot_h * n_dot_l / (c * std::max(n_dot_l, mu));
                 const double fc = Pow5(1.0 - v_dot_h);
                 sa += wphi * (1.0 - fc) * e;
                 sb += wphi * fc * e;
               };
               IntegratePhi(rules.phi, 0.0, phi_1, term);
               IntegratePhi(rules.phi, phi_1, phi_max, term);
               out.a += wy * scale * sa / kPi;
               out.b += wy * scale * sb / kPi;
             });
  return out;
}

double AverageAlbedoWith(const Rules& rules, const HemisphereQuadrature& q, double roughness,
                         SmithVisibility visibility) {
  // mu = u^2 resolves the steep part of E_ss near grazing mu for small alpha (2 x 16 nodes agree
  // with 64 x 16 unsubstituted panels to < 2e-9).
  const GaussLegendreRule mu_rule = MakeGaussLegendre(16);
  return 2.0 * IntegrateComposite(mu_rule, 0.0, 1.0, 2, [&](double u) {
           const double mu = u * u;
           const DfgValue v = IntegrateDfgWith(rules, q, mu, roughness, visibility);
           return (v.a + v.b) * mu * 2.0 * u;
         });
}

// Bilinear fetch with texel-centre addressing and clamp-to-edge of a row-major table.
double Bilinear(const std::vector<double>& t, int width, int height, double u, double v) {
  const double fx = std::clamp(u * width - 0.5, 0.0, width - 1.0);
  const double fy = std::clamp(v * height - 0.5, 0.0, height - 1.0);
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const int x1 = std::min(x0 + 1, width - 1), y1 = std::min(y0 + 1, height - 1);
  const double tx = fx - x0, ty = fy - y0;
  auto at = [&](int x, int y) { return t[static_cast<std::size_t>(y) * width + x]; };
  const double top = at(x0, y0) + (at(x1, y0) - at(x0, y0)) * tx;
  const double bot = at(x0, y1) + (at(x1, y1) - at(x0, y1)) * tx;
  return top + (bot - top) * ty;
}

void ForRows(int rows, Executor* executor, const std::function<void(int)>& row) {
  if (executor == nullptr) {
    for (int j = 0; j < rows; ++j) row(j);
    return;
  }
  executor->ParallelFor(static_cast<std::size_t>(rows), 1, [&](std::size_t lo, std::size_t hi) {
    for (std::size_t j = lo; j < hi; ++j) row(static_cast<int>(j));
  });
}

void CheckTableSize(int w, int h, const char* what) {
  if (w < 1 || h < 1 || w > 4096 || h > 4096) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      std::string(what) + ": table sizes must be in [1, 4096]");
  }
}

}  // namespace

// ----------------------------------- DFG ------------------------------------------------------

DfgValue IntegrateDfg(double mu, double roughness, SmithVisibility visibility,
                      const HemisphereQuadrature& quadrature) {
  return IntegrateDfgWith(MakeRules(quadrature), quadrature, mu, roughness, visibility);
}

double DfgAverageAlbedo(double roughness, SmithVisibility visibility,
                        const HemisphereQuadrature& quadrature) {
  return AverageAlbedoWith(MakeRules(quadrature), quadrature, roughness, visibility);
}

DfgValue DfgLut::Lookup(double mu, double roughness) const {
  return {Bilinear(a, width, height, mu, roughness), Bilinear(b, width, height, mu, roughness)};
}

std::vector<float> DfgLut::Rgb(DfgForm form) const {
  std::vector<float> rgb(static_cast<std::size_t>(width) * height * 3);
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * width + i;
      if (form == DfgForm::kSingleScatter) {
        rgb[3 * k] = static_cast<float>(a[k]);
        rgb[3 * k + 1] = static_cast<float>(b[k]);
        rgb[3 * k + 2] = 0.0f;
      } else {
        rgb[3 * k] = static_cast<float>(b[k]);
        rgb[3 * k + 1] = static_cast<float>(a[k] + b[k]);
        rgb[3 * k + 2] = static_cast<float>(e_avg[j]);
      }
    }
  return rgb;
}

DfgLut BakeDfgLut(const DfgLutOptions& options, Executor* executor) {
  CheckTableSize(options.width, options.height, "DFG LUT");
  const Rules rules = MakeRules(options.quadrature);
  DfgLut lut;
  lut.width = options.width;
  lut.height = options.height;
  lut.visibility = options.visibility;
  const std::size_t n = static_cast<std::size_t>(lut.width) * lut.height;
  lut.a.resize(n);
  lut.b.resize(n);
  lut.e_avg.resize(lut.height);
  ForRows(lut.height, executor, [&](int j) {
    const double r = lut.Roughness(j);
    for (int i = 0; i < lut.width; ++i) {
      const DfgValue v =
          IntegrateDfgWith(rules, options.quadrature, lut.Mu(i), r, options.visibility);
      lut.a[static_cast<std::size_t>(j) * lut.width + i] = v.a;
      lut.b[static_cast<std::size_t>(j) * lut.width + i] = v.b;
    }
    lut.e_avg[j] = AverageAlbedoWith(rules, options.quadrature, r, options.visibility);
  });
  return lut;
}

std::string EncodeDfgLutExr(const DfgLut& lut, DfgForm form, PixelType pixel) {
  const std::vector<float> rgb = lut.Rgb(form);
  return EncodeExr(lut.width, lut.height, rgb, pixel);
}

MultiScatterWeights FdezAgueraMultiScatter(double f0, double dfg_r, double dfg_g) {
  const double fss_ess = f0 * dfg_g + (1.0 - f0) * dfg_r;
  const double ess = dfg_g, ems = 1.0 - ess;
  const double f_avg = f0 + (1.0 - f0) / 21.0;
  const double fms = fss_ess * f_avg / (1.0 - ems * f_avg);
  return {fss_ess, fms * ems};
}

// ----------------------------------- AmbientBRDF ----------------------------------------------

double GotandaNormalization(double s) {
  return (s + 2.0) / (4.0 * kPi * (2.0 - std::exp2(-0.5 * s)));
}

double GotandaNormalizationFit(double s) { return 0.0397436 * s + 0.0856832; }

double AmbientBrdfAlbedoAtNormal(double s) {
  const double e = std::exp2(-0.5 * s);
  return 2.0 * (s + e) / ((2.0 - e) * (s + 4.0));
}

AmbientBrdfValue IntegrateAmbientBrdf(double mu, double s, const HemisphereQuadrature& quadrature) {
  return IntegrateAmbientWith(MakeRules(quadrature), quadrature, mu, s);
}

double AmbientBrdfTable::Shininess(int k) const {
  return std::exp2(axes.log2_s_max * (k + 0.5) / axes.shininess_size);
}

double AmbientBrdfTable::Lookup(double mu, double s, double f0) const {
  const double w = std::log2(std::max(s, 1e-300)) / axes.log2_s_max;
  const double va = Bilinear(a, axes.mu_size, axes.shininess_size, mu, w);
  const double vb = Bilinear(b, axes.mu_size, axes.shininess_size, mu, w);
  return f0 * va + vb;
}

std::vector<float> AmbientBrdfTable::VolumeSlices() const {
  const std::size_t n = a.size();
  std::vector<float> v(2 * n);
  for (std::size_t k = 0; k < n; ++k) {
    v[k] = static_cast<float>(b[k]);
    v[n + k] = static_cast<float>(a[k] + b[k]);
  }
  return v;
}

AmbientBrdfTable BakeAmbientBrdf(const AmbientBrdfAxes& axes,
                                 const HemisphereQuadrature& quadrature, Executor* executor) {
  CheckTableSize(axes.mu_size, axes.shininess_size, "AmbientBRDF table");
  if (!(axes.log2_s_max > 0.0) || axes.log2_s_max > 30.0) {
    throw EngineError(ErrorCode::kInvalidSpec, "AmbientBRDF table: log2_s_max must be in (0, 30]");
  }
  const Rules rules = MakeRules(quadrature);
  AmbientBrdfTable t;
  t.axes = axes;
  const std::size_t n = static_cast<std::size_t>(axes.mu_size) * axes.shininess_size;
  t.a.resize(n);
  t.b.resize(n);
  ForRows(axes.shininess_size, executor, [&](int k) {
    const double s = t.Shininess(k);
    for (int i = 0; i < axes.mu_size; ++i) {
      const AmbientBrdfValue v = IntegrateAmbientWith(rules, quadrature, t.Mu(i), s);
      t.a[static_cast<std::size_t>(k) * axes.mu_size + i] = v.a;
      t.b[static_cast<std::size_t>(k) * axes.mu_size + i] = v.b;
    }
  });
  return t;
}

std::string EncodeAmbientBrdfExr(const AmbientBrdfTable& table, AmbientBrdfLayout layout,
                                 PixelType pixel) {
  const int w = table.axes.mu_size, h = table.axes.shininess_size;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  if (layout == AmbientBrdfLayout::kScaleBias) {
    std::vector<float> rgb(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      rgb[3 * k] = static_cast<float>(table.a[k]);
      rgb[3 * k + 1] = static_cast<float>(table.b[k]);
      rgb[3 * k + 2] = static_cast<float>(table.a[k] + table.b[k]);
    }
    return EncodeExr(w, h, rgb, pixel);
  }
  const std::vector<float> slices = table.VolumeSlices();
  std::vector<float> rgb(3 * slices.size());
  for (std::size_t k = 0; k < slices.size(); ++k)
    rgb[3 * k] = rgb[3 * k + 1] = rgb[3 * k + 2] = slices[k];
  return EncodeExr(w, 2 * h, rgb, pixel);
}

// ----------------------------------- C headers ------------------------------------------------

std::string LutToCHeader(std::string_view symbol, std::string_view comment, int width, int height,
                         int channels, std::span<const float> values) {
  const bool valid = !symbol.empty() &&
                     (std::isalpha(static_cast<unsigned char>(symbol[0])) || symbol[0] == '_') &&
                     std::all_of(symbol.begin(), symbol.end(), [](char ch) {
                       return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
                     });
  if (!valid) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "LUT header: symbol '" + std::string(symbol) + "' is not a C identifier");
  }
  if (width < 1 || height < 1 || channels < 1 ||
      values.size() != static_cast<std::size_t>(width) * height * channels) {
    throw EngineError(ErrorCode::kInvalidSpec,
                      "LUT header: values must hold width * height * channels floats");
  }
  std::string upper(symbol);
  for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  std::string out = "/*\n";
  std::size_t pos = 0;
  while (pos <= comment.size()) {
    const std::size_t nl = comment.find('\n', pos);
    const std::string_view line = comment.substr(pos, nl == std::string_view::npos ? nl : nl - pos);
    out += " * ";
    out += line;
    out += '\n';
    if (nl == std::string_view::npos) break;
    pos = nl + 1;
  }
  out += " */\n";
  out += "#ifndef " + upper + "_H_\n#define " + upper + "_H_\n\n";
  out += "#define " + upper + "_WIDTH " + std::to_string(width) + "\n";
  out += "#define " + upper + "_HEIGHT " + std::to_string(height) + "\n";
  out += "#define " + upper + "_CHANNELS " + std::to_string(channels) + "\n\n";
  out += "static const float " + std::string(symbol) + "[" + std::to_string(height) + "][" +
         std::to_string(width) + "][" + std::to_string(channels) + "] = {\n";
  char buf[32];
  for (int j = 0; j < height; ++j) {
    out += "  {";
    for (int i = 0; i < width; ++i) {
      out += i == 0 ? "{" : ", {";
      for (int c = 0; c < channels; ++c) {
        const std::size_t k = (static_cast<std::size_t>(j) * width + i) * channels + c;
        std::snprintf(buf, sizeof(buf), "%s%.9ef", c == 0 ? "" : ", ",
                      static_cast<double>(values[k]));
        out += buf;
      }
      out += "}";
    }
    out += j + 1 < height ? "},\n" : "}\n";
  }
  out += "};\n\n#endif  /* " + upper + "_H_ */\n";
  return out;
}

std::string DfgLutCHeader(const DfgLut& lut, DfgForm form, std::string_view symbol) {
  const std::vector<float> rgb = lut.Rgb(form);
  std::vector<float> rg(static_cast<std::size_t>(lut.width) * lut.height * 2);
  for (std::size_t k = 0; k < rg.size() / 2; ++k) {
    rg[2 * k] = rgb[3 * k];
    rg[2 * k + 1] = rgb[3 * k + 1];
  }
  const std::string vis = lut.visibility == SmithVisibility::kHeightCorrelated
                              ? "height-correlated Smith"
                              : "separable Schlick-Smith k = alpha/2";
  std::string comment = "GGX DFG LUT (" + vis + "), generated by probebake.\n";
  comment += "Index [j][i]: n.v = (i + 0.5) / WIDTH, perceptual roughness = (j + 0.5) / HEIGHT.\n";
  if (form == DfgForm::kSingleScatter) {
    comment += "Channels: [0] = A (F0 scale), [1] = B (f90 bias); specular = LD * (F0 A + f90 B).";
  } else {
    comment +=
        "Channels: [0] = B (F_c-weighted), [1] = A + B (E_ss); FssEss = mix([0], [1], F0).\n";
    comment += "<symbol>_e_avg[j] = E_avg = 2 int E_ss(mu) mu dmu (Kulla-Conty).";
  }
  std::string out = LutToCHeader(symbol, comment, lut.width, lut.height, 2, rg);
  if (form == DfgForm::kMultiScatter) {
    const std::size_t endif = out.rfind("#endif");
    std::string extra = "static const float " + std::string(symbol) + "_e_avg[" +
                        std::to_string(lut.height) + "] = {";
    char buf[32];
    for (int j = 0; j < lut.height; ++j) {
      std::snprintf(buf, sizeof(buf), "%s%.9ef", j == 0 ? "" : ", ",
                    static_cast<double>(static_cast<float>(lut.e_avg[j])));
      extra += buf;
    }
    extra += "};\n\n";
    out.insert(endif, extra);
  }
  return out;
}

DfgLut LutMemo::Dfg(int width, int height, Executor* executor) {
  std::lock_guard lock(mutex_);
  auto it = dfg_.find({width, height});
  if (it == dfg_.end()) {
    DfgLutOptions options;
    options.width = width;
    options.height = height;
    it = dfg_.emplace(std::pair{width, height}, BakeDfgLut(options, executor)).first;
  }
  return it->second;
}

AmbientBrdfTable LutMemo::AmbientBrdf(Executor* executor) {
  std::lock_guard lock(mutex_);
  if (!ambient_) ambient_ = BakeAmbientBrdf(AmbientBrdfAxes{}, HemisphereQuadrature{}, executor);
  return *ambient_;
}

}  // namespace probebake::engine
