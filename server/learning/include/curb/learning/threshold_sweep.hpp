// The planner's rates as a function of a learned oracle's free-logit threshold: one Check of
// every candidate per demonstration (all slices, no early stop) gives each candidate's
// smallest free logit, so any threshold's choice of the planner follows without asking the
// model again. Used to calibrate the shipped thresholds on the validation windows
// (`constraint.planner_calibration` / `dense.planner_calibration` in train.yaml) and by
// `curb eval --threshold-sweep`.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/planner/constraint_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/road/road_model.hpp"

namespace curb::learning {

/// One demonstration to plan: its scene (others with their logged futures) and road.
struct SweepInstance {
  const Scene* scene = nullptr;
  const RoadModel* road = nullptr;
};

/// The planner's aggregate outcome had the threshold been `threshold`.
struct ThresholdRates {
  double threshold = 0.0;
  EvalSummary summary;
};

/// For each of `thresholds`, the rates of `planner` with `oracle` (a learned oracle whose
/// verdict margins are free logit minus `model_threshold`) over `instances`, exactly as
/// FrenetPlanner::Plan would pick (the cheapest allowed candidate, its future checked).
/// Candidates rejected for another reason than the learned constraint (outside the grid,
/// malformed) stay rejected at every threshold. Errors of the planner or oracle are returned;
/// instances the planner cannot set up (kFailedPrecondition, kInvalidArgument) are skipped.
Result<std::vector<ThresholdRates>> SweepFreeLogitThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                            double model_threshold,
                                                            std::span<const SweepInstance> instances,
                                                            std::span<const double> thresholds,
                                                            const MetricsConfig& metrics);

/// Safety first: among the thresholds of `rates` whose collision percentage is at most
/// `max_collision_pct`, the one with the smallest off-road + no-solution percentage; when
/// none is, the same among the thresholds with the fewest collisions of the sweep. (Until
/// session 3 the fallback was the smallest collision + off-road + no-solution sum: it gave the
/// dense model of an `expert_relative_margin` run a threshold with 0.83 % validation
/// collisions, where 0.33 % was possible, and 6.6 % collisions on the held-out windows.)
/// Ties: the higher threshold, the stricter.
double BestThreshold(std::span<const ThresholdRates> rates, double max_collision_pct);

/// A markdown table of the sweep.
std::string ThresholdSweepMarkdown(const std::string& name, std::span<const ThresholdRates> rates);

}  // namespace curb::learning
