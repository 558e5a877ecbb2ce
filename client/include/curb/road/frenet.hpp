// Frenet frame along a reference line: s = arc length along it, d = signed lateral offset,
// positive to the left of the direction of travel.
#pragma once

#include <vector>

#include "curb/core/geometry.hpp"
#include "curb/core/status.hpp"

namespace curb {

/// A point in Frenet coordinates, metres.
struct FrenetPoint {
  double s_m = 0.0;  ///< Arc length along the reference line from its first point.
  double d_m = 0.0;  ///< Lateral offset, positive to the left.
};

/// A smooth, arc-length-parameterised reference line with point <-> (s, d) conversion.
/// Round trip Cartesian -> Frenet -> Cartesian is exact to under 1 cm for points within
/// the curvature radius (and within 30 m) of the line, also beyond its ends (extrapolated
/// along the end tangents).
class ReferencePath {
 public:
  /// Builds a path through `points_m` (at least 2 distinct points, no NaN). Errors are
  /// kInvalidArgument naming the offending point index.
  static Result<ReferencePath> Create(const Polyline& points_m);

  /// Total arc length, m.
  double length_m() const;
  /// Converts a point of the path's frame to Frenet coordinates.
  FrenetPoint ToFrenet(const Vec2& point_m) const;
  /// Converts Frenet coordinates to a point in the path's frame.
  Vec2 ToCartesian(const FrenetPoint& frenet) const;
  /// Heading of the path's tangent at arc length s (clamped to the ends), rad.
  double HeadingAt(double s_m) const;
  /// Signed curvature at s, 1/m (left turn positive).
  double CurvatureAt(double s_m) const;

 private:
  ReferencePath() = default;
  std::vector<double> s_;        // arc length at each sample
  std::vector<Vec2> xy_;         // dense samples of the smoothed line
  std::vector<double> heading_;  // tangent heading at each sample
};

}  // namespace curb
