#include "curb/core/geometry.hpp"

#include <cmath>
#include <numbers>

namespace curb {

std::array<Vec2, 4> OrientedBox::Corners() const {
  const Vec2 forward(std::cos(yaw_rad), std::sin(yaw_rad));
  const Vec2 left(-forward.y(), forward.x());
  const Vec2 f = forward * (0.5 * length_m);
  const Vec2 l = left * (0.5 * width_m);
  return {center + f + l, center - f + l, center - f - l, center + f - l};
}

namespace {
// Projects the corners of a box on an axis and returns [min, max].
std::pair<double, double> Project(const std::array<Vec2, 4>& corners, const Vec2& axis) {
  double lo = corners[0].dot(axis);
  double hi = lo;
  for (int i = 1; i < 4; ++i) {
    const double p = corners[i].dot(axis);
    lo = std::min(lo, p);
    hi = std::max(hi, p);
  }
  return {lo, hi};
}
}  // namespace

bool BoxesOverlap(const OrientedBox& a, const OrientedBox& b) {
  const auto ca = a.Corners();
  const auto cb = b.Corners();
  const std::array<Vec2, 4> axes = {
      Vec2(std::cos(a.yaw_rad), std::sin(a.yaw_rad)), Vec2(-std::sin(a.yaw_rad), std::cos(a.yaw_rad)),
      Vec2(std::cos(b.yaw_rad), std::sin(b.yaw_rad)), Vec2(-std::sin(b.yaw_rad), std::cos(b.yaw_rad))};
  for (const Vec2& axis : axes) {
    const auto [a_lo, a_hi] = Project(ca, axis);
    const auto [b_lo, b_hi] = Project(cb, axis);
    if (a_hi <= b_lo || b_hi <= a_lo) return false;
  }
  return true;
}

double WrapAngle(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  if (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

}  // namespace curb
