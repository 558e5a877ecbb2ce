// The checkpoint of `curb train` in OUT/checkpoint/: state.yaml and the numbered directory it
// names (TrainingCheckpoint::files) with the weights, the optimizer state and the labels of the
// same checkpoint. A save writes a new numbered directory, then replaces state.yaml (rename),
// then removes the other numbered directories: a process killed at any moment leaves a
// state.yaml whose files are complete and its own.
//
//   state.yaml   phase, step, files, ood_threshold, config_hash, data_fingerprint, last_rates,
//                reports, log, and last `complete: true` (a state.yaml cut short lacks it)
//   NNNNNN/      vae.pt, g.pt, dense.pt (model::SaveModule), optimizer.pt (torch::save, when
//                the checkpoint is inside a phase), labels.bin
//   labels.bin   "CURBLBL1", uint64 count, then per pair: int32 demo, slice, iteration; uint8
//                free, source; the ego's int64 id and 7 doubles (s, d, heading, vs, vd, length,
//                width); native byte order
//
// Includes torch (via curb/model/networks.hpp): for the training code only.
#pragma once

#include <array>
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/demo_store.hpp"
#include "curb/model/networks.hpp"

namespace curb::learning {

/// The phases of `curb train`, in order (TrainingCheckpoint::phase).
enum TrainingPhase : int { kPhaseVae = 0, kPhaseConstraint = 1, kPhaseDense = 2, kPhaseDone = 3 };

/// The labels Algorithm 1 has produced so far (labels.bin of every checkpoint).
struct TrainingLabels {
  std::vector<LabelledPair> constrained;  ///< Constrained pairs of g and of the dense model.
  /// Beyond the paper: planner pairs of ordinary density without a violation, labelled free
  /// (constraint.planner_free_share).
  std::vector<LabelledPair> planner_free;
  /// Beyond the paper: rare-scene planner pairs constrained for the dense model only
  /// (constraint.dense_learns_rare_scene_pairs).
  std::vector<LabelledPair> dense_only_constrained;
};

/// The state of a run that state.yaml records.
struct TrainingCheckpoint {
  int phase = kPhaseVae;
  int step = 0;  ///< The next epoch (VAE, dense) or iteration (Algorithm 1) to run.
  double ood_threshold = 0.0;
  std::map<std::string, double> reports;
  /// Algorithm 1: the no-solution, collision and off-road % of the last iteration (empty before).
  std::vector<double> last_rates;
  std::string config_hash;       ///< CheckpointConfigHash of the training config's text.
  std::string data_fingerprint;  ///< The data's fingerprint (model::FingerprintFiles).
  std::string files;             ///< The numbered directory of this checkpoint's files.
};

/// The config hash a checkpoint records: 64-bit FNV-1a of `config_text` as 16 hex digits.
std::string CheckpointConfigHash(const std::string& config_text);

/// Writes a checkpoint into `dir` (created when missing): a numbered directory one past every
/// numbered directory present, with `model`'s three networks, `optimizer`'s state (none when
/// null) and `labels` (constrained, planner_free, dense_only_constrained, in that order); then
/// `state`, with its `files` set to that directory, and `log` as dir/state.yaml (written to
/// state.yaml.tmp and renamed); then removes every other numbered directory. kDataLoss naming
/// the file or directory that cannot be written.
Status SaveTrainingCheckpoint(const std::string& dir, TrainingCheckpoint& state, model::LearnedModel& model,
                              torch::optim::Optimizer* optimizer, const TrainingLabels& labels,
                              const std::string& log);

/// What a checkpoint must match to be resumed.
struct CheckpointExpectation {
  std::string config_hash;
  std::string data_fingerprint;
  /// The largest step of each phase (VAE epochs, Algorithm 1 iterations, dense epochs, 0).
  std::array<int, 4> last_step = {0, 0, 0, 0};
  std::size_t num_demos = 0;  ///< Every label must name a demonstration below this.
};

/// A checkpoint read back by LoadTrainingCheckpoint.
struct LoadedCheckpoint {
  TrainingCheckpoint state;
  TrainingLabels labels;  ///< Split by label: free, kPlannerRareScene constrained, constrained.
  std::string log;        ///< The log lines of the run up to the checkpoint.
};

/// Reads dir/state.yaml and the files it names and loads the three networks into `model`.
/// std::nullopt when dir/state.yaml does not exist. kFailedPrecondition when the checkpoint
/// was written with another config hash or data fingerprint than `expected`; kDataLoss naming
/// the file when state.yaml is not complete, lacks a key, or holds a phase, step, last_rates or
/// files value out of range, or when a network or labels.bin is missing or corrupt.
Result<std::optional<LoadedCheckpoint>> LoadTrainingCheckpoint(const std::string& dir,
                                                               const CheckpointExpectation& expected,
                                                               model::LearnedModel& model);

/// Restores `optimizer` from optimizer.pt of checkpoint `state` in `dir` when that checkpoint
/// is inside `phase` (state.phase == phase and state.step > 0: a phase resumed inside continues
/// with the optimizer's moments and step counts); does nothing otherwise. kDataLoss naming the
/// file when it is missing or corrupt.
Status LoadCheckpointOptimizer(const std::string& dir, const TrainingCheckpoint& state, int phase,
                               torch::optim::Optimizer& optimizer);

}  // namespace curb::learning
