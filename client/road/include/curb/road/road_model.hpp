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

/// One lane: its boundaries and centre line in the Cartesian frame. A lane may cover only
/// part of the road's s range (an auxiliary lane that starts or ends in the window, a
/// merge or diverge piece).
struct Lane {
  int lane_id = 0;            ///< NGSIM numbering: 1 = leftmost main lane, 6 aux, 7 on-ramp, 8 off-ramp.
  Polyline left_bound_m;
  Polyline right_bound_m;
  Polyline center_m;          ///< May be empty: then the midpoint of the bounds is used.
  MarkingType left_marking = MarkingType::kUnknown;
  MarkingType right_marking = MarkingType::kUnknown;
};

/// A lane in Frenet coordinates: the bounds and centre of a Lane resampled every 1 m over
/// the s range the lane covers.
struct FrenetLane {
  int lane_id = 0;
  FrenetPolyline left_bound;
  FrenetPolyline right_bound;
  FrenetPolyline center;
  double s_begin_m = 0.0;     ///< First s covered by the lane.
  double s_end_m = 0.0;       ///< Last s covered by the lane.
};

/// Longest polyline (reference line, marking, edge, lane bound or centre) RoadModel::Create and
/// the CommonRoad reader accept, metres: polylines are densified and resampled every metre, so
/// this bounds their work for any input (scenes come from the network).
inline constexpr double kMaxPolylineLengthM = 10'000.0;

/// A road with a Frenet frame. Immutable once created; cheap queries in Frenet; safe to
/// query from several threads.
class RoadModel {
 public:
  /// An empty road: a 1 m straight reference line along +x, no markings, no edges, no lanes
  /// (edges at +-infinity). Exists so that containers (e.g. Recording) are default
  /// constructible; real roads come from Create.
  RoadModel() = default;

  /// Builds the model from the Cartesian geometry. `geometry.reference_line_m` defines the
  /// Frenet frame; markings and edges are resampled in Frenet (every 1 m) for fast queries.
  /// Errors (kInvalidArgument) name the element: a bad reference line, a marking or edge or
  /// lane bound with NaN/inf points or longer than kMaxPolylineLengthM, a lane without both
  /// bounds.
  static Result<RoadModel> Create(RoadGeometry geometry, std::vector<Lane> lanes = {});

  const ReferencePath& reference() const { return reference_; }
  const RoadGeometry& geometry() const { return geometry_; }
  const std::vector<Lane>& lanes() const { return lanes_; }
  /// The lanes in Frenet coordinates, same order as lanes().
  const std::vector<FrenetLane>& lanes_frenet() const { return lanes_frenet_; }

  /// Lane markings (dividers) in Frenet coordinates, same order as geometry().markings.
  const std::vector<FrenetPolyline>& markings_frenet() const { return markings_frenet_; }
  /// The two road edges in Frenet coordinates.
  const FrenetPolyline& left_edge_frenet() const { return left_edge_frenet_; }
  const FrenetPolyline& right_edge_frenet() const { return right_edge_frenet_; }

  /// Lateral offset of the left / right road edge at arc length s (interpolated, clamped to
  /// the ends of the edge); +infinity / -infinity when the road has no such edge.
  double LeftEdgeD(double s_m) const;
  double RightEdgeD(double s_m) const;
  /// Lateral offsets of all lane centres at s, sorted from left (largest d) to right.
  /// With lanes: the centres of the lanes covering s (lanes are clamped to the road's
  /// s range at its ends, so every s has the lanes of the nearest end). Without lanes:
  /// midpoints between consecutive boundaries (edges and markings covering s).
  std::vector<double> LaneCentersD(double s_m) const;
  /// Index into LaneCentersD(s) of the lane containing lateral offset d (nearest centre);
  /// -1 when there is no lane at s.
  int LaneIndexAt(double s_m, double d_m) const;
  /// lane_id of the lane whose bounds contain (s, d), else of the lane with the nearest
  /// centre among those covering s; 0 when the model has no lanes at s.
  int LaneIdAt(double s_m, double d_m) const;
  /// Speed limit, m/s.
  double speed_limit_mps() const { return geometry_.speed_limit_mps; }

 private:
  ReferencePath reference_ = *ReferencePath::Create({Vec2(0, 0), Vec2(1, 0)});
  RoadGeometry geometry_;
  std::vector<Lane> lanes_;
  std::vector<FrenetLane> lanes_frenet_;
  std::vector<FrenetPolyline> markings_frenet_;
  FrenetPolyline left_edge_frenet_;
  FrenetPolyline right_edge_frenet_;
  double s_min_m_ = 0.0;  // s range covered by the lanes (for clamping queries)
  double s_max_m_ = 0.0;
};

/// Interpolates d at s on a Frenet polyline (clamped to its ends); nullopt when empty.
std::optional<double> InterpolateD(const FrenetPolyline& line, double s_m);

/// Converts a Cartesian polyline to a Frenet polyline of `path`, resampled every `step_m`
/// of s (plus its exact first and last points). Points are densified to 1 m before the
/// conversion; parts that run backwards in s (a polyline folding back) are dropped so the
/// result is sorted by s.
FrenetPolyline ToFrenetPolyline(const ReferencePath& path, const Polyline& line, double step_m = 1.0);

/// Converts a Frenet polyline back to a Cartesian one.
Polyline ToCartesianPolyline(const ReferencePath& path, const FrenetPolyline& line);

}  // namespace curb
