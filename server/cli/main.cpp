// `curb`: the command-line tool of Curb (data inspection, training, evaluation, querying).
#include <cstdio>
#include <string>
#include <vector>

#include "commands.hpp"
#include "curb/serving/backends.hpp"

namespace curb::cli {

const std::vector<Command>& Commands() {
  static const std::vector<Command> commands = {
      {"stats", "per-window counts and speed/gap distributions", "curb stats --data FILE...", RunStats},
      {"render", "write a picture of a demonstration's occupancy grid",
       "curb render --data FILE --vehicle ID --frame N --out FILE.png [--t SECONDS] [--scale K]", RunRender},
      {"train", "learn the density model, g (Algorithm 1) and the dense model; write a model directory",
       "curb train --config config/train.yaml --data FILE... --out DIR [--no-resume]", RunTrain},
      {"eval", "plan held-out demonstrations with every oracle; print the paper's table",
       "curb eval --model DIR --data FILE... --json OUT [--frame-stride N] [--max-demos N] [--rule-config FILE]",
       RunEval},
      {"pool", "pool the --details CSVs of several curb eval runs (e.g. cross-validation folds) into one table",
       "curb pool --details CSV... --json OUT", RunPool},
      {"calibrate", "set a trained model's free-logit thresholds anew from the planner's rates on given windows",
       "curb calibrate --model DIR --data FILE... [--max-demos N] [--subset consistent|all]", RunCalibrate},
      {"distill", "add g's distilled student (one forward pass per slice, g's judgement) to a trained model",
       "curb distill --model DIR --config config/distill.yaml --data FILE...", RunDistill},
      {"figures", "PNGs of Figure 2 (VAE reconstructions) and Figure 3 (drivable region)",
       "curb figures --model DIR --data FILE --out DIR [--vehicle ID [--frame N]] [--scale K]", RunFigures},
      {"replay", "publish a vehicle's scenes on rt/curb/scene (curbd answers with drivable areas)",
       "curb replay --data FILE --vehicle ID [--rate HZ] [--from N] [--to N] [--domain N] [--profile FILE]",
       RunReplay},
      {"query", "ask the running curbd for a scene's drivable area and write it as a PNG",
       "curb query --data FILE --vehicle ID --frame N --out MASK.png [--slice K] [--domain N] [--profile FILE]",
       RunQuery},
      {"check", "check the 91 planner candidates of a scene against the running curbd; print the verdicts",
       "curb check --data FILE --vehicle ID --frame N [--relaxed] [--domain N] [--profile FILE]", RunCheck},
      {"health", "print the running curbd's health; exit 0 only when it is serving (container and k8s probes)",
       "curb health [--max-age-s S] [--wait S] [--domain N] [--profile FILE]", RunHealth},
  };
  return commands;
}

}  // namespace curb::cli

namespace {
void PrintHelp() {
  std::printf("curb: learned driving constraints from demonstrations\n\nusage: curb <command> [flags]\n\n");
  for (const auto& c : curb::cli::Commands()) std::printf("  %-8s %s\n           %s\n", c.name, c.summary, c.usage);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintHelp();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  // train, eval, figures and the learned oracles allocate megabytes of tensors per call: keep
  // freed memory for reuse as curbd does.
  curb::serving::ConfigureServingProcess();
  for (const auto& c : curb::cli::Commands()) {
    if (name == c.name) return c.run(args);
  }
  std::fprintf(stderr, "curb: unknown command '%s' (try 'curb --help')\n", name.c_str());
  return 2;
}
