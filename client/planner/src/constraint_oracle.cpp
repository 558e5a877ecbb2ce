#include "curb/planner/constraint_oracle.hpp"

#include <cmath>
#include <string>

#include "curb/road/frenet_scene.hpp"

namespace curb {

Status ValidateCheckRequest(const std::vector<Trajectory>& trajectories) {
  if (trajectories.size() > kMaxTrajectoriesPerCheck) {
    return ResourceExhaustedError("check request has " + std::to_string(trajectories.size()) +
                                  " trajectories; at most " + std::to_string(kMaxTrajectoriesPerCheck) +
                                  " are accepted");
  }
  for (std::size_t i = 0; i < trajectories.size(); ++i) {
    if (trajectories[i].points.size() > kMaxPointsPerTrajectory) {
      return ResourceExhaustedError("check request: trajectory " + std::to_string(i) + " has " +
                                    std::to_string(trajectories[i].points.size()) + " points; at most " +
                                    std::to_string(kMaxPointsPerTrajectory) + " are accepted");
    }
  }
  return Status::Ok();
}

namespace {

bool Finite(double v) { return std::isfinite(v); }

Status CheckAgent(const AgentState& agent, const std::string& who) {
  const auto bad = [&](const std::string& field) {
    return InvalidArgumentError("scene: " + who + " (id " + std::to_string(agent.id) + "): " + field);
  };
  if (!Finite(agent.center_m.x()) || !Finite(agent.center_m.y())) return bad("center_m is not finite");
  if (!Finite(agent.yaw_rad)) return bad("yaw_rad is not finite");
  if (!Finite(agent.velocity_mps.x()) || !Finite(agent.velocity_mps.y())) return bad("velocity_mps is not finite");
  if (!Finite(agent.length_m) || agent.length_m <= 0.0) return bad("length_m must be positive and finite");
  if (!Finite(agent.width_m) || agent.width_m <= 0.0) return bad("width_m must be positive and finite");
  const auto& pts = agent.future.points;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    if (!Finite(p.t_s) || !Finite(p.x_m) || !Finite(p.y_m) || !Finite(p.yaw_rad) || !Finite(p.speed_mps)) {
      return bad("future point " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && !(p.t_s > pts[i - 1].t_s)) {
      return bad("future point " + std::to_string(i) + " does not increase t_s");
    }
  }
  return Status::Ok();
}

}  // namespace

Status ValidateScene(const Scene& scene) {
  if (!Finite(scene.stamp_s)) return InvalidArgumentError("scene: stamp_s is not finite");
  CURB_RETURN_IF_ERROR(CheckAgent(scene.ego, "ego"));
  for (const auto& o : scene.objects) CURB_RETURN_IF_ERROR(CheckAgent(o, "object"));
  return Status::Ok();
}

std::optional<TrajectoryVerdict> ValidateTrajectory(const Trajectory& trajectory) {
  TrajectoryVerdict v;
  v.is_valid = false;
  v.reason = ViolationReason::kInvalidInput;
  if (trajectory.points.empty()) return v;
  const auto& pts = trajectory.points;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto& p = pts[i];
    const bool finite = Finite(p.t_s) && Finite(p.x_m) && Finite(p.y_m) && Finite(p.yaw_rad) && Finite(p.speed_mps);
    if (!finite || (i > 0 && !(p.t_s > pts[i - 1].t_s))) {
      v.first_violation_index = static_cast<int>(i);
      v.first_violation_time_s = Finite(p.t_s) ? p.t_s : 0.0;
      return v;
    }
  }
  return std::nullopt;
}

namespace {
MaskSlice SliceFrameOf(const FrenetAgentState& ego, const RoadModel& road, int k) {
  MaskSlice slice;
  slice.t_s = k * kMaskSliceDtS;
  const double s = ego.s_m + ego.vs_mps * slice.t_s;
  const Vec2 p = road.reference().ToCartesian({s, ego.d_m});
  slice.origin = {p.x(), p.y(), road.reference().HeadingAt(s)};
  return slice;
}
}  // namespace

MaskSlice MaskSliceFrame(const Scene& scene, const RoadModel& road, int k) {
  return SliceFrameOf(ToFrenet(scene.ego, road), road, k);
}

DrivableMask MakeDrivableMask(const Scene& scene, const RoadModel& road, const GridSpec& spec,
                              std::uint8_t fill) {
  DrivableMask mask;
  mask.stamp_s = scene.stamp_s;
  mask.frame_id = scene.frame_id;
  mask.spec = spec;
  mask.slices.reserve(kMaskSliceCount);
  const FrenetAgentState ego = ToFrenet(scene.ego, road);
  for (int k = 0; k < kMaskSliceCount; ++k) {
    MaskSlice slice = SliceFrameOf(ego, road, k);
    slice.free_probability.assign(static_cast<std::size_t>(spec.rows) * spec.cols, fill);
    mask.slices.push_back(std::move(slice));
  }
  return mask;
}

}  // namespace curb
