#include "curb/learning/calibration.hpp"

#include <cstdio>
#include <memory>
#include <utility>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/learning/training_pipeline.hpp"
#include "curb/model/learned_oracle.hpp"
#include "eval_common.hpp"
#include "training_common.hpp"

namespace curb::learning {

std::uint64_t PlannerCalibrationSeed(int seed, model::LearnedVariant variant) {
  return SeedFor(seed, 9, model::SeedStep(variant));
}

std::vector<CalibrationDemo> CalibrationDemosOf(const DemoStore& store, std::span<const int> demos) {
  std::vector<CalibrationDemo> out;
  out.reserve(demos.size());
  for (int d : demos) {
    const auto di = static_cast<std::size_t>(d);
    out.push_back({&store.demos[di].scene, &store.road(di), &store.demos[di].expert});
  }
  return out;
}

Result<VariantCalibration> CalibratePlannerThresholds(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                      model::LearnedVariant variant,
                                                      std::span<const CalibrationDemo> demos,
                                                      const CalibrationConfig& config, int training_seed,
                                                      const MetricsConfig& metrics, OracleThreshold oracle_threshold,
                                                      model::ModelMetadata& metadata,
                                                      std::map<std::string, double>& reports,
                                                      const CalibrationProgress& progress) {
  const std::string name = model::ShortName(variant);
  double& threshold = model::FreeLogitThreshold(metadata, variant);
  double& fallback = model::FallbackFreeLogitThreshold(metadata, variant);
  const std::uint64_t seed = PlannerCalibrationSeed(training_seed, variant);
  VariantCalibration vc;
  vc.variant = model::BackendName(variant);
  vc.threshold_before = threshold;
  CURB_ASSIGN_OR_RETURN(vc.result,
                        CalibrateFreeLogitThreshold(planner, oracle, threshold, demos, config, seed, metrics));
  threshold = vc.result.threshold;
  AddCalibrationReports(name, vc.result, reports);
  if (progress.strict) progress.strict(vc);
  fallback = threshold;
  reports[name + "_fallback_free_logit_threshold"] = threshold;
  if (!config.fallback) return vc;
  const double oracle_margins_from =
      oracle_threshold == OracleThreshold::kSharesMetadata ? threshold : vc.threshold_before;
  CURB_ASSIGN_OR_RETURN(vc.fallback, CalibrateFallbackThreshold(planner, oracle, oracle_margins_from, demos, threshold,
                                                                config, seed, metrics));
  fallback = vc.fallback->threshold;
  AddFallbackCalibrationReports(name, *vc.fallback, reports);
  if (progress.fallback) progress.fallback(vc);
  return vc;
}

Result<std::vector<VariantCalibration>> RecalibrateModel(const RecalibrationOptions& options) {
  const auto log = ProgressLog(options.log);
  if (options.data_paths.empty()) return InvalidArgumentError("calibration: no data files given");
  CURB_ASSIGN_OR_RETURN(EvalSetup setup, LoadEvalSetup(options.model_dir));
  const TrainConfig& train = setup.train;
  CalibrationConfig cc = train.constraint.planner_calibration;
  if (options.max_demos) cc.max_demos = *options.max_demos;
  if (options.consistent_only) cc.consistent_only = *options.consistent_only;
  if (cc.max_demos <= 0) {
    return InvalidArgumentError(options.model_dir + ": its training config has constraint.planner_calibration_demos " +
                                std::to_string(cc.max_demos) + " (calibration off): give the number of demonstrations");
  }
  std::vector<Recording> recordings;
  for (const auto& path : options.data_paths) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(path));
    recordings.push_back(std::move(rec));
  }
  const DemonstrationConfig dc = MakeDemonstrationConfig(train);
  std::vector<std::vector<Demonstration>> demos;
  std::vector<CalibrationDemo> offered;
  for (const Recording& rec : recordings) demos.push_back(BuildDemonstrations(rec, dc));
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    for (const Demonstration& d : demos[r]) offered.push_back({&d.scene, &recordings[r].road, &d.expert});
  }
  model::ModelMetadata md = setup.metadata;
  std::vector<VariantCalibration> out;
  for (const model::LearnedVariant v : model::ModelVariants(setup.metadata)) {
    const char* variant = model::BackendName(v);
    CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> oracle,
                          model::LoadLearnedOracle(options.model_dir, variant, train.grid));
    const std::string name = model::ShortName(v);
    CalibrationProgress progress;
    progress.strict = [&](const VariantCalibration& vc) {
      log(ThresholdSweepMarkdown(name, vc.result.rates));
      const ThresholdRates* chosen = vc.result.chosen();
      char line[400];
      std::snprintf(line, sizeof(line),
                    "%s: free-logit threshold %.3f -> %.3f (%d of %d demonstrations%s; collision / off-road / no "
                    "solution %.2f / %.2f / %.2f %%%s)\n",
                    variant, vc.threshold_before, vc.result.threshold, vc.result.used, vc.result.offered,
                    cc.consistent_only ? (", " + std::to_string(vc.result.consistent) + " consistent").c_str() : "",
                    chosen ? chosen->summary.collision_pct : 0.0, chosen ? chosen->summary.offroad_pct : 0.0,
                    chosen ? chosen->summary.no_solution_pct : 0.0,
                    vc.result.met_cap ? "" : "; no threshold met the collision cap: the fewest of the sweep");
      log(line);
    };
    progress.fallback = [&](const VariantCalibration& vc) {
      log(ThresholdSweepMarkdown(name + " fallback", vc.fallback->rates));
      const ThresholdRates* fb = vc.fallback->chosen();
      char line[400];
      std::snprintf(line, sizeof(line),
                    "%s: fallback free-logit threshold %.3f (%d of %d consistent demonstrations; collision / off-road "
                    "/ no solution %.2f / %.2f / %.2f %%)\n",
                    variant, vc.fallback->threshold, vc.fallback->used, vc.fallback->consistent,
                    fb ? fb->summary.collision_pct : 0.0, fb ? fb->summary.offroad_pct : 0.0,
                    fb ? fb->summary.no_solution_pct : 0.0);
      log(line);
    };
    // The oracle has the thresholds of the file: its margins stay relative to threshold_before.
    CURB_ASSIGN_OR_RETURN(VariantCalibration vc,
                          CalibratePlannerThresholds(setup.planner, *oracle, v, offered, cc, train.seed,
                                                     train.planner.metrics, OracleThreshold::kAsLoaded, md, md.reports,
                                                     progress));
    out.push_back(std::move(vc));
  }
  CURB_ASSIGN_OR_RETURN(auto fingerprints, model::FingerprintFiles(options.data_paths));
  model::RecalibrationRecord record;
  record.data_fingerprint = fingerprints.first;
  record.data_files = fingerprints.second;
  record.consistent_only = cc.consistent_only;
  record.demos = out.front().result.used;
  record.source_revision = SourceRevision();
  md.recalibration = record;
  CURB_RETURN_IF_ERROR(model::WriteModelMetadata(options.model_dir, md));
  return out;
}

