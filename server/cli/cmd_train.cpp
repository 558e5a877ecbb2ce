// `curb train`: learns the density model, the constraint function g (Algorithm 1) and the
// dense drivable-area model from demonstrations and writes a model directory.
#include <cstdio>

#include "args.hpp"
#include "commands.hpp"
#include "curb/learning/training_pipeline.hpp"

namespace curb::cli {

int RunTrain(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"config", "data", "out"}, {"no-resume"});
  if (!args.ok()) {
    std::fprintf(stderr, "curb train: %s\n", args.status().ToString().c_str());
    return 2;
  }
  auto config_path = args->Required("config");
  auto out = args->Required("out");
  const std::vector<std::string> data = args->List("data");
  if (!config_path.ok() || !out.ok() || data.empty()) {
    std::fprintf(stderr, "curb train: usage: curb train --config FILE --data FILE... --out DIR [--no-resume]\n");
    return 2;
  }
  auto config = learning::LoadTrainConfig(*config_path);
  if (!config.ok()) {
    std::fprintf(stderr, "curb train: %s\n", config.status().ToString().c_str());
    return 2;
  }
  learning::TrainOptions options;
  options.data_paths = data;
  options.out_dir = *out;
  options.resume = !args->Has("no-resume");
  auto summary = learning::RunTraining(*config, options);
  if (!summary.ok()) {
    std::fprintf(stderr, "curb train: %s\n", summary.status().ToString().c_str());
    return 1;
  }
  std::printf("\nreports:\n");
  for (const auto& [k, v] : summary->reports) std::printf("  %-45s %.4f\n", k.c_str(), v);
  return 0;
}

}  // namespace curb::cli
