// The planner's rates as a function of a learned oracle's free-logit threshold: one Check of
// every candidate per demonstration (all slices, no early stop) gives each candidate's
// smallest free logit, so any threshold's choice of the planner follows without asking the
// model again. Used to calibrate the shipped thresholds on the validation windows
// (`constraint.planner_calibration` / `dense.planner_calibration` in train.yaml) and by
// `curb eval --threshold-sweep`.
#pragma once

#include <cstdint>
#include <map>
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

/// The rates of `planner` with PlannerConfig::relaxed_fallback had the strict threshold been
/// `strict_threshold` and the fallback threshold each of `fallback_thresholds` (each at most
/// `strict_threshold`; equal: no relaxation): the cheapest candidate whose smallest free logit
/// is at least the strict threshold, else the cheapest at least the fallback one, exactly as
/// FrenetPlanner::Plan picks with a model of those thresholds. `ThresholdRates::threshold` is
/// the fallback threshold. kInvalidArgument for a fallback threshold above the strict one;
/// otherwise as SweepFreeLogitThreshold.
Result<std::vector<ThresholdRates>> SweepFallbackThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                           double model_threshold,
                                                           std::span<const SweepInstance> instances,
                                                           double strict_threshold,
                                                           std::span<const double> fallback_thresholds,
                                                           const MetricsConfig& metrics);

/// Safety first: among the thresholds of `rates` whose collision percentage is at most
/// `max_collision_pct`, the one with the smallest off-road + no-solution percentage; when
/// none is, the same among the thresholds with the fewest collisions of the sweep. Ties: the
/// higher threshold, the stricter.
double BestThreshold(std::span<const ThresholdRates> rates, double max_collision_pct);

/// The fallback threshold from SweepFallbackThreshold's `rates`: among the fallback thresholds
/// (at most `strict_threshold`) whose collision percentage exceeds that of `strict_threshold`'s
/// entry (no relaxation) by at most `max_added_collision_pct`, the one with the smallest
/// off-road + no-solution percentage; ties: the higher. `strict_threshold` when `rates` has
/// no entry for it or no lower threshold is better.
double BestFallbackThreshold(std::span<const ThresholdRates> rates, double strict_threshold,
                             double max_added_collision_pct);

/// What the logged data of one demonstration lets the metrics judge. NGSIM's positions, box
/// sizes and the road edges (no shoulders or ramps) are noisy: some logged starts already leave
/// the road or overlap another vehicle, and some logged futures (of a human who neither crashed
/// nor left the road) "collide" or "leave the road" under the metrics. There the metrics judge
/// the data, not a planner. Depends on the data alone, never on a method's outcome.
struct DemonstrationDataCheck {
  bool start_off_road = false;    ///< The logged box at t = 0 is over a road edge.
  bool start_collision = false;   ///< The logged box at t = 0 overlaps another vehicle.
  bool future_off_road = false;   ///< The logged trajectory leaves the road (at any time).
  bool future_collision = false;  ///< The logged trajectory overlaps another vehicle (at any time).
  /// The logged start is on the road and overlaps no one.
  bool valid_start() const { return !start_off_road && !start_collision; }
  /// A valid start whose whole logged trajectory is clean under the metrics: the
  /// demonstrations on which a planner's failures are its own (curb eval's third table).
  bool consistent() const { return valid_start() && !future_off_road && !future_collision; }
};

/// The check from the outcome of the logged trajectory itself (EvaluateOutcome of the expert).
DemonstrationDataCheck CheckFromHumanOutcome(const TrajectoryOutcome& human);

/// The check of a demonstration: EvaluateOutcome of `expert` (its logged trajectory) in `scene`.
Result<DemonstrationDataCheck> CheckDemonstrationData(const Trajectory& expert, const Scene& scene,
                                                      const RoadModel& road, const MetricsConfig& metrics);

/// One demonstration offered to the calibration: SweepInstance plus the logged trajectory.
struct CalibrationDemo {
  const Scene* scene = nullptr;
  const RoadModel* road = nullptr;
  const Trajectory* expert = nullptr;
};

