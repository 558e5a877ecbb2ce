// A Scene seen in the Frenet frame of a road: what the grid encoder, the planner and the
// metrics consume. Others are placed at a time t from their `future` (linear interpolation
// of the recorded or predicted poses) or, without one, extrapolated at constant velocity.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/road/road_model.hpp"

namespace curb {

/// An agent's state in Frenet coordinates.
struct FrenetAgentState {
  std::int64_t id = 0;
  double s_m = 0.0;              ///< Arc length of the footprint centre.
  double d_m = 0.0;              ///< Lateral offset of the footprint centre, left positive.
  double heading_rad = 0.0;      ///< Heading relative to the road tangent at s, left positive.
  double vs_mps = 0.0;           ///< Velocity along the road.
  double vd_mps = 0.0;           ///< Velocity across the road, left positive.
  double length_m = 0.0;
  double width_m = 0.0;
};

/// Converts an agent's current state to Frenet coordinates of `road`.
FrenetAgentState ToFrenet(const AgentState& agent, const RoadModel& road);

/// The agent's state at time t_s (relative to the scene stamp) in the scene frame: from its
/// `future` when t_s lies within it (interpolated), else constant-velocity extrapolation from
/// the last known state. std::nullopt when the future ends before t_s by more than
/// `max_extrapolation_s` (the track left the recording).
std::optional<AgentState> AgentAt(const AgentState& agent, double t_s, double max_extrapolation_s);

/// The others of `scene` at time t_s, in Frenet coordinates (agents without a state at t_s
/// are left out).
std::vector<FrenetAgentState> OthersAt(const Scene& scene, const RoadModel& road, double t_s,
                                       double max_extrapolation_s = 0.5);

}  // namespace curb
