// `curb eval`: plans held-out demonstrations with every oracle and prints the paper's table.
#include <cstdio>
#include <fstream>

#include "args.hpp"
#include "commands.hpp"
#include "dds_options.hpp"
#include "curb/core/atomic_file.hpp"
#include "curb/learning/calibration.hpp"
#include "curb/learning/eval_pooling.hpp"
#include "curb/learning/eval_report_writers.hpp"
#include "curb/learning/evaluation.hpp"

namespace curb::cli {

namespace {

std::string WindowList(const learning::EvalReport& report) {
  std::string windows;
  for (const auto& w : report.windows) windows += " " + w;
  return windows;
}

// The three tables of `curb eval` / `curb pool` on stdout and the JSON to `json_path`.
int PrintTablesAndWriteJson(const learning::EvalReport& report, const std::string& json_path, const char* who) {
  std::printf("\n%s", learning::EvalMarkdown(report).c_str());
  std::printf("\nvalid starts only (%d demonstrations start off the road, %d in a collision, in the log itself):\n\n%s",
              report.start_off_road, report.start_collision, learning::EvalValidStartMarkdown(report).c_str());
  std::printf("\nconsistent demonstrations only (valid starts whose logged future is clean as well: of the valid "
              "starts, %d logged futures leave the road, %d collide, by the data's noise):\n\n%s",
              report.future_off_road, report.future_collision, learning::EvalConsistentMarkdown(report).c_str());
  const std::string avoidable = learning::EvalAvoidableMarkdown(report);
  if (!avoidable.empty()) std::printf("\n%s", avoidable.c_str());
  if (const Status written = WriteFileAtomically(json_path, learning::EvalJson(report)); !written.ok()) {
    std::fprintf(stderr, "%s: %s\n", who, written.ToString().c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int RunEval(const std::vector<std::string>& argv) {
  const std::vector<std::string> flags = WithDdsFlags(
      {"model", "data", "json", "frame-stride", "max-demos", "rule-config", "curbd-deadline-ms", "details"});
  auto args = Args::Parse(argv, flags, {"curbd", "threshold-sweep", "consistent-only"});
  if (!args.ok()) {
    std::fprintf(stderr, "curb eval: %s\n", args.status().ToString().c_str());
    return 2;
  }
  if (args->Has("consistent-only") && !args->Has("threshold-sweep")) {
    std::fprintf(stderr, "curb eval: --consistent-only applies to --threshold-sweep only (the tables always include "
                         "the consistent demonstrations)\n");
    return 2;
  }
  auto model = args->Required("model");
  auto json = args->Required("json");
  auto stride = args->Integer("frame-stride", 1, 1, 1000);
  auto max_demos = args->Integer("max-demos", 0, 0, 100000000);
  const std::vector<std::string> data = args->List("data");
  if (!model.ok() || !json.ok() || data.empty() || !stride.ok() || !max_demos.ok()) {
    std::fprintf(stderr,
                 "curb eval: usage: curb eval --model DIR --data FILE... --json OUT [--frame-stride N] "
                 "[--max-demos N] [--rule-config FILE] [--details CSV]\n"
                 "                 [--threshold-sweep [--consistent-only]: only the planner's rates per free-logit\n"
                 "                  threshold, -8 to 4 every 0.25 (over the consistent demonstrations only)]\n"
                 "                 [--curbd [--curbd-deadline-ms MS] [DDS flags]]\n"
                 "  --curbd  also plan through a running curbd (curb::client::RemoteOracle): method \"curbd\"\n");
    if (!stride.ok()) std::fprintf(stderr, "curb eval: %s\n", stride.status().ToString().c_str());
    if (!max_demos.ok()) std::fprintf(stderr, "curb eval: %s\n", max_demos.status().ToString().c_str());
    return 2;
  }
  learning::EvalOptions options;
  options.model_dir = *model;
  options.data_paths = data;
  options.frame_stride = static_cast<int>(*stride);
  options.max_demos = static_cast<int>(*max_demos);
  if (args->Has("details")) {
    auto details = args->Required("details");
    if (!details.ok()) {
      std::fprintf(stderr, "curb eval: %s\n", details.status().ToString().c_str());
      return 2;
    }
    options.details_csv_path = *details;
  }
  if (args->Has("rule-config")) {
    auto path = args->Required("rule-config");
    if (!path.ok()) {
      std::fprintf(stderr, "curb eval: %s\n", path.status().ToString().c_str());
      return 2;
    }
    auto rule = LoadRuleBasedConfig(*path);
    if (!rule.ok()) {
      std::fprintf(stderr, "curb eval: %s\n", rule.status().ToString().c_str());
      return 2;
    }
    options.rule_based = *rule;
  }
  if (args->Has("threshold-sweep")) {
    std::vector<double> thresholds;
    for (double t = -8.0; t <= 4.0 + 1e-9; t += 0.25) thresholds.push_back(t);
    auto sweep = learning::RunThresholdSweep(options, thresholds, args->Has("consistent-only"));
    if (!sweep.ok()) {
      std::fprintf(stderr, "curb eval: threshold sweep: %s\n", sweep.status().ToString().c_str());
      return 1;
    }
    std::printf("%s", sweep->c_str());
    return 0;
  }
  if (args->Has("curbd")) {
    auto deadline_ms = args->Integer("curbd-deadline-ms", 5000, 1, 3600000);
    if (!deadline_ms.ok()) {
      std::fprintf(stderr, "curb eval: %s\n", deadline_ms.status().ToString().c_str());
      return 2;
    }
    auto client = ConnectFromArgs(*args, "curb_eval");
    if (!client.ok()) {
      std::fprintf(stderr, "curb eval: curbd: %s\n", client.status().ToString().c_str());
      return 1;
    }
    options.extra_oracles.emplace_back(
        "curbd", std::make_shared<client::RemoteOracle>(std::shared_ptr<client::Client>(std::move(*client)),
                                                        std::chrono::milliseconds(*deadline_ms)));
  }
  auto report = learning::RunEvaluation(options);
  if (!report.ok()) {
    std::fprintf(stderr, "curb eval: %s\n", report.status().ToString().c_str());
    return 1;
  }
  std::printf("\nwindows:%s; %d demonstrations (frame stride %d), %d skipped%s%s\n", WindowList(*report).c_str(),
              report->demonstrations, options.frame_stride, report->skipped, report->skipped ? ", first: " : "",
              report->first_skip_reason.c_str());
  return PrintTablesAndWriteJson(*report, *json, "curb eval");
}

int RunPool(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"details", "json", "baseline"});
  if (!args.ok()) {
    std::fprintf(stderr, "curb pool: %s\n", args.status().ToString().c_str());
    return 2;
  }
  auto json = args->Required("json");
  const std::vector<std::string> details = args->List("details");
  const std::vector<std::string> baseline = args->List("baseline");
  if (!json.ok() || details.empty()) {
    std::fprintf(stderr, "curb pool: usage: curb pool --details CSV... --json OUT [--baseline CSV...]\n"
                         "  pools the --details CSVs of several curb eval runs (each demonstration once) into one\n"
                         "  report: the same three tables and JSON as curb eval, planning times left out; with\n"
                         "  --baseline, the details CSVs of another run over the same data, also the run's rates\n"
                         "  minus the baseline's on the consistent demonstrations, with paired bootstrap intervals\n");
    return 2;
  }
  auto report = learning::PoolEvalDetails(details);
  if (!report.ok()) {
    std::fprintf(stderr, "curb pool: %s\n", report.status().ToString().c_str());
    return 1;
  }
  std::printf("\npooled %zu evaluations; windows:%s; %d demonstrations\n", details.size(), WindowList(*report).c_str(),
              report->demonstrations);
  if (const int rc = PrintTablesAndWriteJson(*report, *json, "curb pool"); rc != 0 || baseline.empty()) return rc;
  auto differences = learning::ComparePooledRuns(details, baseline);
  if (!differences.ok()) {
    std::fprintf(stderr, "curb pool: --baseline: %s\n", differences.status().ToString().c_str());
    return 1;
  }
  std::printf("\nagainst the baseline (%zu details CSVs), consistent demonstrations:\n\n%s", baseline.size(),
              learning::MethodDifferencesMarkdown(*differences).c_str());
  return 0;
}

int RunCalibrate(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"model", "data", "max-demos", "subset"});
  if (!args.ok()) {
    std::fprintf(stderr, "curb calibrate: %s\n", args.status().ToString().c_str());
    return 2;
  }
  auto model = args->Required("model");
  const std::vector<std::string> data = args->List("data");
  auto max_demos = args->Integer("max-demos", 0, 1, 100000000);
  if (!model.ok() || data.empty() || !max_demos.ok()) {
    if (!max_demos.ok()) std::fprintf(stderr, "curb calibrate: %s\n", max_demos.status().ToString().c_str());
    std::fprintf(stderr,
                 "curb calibrate: usage: curb calibrate --model DIR --data FILE... [--max-demos N] "
                 "[--subset consistent|all]\n"
                 "  sets the model's g, dense (and distilled) free-logit thresholds anew by the planner calibration of training\n"
                 "  on the windows given (frame stride, seed, cap and sweep of its training config) and rewrites\n"
                 "  DIR/model.yaml; --max-demos and --subset override the training config's\n"
                 "  planner_calibration_demos and planner_calibration_consistent_only\n");
    return 2;
  }
  learning::RecalibrationOptions options;
  options.model_dir = *model;
  options.data_paths = data;
  if (args->Has("max-demos")) options.max_demos = static_cast<int>(*max_demos);
  if (args->Has("subset")) {
    auto subset = args->Required("subset");
    if (!subset.ok() || (*subset != "consistent" && *subset != "all")) {
      std::fprintf(stderr, "curb calibrate: --subset must be `consistent` or `all`\n");
      return 2;
    }
    options.consistent_only = *subset == "consistent";
  }
  auto result = learning::RecalibrateModel(options);
  if (!result.ok()) {
    std::fprintf(stderr, "curb calibrate: %s\n", result.status().ToString().c_str());
    return 1;
  }
  std::printf("wrote %s/model.yaml\n", options.model_dir.c_str());
  return 0;
}

}  // namespace curb::cli
