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
  double vs_mps = 0.0;           ///< Velocity along the road tangent at s (projection, not ds/dt).
  double vd_mps = 0.0;           ///< Velocity along the road normal at s, left positive.
  double length_m = 0.0;
  double width_m = 0.0;
};

/// Converts an agent's current state to Frenet coordinates of `road`.
FrenetAgentState ToFrenet(const AgentState& agent, const RoadModel& road);

/// The agent's state at time t_s (relative to the scene stamp) in the scene frame: from its
/// `future` when t_s lies within it (linear interpolation of position and speed, shortest-arc
/// interpolation of yaw, velocity = speed along the interpolated yaw), else constant-velocity
/// extrapolation from the last known state. std::nullopt when the future ends before t_s by
/// more than `max_extrapolation_s` (the track left the recording). An agent with an empty
/// future is extrapolated from its current state without limit; t_s before the first future
/// point extrapolates the current state. The returned state has an empty `future`.
std::optional<AgentState> AgentAt(const AgentState& agent, double t_s, double max_extrapolation_s);

/// The others of `scene` at time t_s, in Frenet coordinates (agents without a state at t_s
/// are left out).
std::vector<FrenetAgentState> OthersAt(const Scene& scene, const RoadModel& road, double t_s,
                                       double max_extrapolation_s = 0.5);

}  // namespace curb
