// Private to curb::learning: what `curb eval`, `curb pool`, `curb calibrate` and the threshold
// sweep share: the model directory's setup, the progress log and the consistency of a
// demonstration's human row.
#pragma once

#include <functional>
#include <string>

#include "curb/core/status.hpp"
#include "curb/learning/evaluation.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/model/model_metadata.hpp"
#include "curb/planner/frenet_planner.hpp"

namespace curb::learning {

/// What every evaluation takes from the model directory: its metadata, its training config
/// (planner, grid, demonstration cut) and the planner built from it.
struct EvalSetup {
  model::ModelMetadata metadata;
  TrainConfig train;
  FrenetPlanner planner;
};

/// Reads model_dir/model.yaml, parses its training_config and builds the planner. Errors of
/// reading and parsing, naming the file.
Result<EvalSetup> LoadEvalSetup(const std::string& model_dir);

/// `sink` when set, else a line on stdout (flushed: progress of long runs).
std::function<void(const std::string&)> ProgressLog(const std::function<void(const std::string&)>& sink);

/// `v` with "%.4f".
std::string Num(double v);

/// A demonstration is consistent when its human row starts valid (on the road, no overlap) and
/// its logged future is clean as well (EvalReport::methods_consistent).
bool HumanRowIsConsistent(const EvalRow& human);

}  // namespace curb::learning
