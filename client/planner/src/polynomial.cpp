#include "curb/planner/polynomial.hpp"

#include <cmath>

namespace curb {

Polynomial Polynomial::Quintic(double x0, double v0, double a0, double x1, double v1, double a1,
                               double duration_s) {
  const double t = duration_s;
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  // Residuals of the end conditions after the terms fixed by the start conditions.
  const double h0 = x1 - (x0 + v0 * t + 0.5 * a0 * t2);
  const double h1 = v1 - (v0 + a0 * t);
  const double h2 = a1 - a0;
  return Polynomial({x0, v0, 0.5 * a0, (10.0 * h0 - 4.0 * h1 * t + 0.5 * h2 * t2) / t3,
                     (-15.0 * h0 + 7.0 * h1 * t - h2 * t2) / t4, (6.0 * h0 - 3.0 * h1 * t + 0.5 * h2 * t2) / t5});
}

Polynomial Polynomial::Quartic(double x0, double v0, double a0, double v1, double a1, double duration_s) {
  const double t = duration_s;
  const double h1 = v1 - (v0 + a0 * t);
  const double h2 = a1 - a0;
  return Polynomial({x0, v0, 0.5 * a0, (3.0 * h1 - h2 * t) / (3.0 * t * t), (h2 * t - 2.0 * h1) / (4.0 * t * t * t),
                     0.0});
}

namespace {
// Coefficients of the `derivative`-th derivative.
std::array<double, 6> Derive(const std::array<double, 6>& c, int derivative) {
  std::array<double, 6> d = c;
  for (int k = 0; k < derivative; ++k) {
    for (int i = 0; i < 5; ++i) d[i] = d[i + 1] * (i + 1);
    d[5] = 0.0;
  }
  return d;
}
}  // namespace

double Polynomial::Eval(double t_s, int derivative) const {
  if (derivative < 0 || derivative > 5) return 0.0;
  const std::array<double, 6> d = Derive(c_, derivative);
  double v = 0.0;
  for (int i = 5; i >= 0; --i) v = v * t_s + d[i];
  return v;
}

double Polynomial::SquaredDerivativeIntegral(int derivative, double duration_s) const {
  if (derivative < 0 || derivative > 5) return 0.0;
  const std::array<double, 6> d = Derive(c_, derivative);
  // (sum_i d_i t^i)^2 = sum_{i,j} d_i d_j t^(i+j); integrate term by term.
  double total = 0.0;
  for (int i = 0; i < 6; ++i) {
    if (d[i] == 0.0) continue;
    for (int j = 0; j < 6; ++j) {
      if (d[j] == 0.0) continue;
      const int n = i + j + 1;
      total += d[i] * d[j] * std::pow(duration_s, n) / n;
    }
  }
  return total;
}

}  // namespace curb
