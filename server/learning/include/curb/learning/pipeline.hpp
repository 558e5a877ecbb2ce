// `curb train`: the whole learning pipeline of the paper on recorded demonstrations.
//   1. density model p: the VAE on the training windows' expert pairs (cyclical beta);
//      p_th = a quantile of the validation windows' expert scores; Figure 2's separation.
//   2. Algorithm 1: g initialised from the VAE; loop { plan training demonstrations with the
//      current g (FrenetPlanner + in-process learned oracle); expert pairs -> free; planner
//      pairs with p < p_th (score above the threshold) -> constrained; update g } until
//      converged (see ConstraintTrainConfig).
//   3. the dense drivable-area model from the same labels; its agreement with g on
//      validation pairs and its speed.
// Writes the model directory (model_metadata.hpp) and OUT/training_log.txt; keeps a
// checkpoint in OUT/checkpoint/ after every epoch / iteration and at the end of every phase,
// and resumes from it: a resumed run gives the uninterrupted run's model bit for bit (every
// epoch / iteration reseeds from (seed, phase, step); the optimizer state and the labels are
// part of the checkpoint). OUT/checkpoint/state.yaml names the numbered directory with that
// checkpoint's weights, optimizer state and labels; it is replaced atomically after them, so
// a process killed at any moment, even while saving, leaves a consistent checkpoint.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/train_config.hpp"

namespace curb::learning {

/// Where `curb train` reads and writes.
struct TrainOptions {
  std::vector<std::string> data_paths;  ///< Recording files (all windows; split by SplitWindows).
  std::string out_dir;                  ///< The model directory to write.
  bool resume = true;                   ///< Continue from OUT/checkpoint when it matches.
  std::function<void(const std::string&)> log;  ///< Progress lines (stdout when empty).
  /// For tests of resuming (no config key, no CLI flag): when N > 0, the run stops right
  /// after writing its N-th checkpoint (counted within this call; none are written with
  /// `checkpoints: false`) and RunTraining returns kCancelled. OUT is then left as a process
  /// killed at that moment leaves it: OUT/checkpoint/ complete, no model.yaml, no
  /// training_log.txt. A run that finishes with fewer checkpoints returns normally. 0 = never.
  int stop_after_checkpoints = 0;
};

/// Numbers of a finished training run (also in model.yaml's reports).
struct TrainSummary {
  std::vector<std::string> train_windows;
  std::vector<std::string> validation_windows;
  int train_demos = 0;
  int validation_demos = 0;
  double ood_threshold = 0.0;
  std::map<std::string, double> reports;
  double wall_s = 0.0;
};

/// Runs the pipeline. Errors of loading, encoding and I/O are returned; kFailedPrecondition
/// when OUT/checkpoint was written by another config or other data; kDataLoss naming the file
/// when a checkpoint file is corrupt or missing; kCancelled after
/// TrainOptions::stop_after_checkpoints.
Result<TrainSummary> RunTraining(const TrainConfig& config, const TrainOptions& options);

/// `git rev-parse HEAD` of the working directory (with "-dirty" when `git status` shows
/// changes), or "unknown (<reason>)" when git gives none.
std::string SourceRevision();

/// The seed of the planner calibration's demonstration subset (CalibrateFreeLogitThreshold)
/// of a training run with `seed`, for g (`dense` false) or the dense model: `curb calibrate`
/// draws the same subset as training did from the same demonstrations.
std::uint64_t PlannerCalibrationSeed(int seed, bool dense);

}  // namespace curb::learning
