// What a check answers for one trajectory: whether it is allowed, where it first fails and
// why (in the manner of Nav2's IsPathValid), and the options of a check. Domain types shared by
// the planner's oracles and the wire conversion layer, so neither depends on the other.
#pragma once

#include <cstdint>

namespace curb {

/// Why a trajectory is not allowed.
enum class ViolationReason : std::uint8_t {
  kNone = 0,            ///< Allowed.
  kOffRoad = 1,         ///< The ego footprint leaves the road edges.
  kCollision = 2,       ///< The ego footprint overlaps another road user.
  kTimeGap = 3,         ///< Closer to the vehicle ahead than the configured time gap.
  kLearnedConstraint = 4,  ///< The learned constraint function g marks the pair constrained.
  kOutsideGrid = 5,     ///< The pose cannot be evaluated (outside the model's grid or horizon).
  kInvalidInput = 6,    ///< The trajectory itself is malformed (NaN, non-increasing time).
};

/// Returns a lower-case name ("off_road", "collision", ...).
const char* ViolationReasonName(ViolationReason reason);

/// The verdict for one trajectory, in the manner of Nav2's IsPathValid.
struct TrajectoryVerdict {
  bool is_valid = true;
  int first_violation_index = -1;       ///< Index into Trajectory::points, -1 when valid.
  double first_violation_time_s = 0.0;  ///< t_s of that point.
  ViolationReason reason = ViolationReason::kNone;
  /// Distance to the decision boundary: for rule-based checks the smallest clearance in
  /// metres (negative when violated); for learned checks the smallest logit of "free" minus
  /// the threshold checked against (CheckOptions::relaxed), over the slices evaluated.
  double margin = 0.0;
};

/// Options of a check.
struct CheckOptions {
  bool stop_at_first_violation = true;  ///< Stop evaluating a trajectory at its first violation.
  /// Check against the backend's relaxed constraint instead of its strict one. The learned
  /// backends then use the model's fallback free-logit threshold (model.yaml
  /// `thresholds.fallback_free_logit` / `dense_fallback_free_logit`, at most the strict one,
  /// calibrated on validation demonstrations), and their margins are relative to it; the
  /// backends without a relaxed constraint (unconstrained, rule-based) check the same one.
  /// A planner asks relaxed only after no candidate passed the strict check (FrenetPlanner
  /// with PlannerConfig::relaxed_fallback).
  bool relaxed = false;
};

}  // namespace curb
