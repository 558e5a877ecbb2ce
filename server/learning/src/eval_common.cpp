#include "eval_common.hpp"

#include <cstdio>
#include <utility>

namespace curb::learning {

Result<EvalSetup> LoadEvalSetup(const std::string& model_dir) {
  CURB_ASSIGN_OR_RETURN(model::ModelMetadata md, model::ReadModelMetadata(model_dir));
  CURB_ASSIGN_OR_RETURN(TrainConfig train, ParseTrainConfig(md.training_config, model_dir + "/model.yaml: training_config"));
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(train.planner));
  return EvalSetup{std::move(md), std::move(train), std::move(planner)};
}

std::function<void(const std::string&)> ProgressLog(const std::function<void(const std::string&)>& sink) {
  if (sink) return sink;
  return [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
}

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.4f", v);
  return buf;
}

bool HumanRowIsConsistent(const EvalRow& human) {
  return !human.start_off_road && !human.start_collision && human.solved && !human.off_road && !human.collision;
}

}  // namespace curb::learning