/// How the planner calibration of a free-logit threshold picks its demonstrations and
/// threshold: the constraint.planner_calibration_* keys of train.yaml
/// (ConstraintTrainConfig::planner_calibration; `max_demos` is planner_calibration_demos).
struct CalibrationConfig {
  /// Seeded subset of at most this many; training: 0 = no calibration (keep the pair-level
  /// thresholds); CalibrateFreeLogitThreshold needs > 0.
  int max_demos = 0;
  /// Only the consistent demonstrations (DemonstrationDataCheck), where every failure is the
  /// planner's; false: all of them, including those whose logged data already collides or
  /// leaves the road.
  bool consistent_only = false;
  double max_collision_pct = 0.25;  ///< BestThreshold's cap.
  /// Also calibrate the fallback threshold of the relaxed constraint (CalibrateFallbackThreshold);
  /// false: the fallback threshold is the strict one (no relaxation).
  bool fallback = false;
  /// BestFallbackThreshold's allowance: collision percentage points the fallback may add.
  double fallback_max_added_collision_pct = 0.25;
  double min_logit = -4.0;          ///< The sweep: min_logit, min_logit + step, ..., max_logit.
  double max_logit = 2.0;
  double step = 0.25;
};

/// The result of CalibrateFreeLogitThreshold.
struct CalibrationResult {
  double threshold = 0.0;      ///< BestThreshold of the sweep.
  bool met_cap = false;        ///< Some threshold had at most max_collision_pct collisions.
  int offered = 0;             ///< Demonstrations given.
  int consistent = 0;          ///< Of those, consistent (counted only with consistent_only).
  int used = 0;                ///< Demonstrations swept (the seeded subset).
  std::vector<ThresholdRates> rates;
  /// The rates at `threshold`.
  const ThresholdRates* chosen() const;
};

/// The planner calibration: from `demos` (in a fixed order) the consistent ones when
/// `config.consistent_only`, of those a subset of at most `config.max_demos` drawn by
/// std::shuffle with std::mt19937_64(`seed`) and put back in their order, then
/// SweepFreeLogitThreshold over config's thresholds and BestThreshold. The same demos, config
/// and seed give the same threshold (training and `curb calibrate` share it).
/// kInvalidArgument for an empty or malformed sweep range, a demo without scene, road or
/// expert, or no demonstration left to sweep.
Result<CalibrationResult> CalibrateFreeLogitThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                      double model_threshold, std::span<const CalibrationDemo> demos,
                                                      const CalibrationConfig& config, std::uint64_t seed,
                                                      const MetricsConfig& metrics);

/// The fallback calibration, after the strict one has set `strict_threshold`: of `demos` (in a
/// fixed order) the consistent ones (the relaxed check trades no-solutions for the planner's
/// own failures, which only they measure), a subset of at most `config.max_demos` drawn as in
/// CalibrateFreeLogitThreshold with `seed`, SweepFallbackThreshold over config.min_logit,
/// min_logit + step, ... below `strict_threshold` and `strict_threshold` itself, and
/// BestFallbackThreshold with config.fallback_max_added_collision_pct. `threshold` is the
/// fallback threshold (`strict_threshold` when no lower one is better), `met_cap` is true.
/// Errors as CalibrateFreeLogitThreshold's, and kInvalidArgument for a non-finite
/// `strict_threshold` or a negative or non-finite allowance.
Result<CalibrationResult> CalibrateFallbackThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                     double model_threshold, std::span<const CalibrationDemo> demos,
                                                     double strict_threshold, const CalibrationConfig& config,
                                                     std::uint64_t seed, const MetricsConfig& metrics);

/// Records a fallback calibration in a model's reports: `<name>_fallback_free_logit_threshold`,
/// `<name>_fallback_calibration_demos` and the rates at it (`<name>_fallback_calibration_collision_pct`,
/// `_offroad_pct`, `_no_solution_pct`).
void AddFallbackCalibrationReports(const std::string& name, const CalibrationResult& calibration,
                                   std::map<std::string, double>& reports);

/// Records a calibration in a model's reports: `<name>_free_logit_threshold`,
/// `<name>_calibration_demos` and the rates at the threshold (`<name>_calibration_collision_pct`,
/// `_offroad_pct`, `_no_solution_pct`); `name` is "g" or "dense".
void AddCalibrationReports(const std::string& name, const CalibrationResult& calibration,
                           std::map<std::string, double>& reports);

/// A markdown table of the sweep.
std::string ThresholdSweepMarkdown(const std::string& name, std::span<const ThresholdRates> rates);

}  // namespace curb::learning
