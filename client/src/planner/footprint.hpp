// Footprint arithmetic shared by the oracles and the metrics (internal to curb::planner).
#pragma once

#include <array>
#include <cmath>

#include "curb/core/geometry.hpp"

namespace curb::planner_internal {

/// Signed separation of two boxes along their four separating axes: the largest gap
/// between their projections (positive: separated by at least this; it is a lower bound of
/// the Euclidean distance), or, when they overlap, minus the smallest penetration depth.
/// Negative exactly when BoxesOverlap is true.
inline double SignedSeparation(const OrientedBox& a, const OrientedBox& b) {
  const std::array<Vec2, 4> ca = a.Corners();
  const std::array<Vec2, 4> cb = b.Corners();
  const std::array<Vec2, 4> axes = {Vec2(std::cos(a.yaw_rad), std::sin(a.yaw_rad)),
                                    Vec2(-std::sin(a.yaw_rad), std::cos(a.yaw_rad)),
                                    Vec2(std::cos(b.yaw_rad), std::sin(b.yaw_rad)),
                                    Vec2(-std::sin(b.yaw_rad), std::cos(b.yaw_rad))};
  double best = -1e300;
  for (const Vec2& axis : axes) {
    double a_lo = 1e300, a_hi = -1e300, b_lo = 1e300, b_hi = -1e300;
    for (int i = 0; i < 4; ++i) {
      const double pa = ca[i].dot(axis), pb = cb[i].dot(axis);
      a_lo = std::min(a_lo, pa);
      a_hi = std::max(a_hi, pa);
      b_lo = std::min(b_lo, pb);
      b_hi = std::max(b_hi, pb);
    }
    best = std::max(best, std::max(b_lo - a_hi, a_lo - b_hi));
  }
  return best;
}

/// Half extents along s and d of a box with heading `heading_rad` relative to the road.
struct HalfExtents {
  double along_m;
  double across_m;
};
inline HalfExtents FrenetHalfExtents(double length_m, double width_m, double heading_rad) {
  const double c = std::abs(std::cos(heading_rad)), s = std::abs(std::sin(heading_rad));
  return {0.5 * (length_m * c + width_m * s), 0.5 * (length_m * s + width_m * c)};
}

/// Half the diagonal of a box: the radius of its bounding circle.
inline double BoundingRadius(double length_m, double width_m) { return 0.5 * std::hypot(length_m, width_m); }

}  // namespace curb::planner_internal