Result<std::string> RunThresholdSweep(const EvalOptions& options, std::span<const double> thresholds,
                                      bool consistent_only) {
  CURB_ASSIGN_OR_RETURN(EvalSetup setup, LoadEvalSetup(options.model_dir));
  const model::ModelMetadata& md = setup.metadata;
  const TrainConfig& train = setup.train;
  DemonstrationConfig dc = MakeDemonstrationConfig(train);
  dc.frame_stride = options.frame_stride;
  std::vector<Recording> recordings;
  std::vector<std::vector<Demonstration>> demos;
  for (const auto& path : options.data_paths) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(path));
    recordings.push_back(std::move(rec));
  }
  std::vector<SweepInstance> instances;
  int offered = 0;
  for (const Recording& rec : recordings) demos.push_back(BuildDemonstrations(rec, dc));
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    for (const Demonstration& d : demos[r]) {
      if (options.max_demos > 0 && offered >= options.max_demos) break;
      ++offered;
      if (consistent_only) {
        auto check = CheckDemonstrationData(d.expert, d.scene, recordings[r].road, train.planner.metrics);
        if (!check.ok() || !check->consistent()) continue;
      }
      instances.push_back({&d.scene, &recordings[r].road});
    }
  }
  std::string out;
  for (const model::LearnedVariant v : model::ModelVariants(setup.metadata)) {
    const char* variant = model::BackendName(v);
    CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> oracle,
                          model::LoadLearnedOracle(options.model_dir, variant, train.grid));
    const double own = model::FreeLogitThreshold(md, v);
    CURB_ASSIGN_OR_RETURN(std::vector<ThresholdRates> rates,
                          SweepFreeLogitThreshold(setup.planner, *oracle, own, instances, thresholds, train.planner.metrics));
    char line[300];
    std::snprintf(line, sizeof(line),
                  "\n%s: model threshold %.3f, best of the sweep (planner_calibration_max_collision_pct of its "
                  "training config) %.3f (%zu %sdemonstrations of %d)\n\n",
                  variant, own, BestThreshold(rates, train.constraint.planner_calibration.max_collision_pct),
                  instances.size(), consistent_only ? "consistent " : "", offered);
    out += line + ThresholdSweepMarkdown(variant, rates);
    const double fallback = model::FallbackFreeLogitThreshold(md, v);
    std::vector<double> fallbacks;
    for (double t : thresholds) {
      if (t < own - 1e-9) fallbacks.push_back(t);
    }
    fallbacks.push_back(own);
    CURB_ASSIGN_OR_RETURN(std::vector<ThresholdRates> fb_rates,
                          SweepFallbackThreshold(setup.planner, *oracle, own, instances, own, fallbacks,
                                                 train.planner.metrics));
    std::snprintf(line, sizeof(line),
                  "\n%s with the relaxed check (PlannerConfig::relaxed_fallback): strict threshold %.3f, the model's "
                  "fallback threshold %.3f; rates per fallback threshold:\n\n",
                  variant, own, fallback);
    out += line + ThresholdSweepMarkdown(std::string(variant) + " fallback", fb_rates);
  }
  return out;
}

}  // namespace curb::learning
