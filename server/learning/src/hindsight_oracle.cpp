#include "curb/learning/hindsight_oracle.hpp"

#include "curb/planner/metrics.hpp"

namespace curb::learning {

Result<std::vector<TrajectoryVerdict>> HindsightOracle::Check(const Scene& scene, const RoadModel& road,
                                                             const std::vector<Trajectory>& trajectories,
                                                             const CheckOptions&) {
  CURB_RETURN_IF_ERROR(ValidateCheckRequest(trajectories));
  return JudgeEach(trajectories, [&](const Trajectory& trajectory) -> Result<TrajectoryVerdict> {
    CURB_ASSIGN_OR_RETURN(const TrajectoryOutcome o, EvaluateOutcome(trajectory, scene, road, metrics_));
    TrajectoryVerdict v;
    v.margin = o.min_edge_clearance_m;
    if (o.collision || o.off_road) {
      const bool collision_first = o.collision && (!o.off_road || o.collision_index <= o.off_road_index);
      v.is_valid = false;
      v.reason = collision_first ? ViolationReason::kCollision : ViolationReason::kOffRoad;
      v.first_violation_index = collision_first ? o.collision_index : o.off_road_index;
      v.first_violation_time_s = collision_first ? o.collision_time_s : o.off_road_time_s;
    }
    return v;
  });
}

Result<DrivableMask> HindsightOracle::DrivableArea(const Scene&, const RoadModel&) {
  return UnimplementedError(
      "hindsight oracle: no drivable area (it judges whole trajectories with the evaluation's metrics, not cells)");
}

}  // namespace curb::learning
