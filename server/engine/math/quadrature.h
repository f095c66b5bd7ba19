// Deterministic 1D quadrature used by the LUT bakers and the fitting code: Gauss-Legendre rules
// (nodes by Newton iteration on the Legendre recurrence, accurate to a few ulp) and a composite
// rule over panels. A rule of n nodes integrates polynomials of degree 2n-1 exactly; on a smooth
// integrand the composite rule's error falls like h^(2n).
#pragma once

#include <vector>

namespace probebake::engine {

// Nodes and weights of the n-point Gauss-Legendre rule on [-1, 1].
struct GaussLegendreRule {
  std::vector<double> x;
  std::vector<double> w;
};
GaussLegendreRule MakeGaussLegendre(int n);

// Integral of f over [a, b] with `rule` on `panels` equal panels.
template <typename F>
double IntegrateComposite(const GaussLegendreRule& rule, double a, double b, int panels, F&& f) {
  if (!(b > a) || panels <= 0) return 0.0;
  const double h = (b - a) / panels;
  double sum = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double lo = a + h * p;
    const double mid = lo + 0.5 * h;
    double s = 0.0;
    for (std::size_t k = 0; k < rule.x.size(); ++k) s += rule.w[k] * f(mid + 0.5 * h * rule.x[k]);
    sum += 0.5 * h * s;
  }
  return sum;
}

}  // namespace probebake::engine
