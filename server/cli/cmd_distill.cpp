// `curb distill`: g's distilled student (curb/learning/distillation.hpp) added to a trained
// model directory.
#include <cstdio>
#include <string>
#include <vector>

#include "args.hpp"
#include "commands.hpp"
#include "curb/learning/distillation.hpp"

namespace curb::cli {

int RunDistill(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"model", "data", "config"});
  if (!args.ok()) {
    std::fprintf(stderr, "curb distill: %s\n", args.status().ToString().c_str());
    return 2;
  }
  auto model = args->Required("model");
  auto config = args->Required("config");
  const std::vector<std::string> data = args->List("data");
  if (!model.ok() || !config.ok() || data.empty()) {
    std::fprintf(stderr,
                 "curb distill: usage: curb distill --model DIR --config config/distill.yaml --data FILE...\n"
                 "  trains g's dense student on g's logits of the planner's candidates on the model's training\n"
                 "  windows (the data given, split as its training config splits them), calibrates its thresholds\n"
                 "  on the validation windows and adds distilled.pt to DIR (backend learned_distilled)\n");
    return 2;
  }
  learning::DistillOptions options;
  options.model_dir = *model;
  options.config_path = *config;
  options.data_paths = data;
  const Status s = learning::DistillModel(options);
  if (!s.ok()) {
    std::fprintf(stderr, "curb distill: %s\n", s.ToString().c_str());
    return 1;
  }
  return 0;
}

}  // namespace curb::cli
