// The "hindsight" oracle of `curb eval`: it allows a trajectory exactly when the evaluation's
// own metrics (EvaluateOutcome: the others of the scene replayed from their futures, the
// ego box against the road edges) find neither a collision nor a road departure on it. In
// `curb eval` the scene's futures are the logged ones, so this oracle knows the outcome
// before choosing; with the planner (which asks about each candidate's t > 0 part,
// PlannedFuture) it picks the cheapest candidate that is clean under the metrics, and finds
// no solution only when none of them is. That makes its no-solution rate a lower bound of
// collision + off-road + no-solution for every oracle driving the same planner on the same
// demonstrations. An evaluation bound, not a deployable constraint model.
#pragma once

#include <string>
#include <vector>

#include "curb/planner/constraint_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"

namespace curb::learning {

/// Allows a well-formed trajectory iff EvaluateOutcome(trajectory, scene, road, metrics) has
/// no collision and no off-road point. Verdicts: the first such point's index and time,
/// reason kCollision or kOffRoad (the earlier; kCollision when both at the same point),
/// margin the outcome's min_edge_clearance_m (it does not measure the distance to others);
/// malformed trajectories get ValidateTrajectory's kInvalidInput verdict. Errors of
/// EvaluateOutcome (an invalid scene, a road without edges) and oversized requests
/// (ValidateCheckRequest) are returned. DrivableArea is kUnimplemented: the metrics judge
/// whole trajectories, not cells.
class HindsightOracle final : public ConstraintOracle {
 public:
  explicit HindsightOracle(MetricsConfig metrics) : metrics_(metrics) {}
  std::string name() const override { return "hindsight"; }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                              const std::vector<Trajectory>& trajectories,
                                              const CheckOptions& options) override;
  Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) override;

 private:
  MetricsConfig metrics_;
};

}  // namespace curb::learning
