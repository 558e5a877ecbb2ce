// Polynomials in time for the sampling planner: quintic lateral d(t) and quartic
// longitudinal s(t) profiles with closed-form boundary conditions and jerk integrals.
#pragma once

#include <array>

namespace curb {

/// p(t) = sum_i c_i t^i for i = 0..5 (unused high coefficients are zero), t in seconds.
class Polynomial {
 public:
  /// The zero polynomial.
  Polynomial() = default;
  /// A polynomial with the given coefficients c_0 .. c_5.
  explicit Polynomial(const std::array<double, 6>& coefficients) : c_(coefficients) {}

  /// A quintic from (x, x', x'') at t = 0 to (x, x', x'') at t = duration_s (> 0).
  static Polynomial Quintic(double x0, double v0, double a0, double x1, double v1, double a1,
                            double duration_s);
  /// A quartic from (x, x', x'') at t = 0 to (x', x'') at t = duration_s (> 0); the end
  /// position is free.
  static Polynomial Quartic(double x0, double v0, double a0, double v1, double a1, double duration_s);

  /// The `derivative`-th derivative (0 = value, 1 = velocity, ..., 3 = jerk) at t.
  double Eval(double t_s, int derivative = 0) const;
  /// Integral over [0, duration_s] of the squared `derivative`-th derivative, computed in
  /// closed form (for derivative 3: the jerk cost, m^2/s^5 for a position in metres).
  double SquaredDerivativeIntegral(int derivative, double duration_s) const;

  const std::array<double, 6>& coefficients() const { return c_; }

 private:
  std::array<double, 6> c_{};
};

}  // namespace curb
