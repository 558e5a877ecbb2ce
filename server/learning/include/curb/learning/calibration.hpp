// The planner calibration of a trained model's free-logit thresholds (beyond the paper): for g
// and for the dense model, first the strict threshold (CalibrateFreeLogitThreshold), then, with
// constraint.planner_calibration_fallback, the fallback threshold of the relaxed check
// (CalibrateFallbackThreshold). CalibratePlannerThresholds is that sequence; training
// (`curb train`, on its validation windows) and `curb calibrate` (RecalibrateModel, on the
// windows given) both call it, so that the same demonstrations, config and seed give the same
// thresholds. Also `curb eval --threshold-sweep` (RunThresholdSweep): the planner's rates per
// threshold of a model directory.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/demo_store.hpp"
#include "curb/learning/evaluation.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/model/learned_variant.hpp"
#include "curb/model/model_metadata.hpp"
#include "curb/planner/constraint_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/metrics.hpp"

namespace curb::learning {

/// The seed of the planner calibration's demonstration subset (CalibrateFreeLogitThreshold)
/// of a training run with `seed`, for g or the dense model: `curb calibrate` draws the same
/// subset as training did from the same demonstrations.
std::uint64_t PlannerCalibrationSeed(int seed, model::LearnedVariant variant);

/// The calibration demonstrations (scene, road, expert) of `demos` of `store`, which must
/// outlive them: the validation demonstrations of a training run or of `curb distill`.
std::vector<CalibrationDemo> CalibrationDemosOf(const DemoStore& store, std::span<const int> demos);

/// One model's calibration by CalibratePlannerThresholds.
struct VariantCalibration {
  std::string variant;            ///< "learned" (g) or "learned_dense".
  double threshold_before = 0.0;  ///< The strict threshold before the calibration.
  CalibrationResult result;       ///< The strict calibration.
  /// The fallback calibration (CalibrateFallbackThreshold), when the calibration config has
  /// `fallback`; without, the fallback threshold is set to the strict one.
  std::optional<CalibrationResult> fallback;
};

/// Which strict threshold the oracle's verdict margins are relative to once the strict step has
/// set a new one (the `model_threshold` of the fallback sweep).
enum class OracleThreshold {
  /// The oracle reads the metadata being calibrated (training: it shares the model in memory),
  /// so its margins follow the new strict threshold.
  kSharesMetadata,
  /// The oracle holds the thresholds it was loaded with (`curb calibrate`: loaded from
  /// model.yaml), so its margins stay relative to VariantCalibration::threshold_before.
  kAsLoaded,
};

/// Called by CalibratePlannerThresholds after each step (either may be empty), for the log.
struct CalibrationProgress {
  /// After the strict step, with `result` set and the metadata's strict threshold updated.
  std::function<void(const VariantCalibration&)> strict;
  /// After the fallback step (only with CalibrationConfig::fallback), with `fallback` set.
  std::function<void(const VariantCalibration&)> fallback;
};

/// The planner calibration of one model's thresholds in `metadata`: g's (kG:
/// free_logit_threshold, fallback_free_logit_threshold) or the dense model's (kDense:
/// dense_free_logit_threshold, dense_fallback_free_logit_threshold). `oracle` is that model's
/// learned oracle ("learned" or "learned_dense"), whose margins are relative to the strict
/// threshold in `metadata` at the call. In this order:
///   1. CalibrateFreeLogitThreshold over `demos` with `config` and
///      PlannerCalibrationSeed(training_seed, variant); the strict threshold becomes its result,
///      AddCalibrationReports(name, ...) records it in `reports` (name "g" or "dense");
///      progress.strict;
///   2. the fallback threshold and reports[name + "_fallback_free_logit_threshold"] are set to
///      the strict threshold;
///   3. with config.fallback: CalibrateFallbackThreshold with the same demos, config and seed
///      below the new strict threshold (oracle margins per `oracle_threshold`); the fallback
///      threshold becomes its result, AddFallbackCalibrationReports records it;
///      progress.fallback.
/// The errors of either calibration are returned; `metadata` and `reports` then keep the steps
/// done before.
Result<VariantCalibration> CalibratePlannerThresholds(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                      model::LearnedVariant variant,
                                                      std::span<const CalibrationDemo> demos,
                                                      const CalibrationConfig& config, int training_seed,
                                                      const MetricsConfig& metrics, OracleThreshold oracle_threshold,
                                                      model::ModelMetadata& metadata,
                                                      std::map<std::string, double>& reports,
                                                      const CalibrationProgress& progress = {});

/// `curb calibrate`: sets a trained model's free-logit thresholds (g's, the dense model's and,
/// when it has one, the distilled student's, and their fallback thresholds) anew by CalibratePlannerThresholds on the demonstrations of
/// `data_paths` cut as in training (its frame stride), with the model's own training config
/// and seed unless overridden, and rewrites model_dir/model.yaml with them, their calibration
/// rates in the reports and a RecalibrationRecord. The weights are not touched. On the
/// training run's own validation windows, in the same order and with the same settings, it
/// gives the training run's thresholds.
struct RecalibrationOptions {
  std::string model_dir;
  std::vector<std::string> data_paths;
  std::optional<int> max_demos;         ///< Default: constraint.planner_calibration_demos of the model.
  std::optional<bool> consistent_only;  ///< Default: constraint.planner_calibration_consistent_only.
  std::function<void(const std::string&)> log;  ///< Sweep tables and results (stdout when empty).
};

/// Runs it; the calibrations of g, of the dense model and (when the directory has one) of the
/// distilled student, in that order (ModelVariants). kInvalidArgument when
/// no data is given, the model's config has the calibration off (planner_calibration_demos 0)
/// and no max_demos is given, or no demonstration is left; the errors of loading the model
/// (named) and of writing model.yaml otherwise. model.yaml is only rewritten when every model
/// was calibrated.
Result<std::vector<VariantCalibration>> RecalibrateModel(const RecalibrationOptions& options);

/// `curb eval --threshold-sweep`: the planner's rates with each learned model (ModelVariants) over
/// the demonstrations of `options` (model_dir, data_paths, frame_stride, max_demos) for each
/// free-logit threshold of `thresholds` (SweepFreeLogitThreshold), as markdown tables with the
/// best threshold of each (BestThreshold with the cap of the model's training config) and the
/// model's own, then the rates of the relaxed check per fallback threshold below the model's
/// own (SweepFallbackThreshold). With `consistent_only`, over the consistent demonstrations
/// only (DemonstrationDataCheck), as the planner calibration of training uses them. Errors of
/// loading the model or the data and of the sweeps are returned.
Result<std::string> RunThresholdSweep(const EvalOptions& options, std::span<const double> thresholds,
                                      bool consistent_only = false);

}  // namespace curb::learning
