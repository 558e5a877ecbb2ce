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

/// How the input polyline of a ReferencePath is turned into a smooth curve.
struct ReferencePathOptions {
  /// The input is resampled at (about) this arc-length step before smoothing; also the
  /// knot spacing of the final curve, m. Must be > 0.
  double knot_spacing_m = 1.0;
  /// Half-width w of the centred moving average applied (twice) to the resampled points, m.
  /// It removes the kinks of coarse polylines (CommonRoad bounds have vertices 0.04-8 m
  /// apart) so that heading and curvature are smooth. On a curve of radius R the line moves
  /// towards the centre of curvature by about w^2 / (3 R) (3 cm for w = 5 m, R = 300 m).
  /// 0 keeps the input geometry (only resampled). Near the ends the window shrinks
  /// symmetrically, so the first and last input points stay on the path.
  double smoothing_half_window_m = 5.0;
};

/// A smooth, arc-length-parameterised reference line with point <-> (s, d) conversion.
///
/// The input polyline is resampled every `knot_spacing_m`, smoothed, and interpolated by a
/// C1 cubic Hermite (Catmull-Rom) curve through the smoothed knots. s is the arc length of
/// that curve (per segment by 5-point Gauss-Legendre; within a segment s is linear in the
/// curve parameter, which deviates from the true arc length by less than 1e-5 relative for
/// the curvatures of roads). Beyond its ends the path continues along the end tangents.
///
/// Round trip Cartesian -> Frenet -> Cartesian is exact to under 1 cm for points within the
/// curvature radius (and within 30 m) of the line, also beyond its ends, because ToFrenet
/// solves for the foot point of the same curve that ToCartesian evaluates (Newton on the
/// segment's cubic).
///
/// Complexity: Create is O(n) in the path length / knot spacing. ToFrenet without a hint
/// scans every 8th knot (O(n/8), ~40 distance evaluations for a 330 m road), walks downhill
/// to the nearest knot and runs <= 10 Newton steps. With a hint (a previous s of the same
/// object) the scan is replaced by an O(log n) lookup. The scan assumes the path
/// does not fold back within ~8 knots (true for roads: radius >> knot spacing).
/// Immutable after creation; safe to use from several threads.
class ReferencePath {
 public:
  /// Builds a path through `points_m` (at least 2 distinct points, no NaN/inf). Consecutive
  /// points closer than 1 mm are merged. Errors are kInvalidArgument naming the offending
  /// point index (or the option).
  static Result<ReferencePath> Create(const Polyline& points_m, const ReferencePathOptions& options = {});

  /// Total arc length, m.
  double length_m() const;
  /// Converts a point of the path's frame to Frenet coordinates.
  FrenetPoint ToFrenet(const Vec2& point_m) const;
  /// As ToFrenet(point_m), but starts the search near arc length `hint_s_m` (O(log n)). The
  /// hint must lie within a few tens of metres of the answer on a road-like path.
  FrenetPoint ToFrenet(const Vec2& point_m, double hint_s_m) const;
  /// Converts Frenet coordinates to a point in the path's frame.
  Vec2 ToCartesian(const FrenetPoint& frenet) const;
  /// Heading of the path's tangent at arc length s (clamped to the ends), rad.
  double HeadingAt(double s_m) const;
  /// Unit tangent at s (clamped to the ends).
  Vec2 TangentAt(double s_m) const;
  /// Signed curvature at s, 1/m (left turn positive); 0 beyond the ends (straight extension).
  double CurvatureAt(double s_m) const;
  /// The knots of the smoothed curve (the path passes through them), for drawing.
  const std::vector<Vec2>& knots() const { return knots_; }

 private:
  ReferencePath() = default;
  struct Segment {
    int index = 0;
    double u = 0.0;
  };
  // Segment index and local parameter u in [0, 1] for arc length s within [0, length].
  Segment Locate(double s_m) const;
  Vec2 PointOn(int seg, double u) const;
  Vec2 DerivOn(int seg, double u) const;
  Vec2 Deriv2On(int seg, double u) const;
  int NearestKnot(const Vec2& p, int start) const;
  FrenetPoint Project(const Vec2& p, int knot) const;

  std::vector<Vec2> knots_;      // smoothed knots, the curve passes through them
  std::vector<Vec2> tangents_;   // unit tangent at each knot
  std::vector<double> s_;        // arc length at each knot
  std::vector<double> chord_;    // chord length of each segment (Hermite tangent scale)
};

}  // namespace curb
