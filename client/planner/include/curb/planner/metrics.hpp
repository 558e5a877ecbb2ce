// Evaluation metrics of a planned trajectory against logged traffic (the paper, Table II):
// collisions with the others replayed from the log, leaving the road, and displacement
// errors to the human's trajectory; plus their aggregate over many instances.
#pragma once

#include <cstdint>
#include <optional>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/road/road_model.hpp"

namespace curb {

/// Safety outcome of one planned trajectory.
struct TrajectoryOutcome {
  bool collision = false;
  int collision_index = -1;           ///< First point whose ego box overlaps another's, -1 if none.
  double collision_time_s = 0.0;
  std::int64_t collision_object_id = 0;  ///< Id of the other at that point.
  bool off_road = false;
  int off_road_index = -1;            ///< First point whose ego box leaves the road, -1 if none.
  double off_road_time_s = 0.0;
  /// Smallest distance of an ego box corner inside the road edges over the trajectory, m
  /// (negative: how far a corner got beyond an edge).
  double min_edge_clearance_m = 0.0;
};

/// Evaluates `planned` (timed poses of the ego, t relative to scene.stamp_s) at every point:
/// collision when the ego box (scene.ego's length and width at the point's pose) overlaps
/// the box of another at that time (BoxesOverlap; others placed with AgentAt from their
/// logged futures; others without a state at that time are left out); off-road when a
/// corner of the ego box, converted exactly to Frenet, lies left of LeftEdgeD or right of
/// RightEdgeD at its s. kInvalidArgument for an empty or malformed trajectory or scene
/// (ValidateTrajectory / ValidateScene); kFailedPrecondition when the road has no edges.
Result<TrajectoryOutcome> EvaluateOutcome(const Trajectory& planned, const Scene& scene,
                                          const RoadModel& road, const MetricsConfig& config);

/// Displacement errors of a planned trajectory to a reference (the human's).
struct DisplacementErrors {
  double ade_m = 0.0;  ///< Mean position error over the reference points with t_s > 0.
  double fde_m = 0.0;  ///< Position error at the last reference point.
  int num_points = 0;  ///< Reference points compared.
};

/// Compares positions at the reference's times (t_s > 0 and within the planned time span;
/// the planned positions are interpolated linearly). kInvalidArgument when either trajectory
/// is malformed or no reference point lies within the planned span.
Result<DisplacementErrors> ComputeDisplacementErrors(const Trajectory& planned, const Trajectory& reference);

/// Aggregate over evaluated instances. Percentages are of all instances n (an instance
/// without a solution has no trajectory and so neither collides nor leaves the road);
/// ADE/FDE are means over the instances with a solution and a reference.
struct EvalSummary {
  int n = 0;
  int num_solved = 0;
  int num_collisions = 0;
  int num_off_road = 0;
  int num_no_solution = 0;
  double collision_pct = 0.0;
  double offroad_pct = 0.0;
  double no_solution_pct = 0.0;
  double ade_m = 0.0;
  double fde_m = 0.0;
};

/// Accumulates instances into an EvalSummary.
class MetricsAccumulator {
 public:
  /// An instance where the planner found a solution, with its outcome and, when a
  /// reference exists, its displacement errors.
  void AddSolved(const TrajectoryOutcome& outcome, const std::optional<DisplacementErrors>& errors);
  /// An instance where the planner found no solution.
  void AddNoSolution();
  /// Adds another accumulator's instances.
  void Merge(const MetricsAccumulator& other);
  /// The summary so far (all zeros when empty).
  EvalSummary Summary() const;

 private:
  int n_ = 0, solved_ = 0, collisions_ = 0, off_road_ = 0, no_solution_ = 0, with_errors_ = 0;
  double sum_ade_m_ = 0.0, sum_fde_m_ = 0.0;
};

}  // namespace curb
