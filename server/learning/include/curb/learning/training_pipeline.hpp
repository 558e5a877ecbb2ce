// `curb train`: the whole learning pipeline of the paper on recorded demonstrations.
//   1. density model p: the VAE on the training windows' expert pairs (cyclical beta);
//      p_th = a quantile of the validation windows' expert scores; Figure 2's separation.
//   2. Algorithm 1 (ConstraintLearner, curb/learning/algorithm1.hpp): g initialised from the
//      VAE and learned from the planner's pairs until converged; then g's free-logit
//      threshold from the validation experts and the planner (CalibratePlannerThresholds).
//   3. the dense drivable-area model from the same labels, its thresholds calibrated the same
//      way; its agreement with g on validation pairs and its speed.
// Writes the model directory (model_metadata.hpp) and OUT/training_log.txt; keeps a
// checkpoint in OUT/checkpoint/ (curb/learning/checkpoint.hpp) after every epoch / iteration
// and at the end of every phase, and resumes from it: a resumed run gives the uninterrupted
// run's model bit for bit (every epoch / iteration reseeds from (seed, phase, step); the
// optimizer state and the labels are part of the checkpoint).
#pragma once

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
  std::vector<std::string> train_windows;       ///< Window names of the training split.
  std::vector<std::string> validation_windows;  ///< Window names of the validation split.
  int train_demos = 0;                          ///< Demonstrations of the training windows.
  int validation_demos = 0;                     ///< Demonstrations of the validation windows.
  double ood_threshold = 0.0;                   ///< p_th: the VAE score above which a pair is rare.
  std::map<std::string, double> reports;        ///< model.yaml's reports.
  double wall_s = 0.0;                          ///< Wall time of this call (a resumed run: since resuming).
};

/// Runs the pipeline. Errors of loading, encoding and I/O are returned; kFailedPrecondition
/// when OUT/checkpoint was written by another config or other data; kDataLoss naming the file
/// when a checkpoint file is corrupt or missing; kCancelled after
/// TrainOptions::stop_after_checkpoints.
Result<TrainSummary> RunTraining(const TrainConfig& config, const TrainOptions& options);

/// `git rev-parse HEAD` of the working directory (with "-dirty" when `git status` shows
/// changes), or "unknown (<reason>)" when git gives none: the source revision a model's
/// metadata records (training and `curb calibrate`).
std::string SourceRevision();

}  // namespace curb::learning
