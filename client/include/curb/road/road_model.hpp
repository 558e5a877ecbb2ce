// The road model: lanes, lane markings and road edges in both the Cartesian frame and
// the Frenet frame of one reference path. Built from CommonRoad lanelets, from NGSIM
// lane statistics, or from a Scene's RoadGeometry.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/road/frenet.hpp"

namespace curb {

/// A polyline sampled in Frenet coordinates, sorted by increasing s.
using FrenetPolyline = std::vector<FrenetPoint>;

/// One lane: its boundaries and centre line in the Cartesian frame.
struct Lane {
  int lane_id = 0;            ///< NGSIM numbering: 1 = leftmost main lane.
  Polyline left_bound_m;
  Polyline right_bound_m;
  Polyline center_m;
  MarkingType left_marking = MarkingType::kUnknown;
  MarkingType right_marking = MarkingType::kUnknown;
};

/// A road with a Frenet frame. Immutable once created; cheap queries in Frenet.
class RoadModel {
 public:
  /// Builds the model from the Cartesian geometry. `geometry.reference_line_m` defines the
  /// Frenet frame; markings and edges are resampled in Frenet (every 1 m) for fast queries.
  static Result<RoadModel> Create(RoadGeometry geometry, std::vector<Lane> lanes = {});

  const ReferencePath& reference() const { return reference_; }
  const RoadGeometry& geometry() const { return geometry_; }
  const std::vector<Lane>& lanes() const { return lanes_; }

  /// Lane markings (dividers) in Frenet coordinates, same order as geometry().markings.
  const std::vector<FrenetPolyline>& markings_frenet() const { return markings_frenet_; }
  /// The two road edges in Frenet coordinates.
  const FrenetPolyline& left_edge_frenet() const { return left_edge_frenet_; }
  const FrenetPolyline& right_edge_frenet() const { return right_edge_frenet_; }

  /// Lateral offset of the left / right road edge at arc length s (interpolated), m.
  double LeftEdgeD(double s_m) const;
  double RightEdgeD(double s_m) const;
  /// Lateral offsets of all lane centres at s, sorted from left (largest d) to right.
  std::vector<double> LaneCentersD(double s_m) const;
  /// Index into LaneCentersD(s) of the lane containing lateral offset d (nearest centre).
  int LaneIndexAt(double s_m, double d_m) const;
  /// Speed limit, m/s.
  double speed_limit_mps() const { return geometry_.speed_limit_mps; }

 private:
  RoadModel() = default;
  ReferencePath reference_ = *ReferencePath::Create({Vec2(0, 0), Vec2(1, 0)});
  RoadGeometry geometry_;
  std::vector<Lane> lanes_;
  std::vector<FrenetPolyline> markings_frenet_;
  FrenetPolyline left_edge_frenet_;
  FrenetPolyline right_edge_frenet_;
  std::vector<FrenetPolyline> lane_centers_frenet_;
};

/// Interpolates d at s on a Frenet polyline (clamped to its ends); nullopt when empty.
std::optional<double> InterpolateD(const FrenetPolyline& line, double s_m);

}  // namespace curb
