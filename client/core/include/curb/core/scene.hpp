// Curb's domain types: what a planner knows about the world (Scene), what it proposes
// (Trajectory) and what Curb answers (DrivableMask). Core code only: no DDS types here;
// the one conversion layer to the wire lives in idl/ (curb::msgs).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "curb/core/geometry.hpp"

namespace curb {

/// Road-user class. NGSIM US-101 via CommonRoad only carries kCar.
enum class ObjectClass : std::uint8_t { kUnknown = 0, kCar = 1, kTruck = 2, kMotorcycle = 3 };

/// A timed pose on a trajectory, in the scene's frame; `t_s` is relative to the scene stamp.
struct TrajectoryPoint {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
  double speed_mps = 0.0;  ///< Speed along the heading, m/s.
};

/// A trajectory: timed poses with strictly increasing `t_s`, in the scene's frame.
struct Trajectory {
  std::vector<TrajectoryPoint> points;
};

/// The state of one road user (the ego or another object) in the scene's frame.
struct AgentState {
  std::int64_t id = 0;     ///< Track id, unique within a scene.
  Vec2 center_m = Vec2::Zero();  ///< Centre of the footprint (not NGSIM's front centre), m.
  double yaw_rad = 0.0;    ///< Heading of the footprint.
  Vec2 velocity_mps = Vec2::Zero();  ///< Velocity of the centre in the scene's frame, m/s.
  double length_m = 0.0;   ///< Footprint length along the heading.
  double width_m = 0.0;    ///< Footprint width across the heading.
  ObjectClass object_class = ObjectClass::kUnknown;
  /// Predicted (or, for logged data, recorded) future of this agent, relative to the scene
  /// stamp; may be empty, in which case consumers extrapolate at constant velocity.
  Trajectory future;

  /// The footprint as an oriented box.
  OrientedBox Box() const { return {center_m, yaw_rad, length_m, width_m}; }
};

/// Painted line types of a lane boundary.
enum class MarkingType : std::uint8_t { kUnknown = 0, kSolid = 1, kDashed = 2, kRoadEdge = 3 };

/// A lane marking or road edge as a polyline in the scene's frame.
struct LaneMarking {
  Polyline points_m;
  MarkingType type = MarkingType::kUnknown;
};

/// The road around the ego: a reference line for the Frenet frame (direction of travel),
/// lane markings, the two road edges and the speed limit.
struct RoadGeometry {
  Polyline reference_line_m;          ///< Direction of travel; defines s (along) and d (left +).
  std::vector<LaneMarking> markings;  ///< Lane dividers (solid or dashed).
  Polyline left_edge_m;               ///< Leftmost drivable boundary.
  Polyline right_edge_m;              ///< Rightmost drivable boundary.
  double speed_limit_mps = 0.0;
};

/// Everything a planner knows at one instant: the ego, the others and the road.
struct Scene {
  double stamp_s = 0.0;            ///< Time of the scene (recording time for logged data).
  std::string frame_id = "map";    ///< Frame of every pose in the scene.
  AgentState ego;
  std::vector<AgentState> objects;
  RoadGeometry road;
};

/// Size and resolution of Curb's ego-centric grids (the paper: 0.5 m/px, 32 x 128).
struct GridSpec {
  int rows = 32;                ///< Cells across the road (lateral), row 0 = leftmost.
  int cols = 128;               ///< Cells along the road (longitudinal), col 0 = rearmost.
  double resolution_m = 0.5;    ///< Edge length of a cell.
};

/// One time slice of a drivable-area mask.
/// Convention (shared by every backend): slice k is at t_k = k * 0.5 s (11 slices, 0..5 s);
/// its grid is centred on the constant-velocity prediction of the ego along the road,
/// Frenet (s0 + vs0 * t_k, d0), with columns along the road tangent there. The centre of cell
/// (row r, col c) lies at s_rel = (c + 0.5 - cols/2) * res ahead and d_rel = (rows/2 - r - 0.5) * res
/// to the left of the grid centre (row 0 = leftmost, col 0 = rearmost).
struct MaskSlice {
  double t_s = 0.0;        ///< Time of the slice relative to the scene stamp.
  Pose2D origin;           ///< Pose of the grid centre in the scene frame; cols run along yaw.
  /// Probability that the ego may occupy each cell centre at t_s, 0..255 (255 = free),
  /// row-major rows x cols.
  std::vector<std::uint8_t> free_probability;
};

/// The drivable area Curb infers for a scene, one slice per time step of the horizon.
struct DrivableMask {
  double stamp_s = 0.0;
  std::string frame_id = "map";
  GridSpec spec;
  std::vector<MaskSlice> slices;
  /// The density model's out-of-distribution score of the scene (reconstruction error);
  /// larger means less like the training data.
  double ood_score = 0.0;
  /// True when ood_score exceeds the model's threshold: the constraints extrapolate.
  bool out_of_distribution = false;
};

}  // namespace curb
