// Footprint arithmetic shared by the oracles and the metrics (internal to curb::planner).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "curb/core/geometry.hpp"

namespace curb::planner_internal {

/// A box with its corners and its two unit axes (along and across its heading) computed
/// once, for repeated separating-axis tests.
struct PreparedBox {
  std::array<Vec2, 4> corners;
  Vec2 along = Vec2::UnitX();
  Vec2 across = Vec2::UnitY();

  explicit PreparedBox(const OrientedBox& box) : corners(box.Corners()) {
    along = Vec2(std::cos(box.yaw_rad), std::sin(box.yaw_rad));
    across = Vec2(-along.y(), along.x());
  }
};

namespace detail {
// Gap between the projections of two corner sets on `axis` (negative: they overlap by that much).
inline double AxisGap(const std::array<Vec2, 4>& a, const std::array<Vec2, 4>& b, const Vec2& axis) {
  double a_lo = 1e300, a_hi = -1e300, b_lo = 1e300, b_hi = -1e300;
  for (int i = 0; i < 4; ++i) {
    const double pa = a[i].dot(axis), pb = b[i].dot(axis);
    a_lo = std::min(a_lo, pa);
    a_hi = std::max(a_hi, pa);
    b_lo = std::min(b_lo, pb);
    b_hi = std::max(b_hi, pb);
  }
  return std::max(b_lo - a_hi, a_lo - b_hi);
}
}  // namespace detail

/// Signed separation of two boxes along their four separating axes: the largest gap
/// between their projections (positive: separated by at least this; it is a lower bound of
/// the Euclidean distance), or, when they overlap, minus the smallest penetration depth.
/// Negative exactly when BoxesOverlap is true.
inline double SignedSeparation(const PreparedBox& a, const PreparedBox& b) {
  return std::max({detail::AxisGap(a.corners, b.corners, a.along), detail::AxisGap(a.corners, b.corners, a.across),
                   detail::AxisGap(a.corners, b.corners, b.along), detail::AxisGap(a.corners, b.corners, b.across)});
}
inline double SignedSeparation(const OrientedBox& a, const OrientedBox& b) {
  return SignedSeparation(PreparedBox(a), PreparedBox(b));
}

/// Half extents along s and d of a box with heading `heading_rad` relative to the road.
struct HalfExtents {
  double along_m;
  double across_m;
};
/// Same, from the cosine and sine of that heading.
inline HalfExtents FrenetHalfExtents(double length_m, double width_m, double cos_heading, double sin_heading) {
  const double c = std::abs(cos_heading), s = std::abs(sin_heading);
  return {0.5 * (length_m * c + width_m * s), 0.5 * (length_m * s + width_m * c)};
}
inline HalfExtents FrenetHalfExtents(double length_m, double width_m, double heading_rad) {
  return FrenetHalfExtents(length_m, width_m, std::cos(heading_rad), std::sin(heading_rad));
}

/// Half the diagonal of a box: the radius of its bounding circle.
inline double BoundingRadius(double length_m, double width_m) { return 0.5 * std::hypot(length_m, width_m); }

}  // namespace curb::planner_internal
