#include "curb/learning/training_pipeline.hpp"

#include "curb/core/atomic_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>

#include "curb/learning/algorithm1.hpp"
#include "curb/learning/calibration.hpp"
#include "curb/learning/checkpoint.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/metrics.hpp"
#include "training_common.hpp"

namespace curb::learning {
namespace fs = std::filesystem;
namespace {

// The phases of `curb train` over one TrainingCheckpoint: the VAE and p_th (kPhaseVae),
// Algorithm 1 and g's thresholds (kPhaseConstraint), the dense model and its thresholds
// (kPhaseDense).
class Pipeline {
 public:
  Pipeline(const TrainConfig& config, const TrainOptions& options) : cfg_(config), opt_(options) {}

  Result<TrainSummary> Run();

 private:
  void Log(const std::string& line) {
    if (opt_.log) {
      opt_.log(line);
    } else {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    }
    log_lines_ += line + "\n";
  }
  std::string CheckpointDir() const { return (fs::path(opt_.out_dir) / "checkpoint").string(); }
  Status SaveCheckpoint(torch::optim::Optimizer* optimizer);
  Result<bool> LoadCheckpoint();
  Status ResumeOptimizer(int phase, torch::optim::Optimizer& optimizer);
  Result<torch::Tensor> Batch(std::span<const LabelledPair> pairs);
  Status TrainVae();
  Status CalibrateDensity();
  Status RunAlgorithm1();
  Status TrainDense();
  Status MeasureDense();
  Status CalibrateThresholds(model::LearnedVariant variant);
  Status CalibrateOnPlanner(model::LearnedVariant variant);

  const TrainConfig& cfg_;
  const TrainOptions& opt_;
  DemoStore store_;
  std::vector<std::string> train_windows_, val_windows_;
  std::vector<int> train_demos_, val_demos_;
  std::vector<LabelledPair> train_experts_, val_experts_;
  TrainingLabels labels_;
  std::unique_ptr<grid::GridEncoder> encoder_;
  std::shared_ptr<model::LearnedModel> model_;
  TrainingCheckpoint ck_;
  int checkpoints_written_ = 0;  // by this run (TrainOptions::stop_after_checkpoints)
  std::string log_lines_;
  std::vector<float> buffer_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  TrainingClock::time_point start_ = TrainingClock::now();
};

Result<torch::Tensor> Pipeline::Batch(std::span<const LabelledPair> pairs) {
  return EncodeGrids(store_, *encoder_, pairs, buffer_);
}

Status Pipeline::SaveCheckpoint(torch::optim::Optimizer* optimizer) {
  if (!cfg_.checkpoints) return Status::Ok();
  CURB_RETURN_IF_ERROR(SaveTrainingCheckpoint(CheckpointDir(), ck_, *model_, optimizer, labels_, log_lines_));
  ++checkpoints_written_;
  if (opt_.stop_after_checkpoints > 0 && checkpoints_written_ == opt_.stop_after_checkpoints) {
    return Status(StatusCode::kCancelled,
                  Fmt("%s: stopped after checkpoint %d of this run (phase %d, step %d) as "
                      "TrainOptions::stop_after_checkpoints asked; rerun to resume",
                      CheckpointDir().c_str(), checkpoints_written_, ck_.phase, ck_.step));
  }
  return Status::Ok();
}

Result<bool> Pipeline::LoadCheckpoint() {
  if (!cfg_.checkpoints || !opt_.resume) return false;
  CheckpointExpectation expected;
  expected.config_hash = ck_.config_hash;
  expected.data_fingerprint = ck_.data_fingerprint;
  expected.last_step = {cfg_.vae.epochs, cfg_.constraint.max_iterations, cfg_.dense.epochs, 0};
  expected.num_demos = store_.demos.size();
  CURB_ASSIGN_OR_RETURN(std::optional<LoadedCheckpoint> loaded,
                        LoadTrainingCheckpoint(CheckpointDir(), expected, *model_));
  if (!loaded) return false;
  ck_ = std::move(loaded->state);
  labels_ = std::move(loaded->labels);
  log_lines_ = std::move(loaded->log);
  return true;
}

Status Pipeline::ResumeOptimizer(int phase, torch::optim::Optimizer& optimizer) {
  return LoadCheckpointOptimizer(CheckpointDir(), ck_, phase, optimizer);
}

Status Pipeline::TrainVae() {
  auto& vae = model_->density;
  const auto& vc = cfg_.vae;
  const int n = static_cast<int>(train_experts_.size());
  const int steps_per_epoch = (n + vc.batch_size - 1) / vc.batch_size;
  CyclicalBetaSchedule schedule{std::max(1, vc.epochs * steps_per_epoch), vc.beta_cycles, vc.beta_ramp_proportion,
                                vc.beta_max};
  schedule.cycles = std::min(schedule.cycles, schedule.total_steps);
  CURB_RETURN_IF_ERROR(schedule.Validate());
  optimizer_ = std::make_unique<torch::optim::Adam>(vae->parameters(), torch::optim::AdamOptions(vc.learning_rate));
  CURB_RETURN_IF_ERROR(ResumeOptimizer(kPhaseVae, *optimizer_));
  Log(Fmt("[vae] %d train pairs, %d validation pairs, %d epochs x %d steps, batch %d, beta: %d cycles, R=%.2f",
          n, static_cast<int>(val_experts_.size()), vc.epochs, steps_per_epoch, vc.batch_size, schedule.cycles,
          schedule.ramp_proportion));
  std::mt19937_64 rng;
  const auto phase_start = TrainingClock::now();
  const int first_epoch = ck_.step;
  for (int epoch = ck_.step; epoch < vc.epochs; ++epoch) {
    SeedAll(cfg_.seed, kPhaseVae, epoch, rng);
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    double sum_rec = 0, sum_kl = 0, sum_total = 0;
    const auto epoch_start = TrainingClock::now();
    std::vector<LabelledPair> batch;
    for (int s = 0; s < steps_per_epoch; ++s) {
      batch.clear();
      for (int i = s * vc.batch_size; i < std::min(n, (s + 1) * vc.batch_size); ++i) {
        batch.push_back(train_experts_[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])]);
      }
      CURB_ASSIGN_OR_RETURN(torch::Tensor x, Batch(batch));
      const double beta = schedule(epoch * steps_per_epoch + s);
      const VaeLosses l = VaeStep(vae, *optimizer_, x, beta, vc.kl_normaliser);
      sum_rec += l.reconstruction;
      sum_kl += l.kl;
      sum_total += l.total;
      const int every = std::max(1, steps_per_epoch / 5);
      if ((s + 1) % every == 0 && s + 1 < steps_per_epoch) {
        const double done = (epoch - first_epoch) * steps_per_epoch + s + 1;
        const double total = (vc.epochs - first_epoch) * steps_per_epoch;
        const double el = SecondsSince(phase_start);
        Log(Fmt("[vae] epoch %d/%d step %d/%d beta %.3f rec %.4f kl %.4f | %.0f pairs/s, ETA vae %s", epoch + 1,
                vc.epochs, s + 1, steps_per_epoch, beta, sum_rec / (s + 1), sum_kl / (s + 1),
                (s + 1) * vc.batch_size / SecondsSince(epoch_start), Hms(el / done * (total - done)).c_str()));
      }
    }
    // Validation losses at beta_max (a fixed yardstick across epochs).
    double vrec = 0, vkl = 0;
    int vb = 0;
    const std::size_t vmax = std::min<std::size_t>(val_experts_.size(), 2048);
    for (std::size_t i = 0; i < vmax; i += 128) {
      const std::size_t m = std::min<std::size_t>(128, vmax - i);
      CURB_ASSIGN_OR_RETURN(torch::Tensor x, Batch(std::span(val_experts_).subspan(i, m)));
      const VaeLosses l = VaeEvaluate(vae, x, vc.beta_max, vc.kl_normaliser);
      vrec += l.reconstruction;
      vkl += l.kl;
      ++vb;
    }
    Log(Fmt("[vae] epoch %d/%d done in %s: train loss %.4f (rec %.4f, kl %.4f) | validation rec %.4f kl %.4f", epoch + 1,
            vc.epochs, Hms(SecondsSince(epoch_start)).c_str(), sum_total / steps_per_epoch, sum_rec / steps_per_epoch,
            sum_kl / steps_per_epoch, vb ? vrec / vb : 0.0, vb ? vkl / vb : 0.0));
    ck_.reports["vae_validation_rmse"] = vb ? vrec / vb : 0.0;
    ck_.step = epoch + 1;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(optimizer_.get()));
  }
  return Status::Ok();
}

Status Pipeline::CalibrateDensity() {
  CURB_ASSIGN_OR_RETURN(std::vector<double> scores, ScorePairs(model_->density, store_, *encoder_, val_experts_, 128));
  ck_.ood_threshold = Quantile(scores, cfg_.vae.ood_quantile);
  ck_.reports["ood_threshold"] = ck_.ood_threshold;
  ck_.reports["validation_expert_score_median"] = Quantile(scores, 0.5);
  Log(Fmt("[density] p_th = %.5f (quantile %.3f of %zu validation expert scores; median %.5f)", ck_.ood_threshold,
          cfg_.vae.ood_quantile, scores.size(), Quantile(scores, 0.5)));
  // Figure 2: expert pairs and the same pairs with the nearest other moved too close.
  std::mt19937_64 rng(SeedFor(cfg_.seed, 9, 0));
  std::vector<std::size_t> idx(val_experts_.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::shuffle(idx.begin(), idx.end(), rng);
  std::vector<double> expert_scores, close_scores;
  std::vector<float> grid(encoder_->floats_per_grid());
  torch::NoGradGuard no_grad;
  for (std::size_t j = 0; j < idx.size() && close_scores.size() < static_cast<std::size_t>(cfg_.figure2.max_samples); ++j) {
    const LabelledPair& p = val_experts_[idx[j]];
    std::vector<FrenetAgentState> others;
    if (!TooCloseOthers(store_, p.demo, p.slice, cfg_.figure2.gap_m, others)) continue;
    expert_scores.push_back(scores[idx[j]]);
    CURB_RETURN_IF_ERROR(encoder_->Encode(p.ego, others, store_.road(static_cast<std::size_t>(p.demo)), grid.data()));
    const torch::Tensor x = torch::from_blob(grid.data(), {1, grid::kNumChannels, cfg_.grid.spec.rows, cfg_.grid.spec.cols});
    close_scores.push_back(model::OodScore(model_->density, x).item<double>());
  }
  const double ref = Quantile(scores, cfg_.figure2.reference_quantile);
  const auto above = [](const std::vector<double>& v, double t) {
    return v.empty() ? 0.0 : 100.0 * std::count_if(v.begin(), v.end(), [&](double s) { return s > t; }) / v.size();
  };
  ck_.reports["figure2_samples"] = static_cast<double>(close_scores.size());
  ck_.reports["figure2_too_close_above_expert_q95_pct"] = above(close_scores, ref);
  ck_.reports["figure2_too_close_above_p_th_pct"] = above(close_scores, ck_.ood_threshold);
  ck_.reports["figure2_expert_above_p_th_pct"] = above(expert_scores, ck_.ood_threshold);
  ck_.reports["figure2_expert_score_median"] = Quantile(expert_scores, 0.5);
  ck_.reports["figure2_too_close_score_median"] = Quantile(close_scores, 0.5);
  Log(Fmt("[figure2] %zu validation pairs, nearest other moved to %.1f m ahead: median score expert %.5f vs too-close "
          "%.5f; too-close above the experts' %.0fth percentile (%.5f): %.1f%%, above p_th: %.1f%%",
          close_scores.size(), cfg_.figure2.gap_m, Quantile(expert_scores, 0.5), Quantile(close_scores, 0.5),
          100 * cfg_.figure2.reference_quantile, ref, above(close_scores, ref), above(close_scores, ck_.ood_threshold)));
  return Status::Ok();
}


Status Pipeline::RunAlgorithm1() {
  ConstraintLearner::Hooks hooks;
  hooks.log = [this](const std::string& line) { Log(line); };
  hooks.resume_optimizer = [this](torch::optim::Optimizer& o) { return ResumeOptimizer(kPhaseConstraint, o); };
  hooks.save_checkpoint = [this](torch::optim::Optimizer& o) { return SaveCheckpoint(&o); };
  ConstraintLearner learner(cfg_, store_, *encoder_, train_demos_, train_experts_, model_, labels_, ck_,
                            std::move(hooks));
  return learner.Run();
}

Status Pipeline::TrainDense() {
  const auto& dc = cfg_.dense;
  auto& dense = model_->dense;
  optimizer_ = std::make_unique<torch::optim::Adam>(dense->parameters(), torch::optim::AdamOptions(dc.learning_rate));
  CURB_RETURN_IF_ERROR(ResumeOptimizer(kPhaseDense, *optimizer_));
  std::vector<LabelledPair> samples = train_experts_;
  samples.insert(samples.end(), labels_.constrained.begin(), labels_.constrained.end());
  samples.insert(samples.end(), labels_.dense_only_constrained.begin(), labels_.dense_only_constrained.end());
  const int n = static_cast<int>(samples.size());
  const int steps = (n + dc.batch_size - 1) / dc.batch_size;
  long parameters = 0;
  for (const auto& p : dense->parameters()) parameters += p.numel();
  Log(Fmt("[dense] %d samples (%zu free, %zu constrained, %zu of them for the dense model only), %d epochs x %d "
          "steps; %d velocity bins (vs %zu from %g to %g m/s, vd %zu from %g to %g m/s), %ld parameters",
          n, train_experts_.size(), labels_.constrained.size() + labels_.dense_only_constrained.size(),
          labels_.dense_only_constrained.size(), dc.epochs, steps, dc.arch.num_bins(),
          dc.arch.vs_bins_mps.size(), dc.arch.vs_bins_mps.front(), dc.arch.vs_bins_mps.back(),
          dc.arch.vd_bins_mps.size(), dc.arch.vd_bins_mps.front(), dc.arch.vd_bins_mps.back(), parameters));
  std::mt19937_64 rng;
  const auto phase_start = TrainingClock::now();
  const int first_epoch = ck_.step;
  for (int epoch = ck_.step; epoch < dc.epochs; ++epoch) {
    SeedAll(cfg_.seed, kPhaseDense, epoch, rng);
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    double bce = 0, acc = 0;
    int used = 0;
    const auto epoch_start = TrainingClock::now();
    for (int s = 0; s < steps; ++s) {
      std::vector<LabelledPair> batch;
      for (int i = s * dc.batch_size; i < std::min(n, (s + 1) * dc.batch_size); ++i) {
        batch.push_back(samples[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])]);
      }
      CURB_ASSIGN_OR_RETURN(const DenseBatch b, MakeDenseBatch(store_, *encoder_, dc.arch, batch));
      if (b.size() == 0) continue;
      const DenseLosses l = DenseStep(dense, *optimizer_, b);
      bce += l.bce;
      acc += l.accuracy;
      ++used;
      const int every = std::max(1, steps / 4);
      if ((s + 1) % every == 0 && s + 1 < steps) {
        const double done = (epoch - first_epoch) * steps + s + 1;
        const double total = (dc.epochs - first_epoch) * steps;
        Log(Fmt("[dense] epoch %d/%d step %d/%d bce %.4f acc %.1f%% | ETA dense %s", epoch + 1, dc.epochs, s + 1,
                steps, bce / used, 100 * acc / used,
                Hms(SecondsSince(phase_start) / done * (total - done)).c_str()));
      }
    }
    Log(Fmt("[dense] epoch %d/%d done in %s: bce %.4f, balanced-batch accuracy %.1f%%", epoch + 1, dc.epochs,
            Hms(SecondsSince(epoch_start)).c_str(), used ? bce / used : 0.0, used ? 100 * acc / used : 0.0));
    ck_.step = epoch + 1;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(optimizer_.get()));
  }
  return Status::Ok();
}

// Lowers the free-logit threshold of g (or of the dense model) to the configured quantile of
// the validation experts' logits (never above 0).
Status Pipeline::CalibrateThresholds(model::LearnedVariant variant) {
  const double q = ExpertFreeQuantile(cfg_, variant);
  std::mt19937_64 rng(SeedFor(cfg_.seed, 7, model::SeedStep(variant)));
  std::vector<LabelledPair> pairs = val_experts_;
  std::shuffle(pairs.begin(), pairs.end(), rng);
  pairs.resize(std::min<std::size_t>(pairs.size(), 6000));
  std::vector<double> logits;
  if (variant == model::LearnedVariant::kDense) {
    CURB_ASSIGN_OR_RETURN(logits, DenseLogits(model_->dense, store_, *encoder_, pairs, 64));
    logits.erase(std::remove_if(logits.begin(), logits.end(), [](double v) { return std::isnan(v); }), logits.end());
  } else {
    CURB_ASSIGN_OR_RETURN(logits, FreeLogits(model_->constraint, store_, *encoder_, pairs, 128));
  }
  const double threshold = q > 0.0 ? std::min(0.0, Quantile(logits, q)) : 0.0;
  const double free_pct =
      logits.empty() ? 0.0
                     : 100.0 * std::count_if(logits.begin(), logits.end(), [&](double v) { return v >= threshold; }) /
                           logits.size();
  const double free_at_0 =
      logits.empty() ? 0.0
                     : 100.0 * std::count_if(logits.begin(), logits.end(), [](double v) { return v >= 0.0; }) /
                           logits.size();
  const std::string name = model::ShortName(variant);
  ck_.reports[name + "_free_logit_threshold"] = threshold;
  ck_.reports[name + "_validation_expert_free_pct"] = free_pct;
  ck_.reports[name + "_validation_expert_free_pct_at_0"] = free_at_0;
  model::FreeLogitThreshold(model_->metadata, variant) = threshold;
  // No relaxation until the planner calibration sets a fallback threshold.
  model::FallbackFreeLogitThreshold(model_->metadata, variant) = threshold;
  ck_.reports[name + "_fallback_free_logit_threshold"] = threshold;
  Log(Fmt("[%s] validation expert pairs free: %.2f%% at logit 0; threshold %.3f (quantile %.4f) -> %.2f%% free (%zu pairs)",
          name.c_str(), free_at_0, threshold, q, free_pct, logits.size()));
  return Status::Ok();
}

// The free-logit thresholds (strict and fallback) from the planner's rates on validation
// demonstrations (constraint.planner_calibration_*; CalibratePlannerThresholds, shared with
// curb calibrate).
Status Pipeline::CalibrateOnPlanner(model::LearnedVariant variant) {
  const CalibrationConfig& cc = cfg_.constraint.planner_calibration;
  if (cc.max_demos <= 0) return Status::Ok();
  auto start = TrainingClock::now();
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(cfg_.planner));
  CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> oracle,
                        model::MakeLearnedOracle(model_, model::BackendName(variant), cfg_.grid));
  const std::vector<CalibrationDemo> demos = CalibrationDemosOf(store_, val_demos_);
  const std::string name = model::ShortName(variant);
  CalibrationProgress progress;
  progress.strict = [&](const VariantCalibration& vc) {
    const CalibrationResult& cal = vc.result;
    const ThresholdRates* chosen = cal.chosen();
    const double chosen_collision_pct = chosen ? chosen->summary.collision_pct : 0.0;
    std::istringstream table(ThresholdSweepMarkdown(name, cal.rates));
    for (std::string line; std::getline(table, line);) Log("[calibration] " + line);
    const std::string which =
        cc.consistent_only ? Fmt("%d of the %d consistent of %d validation demonstrations", cal.used, cal.consistent,
                                 cal.offered)
                           : Fmt("%d of %d validation demonstrations", cal.used, cal.offered);
    Log(Fmt("[calibration] %s: free-logit threshold %.3f -> %.3f (smallest off-road + no-solution %% of the planner "
            "with collisions <= %.2f %%%s on %s, beyond the paper) in %s",
            name.c_str(), vc.threshold_before, cal.threshold, cal.met_cap ? cc.max_collision_pct : chosen_collision_pct,
            cal.met_cap ? "" : ", the fewest of the sweep: none met the cap", which.c_str(),
            Hms(SecondsSince(start)).c_str()));
    start = TrainingClock::now();  // the fallback calibration's own time
  };
  progress.fallback = [&](const VariantCalibration& vc) {
    const CalibrationResult& fb = *vc.fallback;
    std::istringstream fb_table(
        ThresholdSweepMarkdown(name + " fallback (strict " + Fmt("%.2f", vc.result.threshold) + ")", fb.rates));
    for (std::string line; std::getline(fb_table, line);) Log("[calibration] " + line);
    const ThresholdRates* fb_chosen = fb.chosen();
    Log(Fmt("[calibration] %s: fallback free-logit threshold %.3f (smallest off-road + no-solution %% of the planner "
            "with the relaxed check, at most %.2f collision points more than the strict threshold alone, on %d of the "
            "%d consistent of %d validation demonstrations: %.2f / %.2f / %.2f %%, beyond the paper) in %s",
            name.c_str(), fb.threshold, cc.fallback_max_added_collision_pct, fb.used, fb.consistent, fb.offered,
            fb_chosen ? fb_chosen->summary.collision_pct : 0.0, fb_chosen ? fb_chosen->summary.offroad_pct : 0.0,
            fb_chosen ? fb_chosen->summary.no_solution_pct : 0.0, Hms(SecondsSince(start)).c_str()));
  };
  // The oracle shares model_'s metadata: after the strict step its margins are relative to the
  // new strict threshold.
  return CalibratePlannerThresholds(planner, *oracle, variant, demos, cc, cfg_.seed, cfg_.planner.metrics,
                                    OracleThreshold::kSharesMetadata, model_->metadata, ck_.reports, progress)
      .status();
}

// Agreement of the dense model with g on validation pairs (the experts' and every candidate
// of a seeded subset of validation demonstrations), and the speed of both.
Status Pipeline::MeasureDense() {
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(cfg_.planner));
  std::mt19937_64 rng(SeedFor(cfg_.seed, 8, 0));
  std::vector<int> subset = val_demos_;
  std::shuffle(subset.begin(), subset.end(), rng);
  subset.resize(std::min<std::size_t>(subset.size(), 20));
  std::vector<LabelledPair> pairs = ExpertPairs(store_, subset);
  for (int d : subset) {
    const auto di = static_cast<std::size_t>(d);
    auto cands = planner.Candidates(store_.demos[di].scene, store_.road(di));
    if (!cands.ok()) continue;
    for (const Candidate& c : *cands) {
      for (std::size_t k = 1; k < c.ego_at_slices.size(); ++k) {
        LabelledPair p;
        p.demo = d;
        p.slice = static_cast<int>(k);
        p.ego = c.ego_at_slices[k];
        pairs.push_back(p);
      }
    }
  }
  auto t0 = TrainingClock::now();
  CURB_ASSIGN_OR_RETURN(std::vector<double> g_logits, FreeLogits(model_->constraint, store_, *encoder_, pairs, 128));
  const double g_s = SecondsSince(t0);
  CURB_ASSIGN_OR_RETURN(std::vector<double> d_logits, DenseLogits(model_->dense, store_, *encoder_, pairs, 64));
  const double th = model_->metadata.free_logit_threshold;
  const double dth = model_->metadata.dense_free_logit_threshold;
  int both = 0, agree = 0, g_free = 0, d_free = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (std::isnan(d_logits[i])) continue;
    ++both;
    const bool gf = g_logits[i] >= th, df = d_logits[i] >= dth;
    g_free += gf;
    d_free += df;
    agree += gf == df;
  }
  ck_.reports["dense_agreement_pct"] = both ? 100.0 * agree / both : 0.0;
  ck_.reports["dense_agreement_pairs"] = both;
  ck_.reports["g_pairs_per_s"] = pairs.size() / std::max(g_s, 1e-9);
  Log(Fmt("[dense] agreement with g on %d validation pairs (experts + all candidates of %zu demonstrations): %.1f%% "
          "(g free %.1f%%, dense free %.1f%%); g: %.0f pairs/s incl. encoding",
          both, subset.size(), both ? 100.0 * agree / both : 0.0, both ? 100.0 * g_free / both : 0.0,
          both ? 100.0 * d_free / both : 0.0, pairs.size() / std::max(g_s, 1e-9)));
  CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> dense_oracle,
                        model::MakeLearnedOracle(model_, "learned_dense", cfg_.grid));
  // Speed of the two dense paths on the same validation scenes: DrivableArea (11 slices) and
  // the Check of the planner's candidates (every slice, no early stop: the worst case).
  std::vector<double> area_ms, check_ms;
  std::size_t candidates = 0;
  for (int d : subset) {
    const auto di = static_cast<std::size_t>(d);
    const Scene& scene = store_.demos[di].scene;
    const RoadModel& road = store_.road(di);
    for (int rep = 0; rep < 3; ++rep) {
      t0 = TrainingClock::now();
      auto mask = dense_oracle->DrivableArea(scene, road);
      if (!mask.ok()) return mask.status();
      area_ms.push_back(1e3 * SecondsSince(t0));
    }
    auto cands = planner.Candidates(scene, road);
    if (!cands.ok()) continue;
    std::vector<Trajectory> trajectories;
    for (const Candidate& c : *cands) trajectories.push_back(c.trajectory);
    candidates = trajectories.size();
    for (int rep = 0; rep < 3; ++rep) {
      t0 = TrainingClock::now();
      auto verdicts = dense_oracle->Check(scene, road, trajectories, CheckOptions{false});
      if (!verdicts.ok()) return verdicts.status();
      check_ms.push_back(1e3 * SecondsSince(t0));
    }
  }
  ck_.reports["dense_drivable_area_ms_median"] = Quantile(area_ms, 0.5);
  ck_.reports["dense_drivable_area_ms_p99"] = Quantile(area_ms, 0.99);
  ck_.reports["dense_check_ms_median"] = Quantile(check_ms, 0.5);
  ck_.reports["dense_check_ms_p99"] = Quantile(check_ms, 0.99);
  Log(Fmt("[dense] DrivableArea (11 slices incl. encoding and the OOD score): median %.2f ms, p99 %.2f ms over %zu "
          "calls (%zu scenes x 3)",
          Quantile(area_ms, 0.5), Quantile(area_ms, 0.99), area_ms.size(), subset.size()));
  Log(Fmt("[dense] learned_dense Check of the planner's %zu candidates x 11 slices (no early stop, in-process): median "
          "%.2f ms, p99 %.2f ms over %zu calls",
          candidates, Quantile(check_ms, 0.5), Quantile(check_ms, 0.99), check_ms.size()));
  return Status::Ok();
}

Result<TrainSummary> Pipeline::Run() {
  model::ConfigureTorchThreads(cfg_.torch_threads);
  Log(Fmt("[data] loading %zu files", opt_.data_paths.size()));
  CURB_ASSIGN_OR_RETURN(store_, LoadDemoStore(opt_.data_paths, MakeDemonstrationConfig(cfg_), cfg_.grid));
  auto split = SplitWindows(store_.WindowNames(), cfg_.data.validation_fraction, static_cast<std::uint64_t>(cfg_.seed));
  train_windows_ = split.first;
  val_windows_ = split.second;
  train_demos_ = store_.DemosOfWindows(train_windows_);
  val_demos_ = store_.DemosOfWindows(val_windows_);
  if (train_demos_.empty() || val_demos_.empty()) {
    return InvalidArgumentError("need demonstrations in both training and validation windows (got " +
                                std::to_string(train_demos_.size()) + " and " + std::to_string(val_demos_.size()) +
                                "); give more files or change data.validation_fraction");
  }
  train_experts_ = ExpertPairs(store_, train_demos_);
  val_experts_ = ExpertPairs(store_, val_demos_);
  std::string tw, vw;
  for (const auto& w : train_windows_) tw += " " + w;
  for (const auto& w : val_windows_) vw += " " + w;
  Log(Fmt("[data] %zu demonstrations (frame stride %d, %d without a full expert left out); train windows:%s",
          store_.demos.size(), cfg_.data.frame_stride, store_.dropped, tw.c_str()));
  Log(Fmt("[data] validation windows:%s; %zu train / %zu validation demonstrations", vw.c_str(), train_demos_.size(),
          val_demos_.size()));

  CURB_ASSIGN_OR_RETURN(grid::GridEncoder encoder, grid::GridEncoder::Create(cfg_.grid));
  encoder_ = std::make_unique<grid::GridEncoder>(std::move(encoder));
  model::ModelMetadata md;
  const model::ExpectedInputs expected = model::ExpectedInputsFor(cfg_.grid);
  md.grid = expected.grid;
  md.channels = expected.channels;
  md.normalisation = expected.normalisation;
  md.horizon_s = expected.horizon_s;
  md.slice_dt_s = expected.slice_dt_s;
  md.vae = cfg_.vae.arch;
  md.classifier = cfg_.constraint.classifier;
  md.dense = cfg_.dense.arch;
  md.ood_quantile = cfg_.vae.ood_quantile;
  md.training_config = cfg_.source_text;
  md.source_revision = SourceRevision();
  CURB_ASSIGN_OR_RETURN(auto fp, model::FingerprintFiles(opt_.data_paths));
  md.data_fingerprint = fp.first;
  md.data_files = fp.second;
  torch::manual_seed(SeedFor(cfg_.seed, 0, 0));
  CURB_ASSIGN_OR_RETURN(model_, model::CreateModel(md));

  ck_.config_hash = CheckpointConfigHash(cfg_.source_text);
  ck_.data_fingerprint = md.data_fingerprint;
  CURB_ASSIGN_OR_RETURN(const bool resumed, LoadCheckpoint());
  if (resumed) Log(Fmt("[checkpoint] resuming from %s: phase %d, step %d", CheckpointDir().c_str(), ck_.phase, ck_.step));

  if (ck_.phase == kPhaseVae) {
    CURB_RETURN_IF_ERROR(TrainVae());
    CURB_RETURN_IF_ERROR(CalibrateDensity());
    ck_.phase = kPhaseConstraint;
    ck_.step = 0;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(nullptr));
  }
  model_->metadata.ood_threshold = ck_.ood_threshold;
  if (ck_.reports.count("g_free_logit_threshold")) model_->metadata.free_logit_threshold = ck_.reports["g_free_logit_threshold"];
  if (ck_.reports.count("dense_free_logit_threshold")) {
    model_->metadata.dense_free_logit_threshold = ck_.reports["dense_free_logit_threshold"];
  }
  model_->metadata.fallback_free_logit_threshold = ck_.reports.count("g_fallback_free_logit_threshold")
                                                       ? ck_.reports["g_fallback_free_logit_threshold"]
                                                       : model_->metadata.free_logit_threshold;
  model_->metadata.dense_fallback_free_logit_threshold = ck_.reports.count("dense_fallback_free_logit_threshold")
                                                             ? ck_.reports["dense_fallback_free_logit_threshold"]
                                                             : model_->metadata.dense_free_logit_threshold;
  if (ck_.phase == kPhaseConstraint) {
    CURB_RETURN_IF_ERROR(RunAlgorithm1());
    CURB_RETURN_IF_ERROR(CalibrateThresholds(model::LearnedVariant::kG));
    CURB_RETURN_IF_ERROR(CalibrateOnPlanner(model::LearnedVariant::kG));
    ck_.phase = kPhaseDense;
    ck_.step = 0;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(nullptr));
  }
  if (ck_.phase == kPhaseDense) {
    CURB_RETURN_IF_ERROR(TrainDense());
    CURB_RETURN_IF_ERROR(CalibrateThresholds(model::LearnedVariant::kDense));
    CURB_RETURN_IF_ERROR(CalibrateOnPlanner(model::LearnedVariant::kDense));
    CURB_RETURN_IF_ERROR(MeasureDense());
    ck_.phase = kPhaseDone;
    ck_.step = 0;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(nullptr));
  }
  TrainSummary summary;
  summary.train_windows = train_windows_;
  summary.validation_windows = val_windows_;
  summary.train_demos = static_cast<int>(train_demos_.size());
  summary.validation_demos = static_cast<int>(val_demos_.size());
  summary.ood_threshold = ck_.ood_threshold;
  summary.wall_s = SecondsSince(start_);
  ck_.reports["train_wall_s_this_run"] = summary.wall_s;
  ck_.reports["train_demos"] = summary.train_demos;
  ck_.reports["validation_demos"] = summary.validation_demos;
  summary.reports = ck_.reports;
  model_->metadata.reports = ck_.reports;
  CURB_RETURN_IF_ERROR(model::SaveModelDirectory(opt_.out_dir, *model_));
  Log(Fmt("[done] model written to %s in %s (this run)", opt_.out_dir.c_str(), Hms(summary.wall_s).c_str()));
  CURB_RETURN_IF_ERROR(WriteFileAtomically((fs::path(opt_.out_dir) / "training_log.txt").string(),
                                           "# train windows:" + tw + "\n# validation windows:" + vw + "\n" + log_lines_));
  std::error_code ec;
  fs::remove_all(CheckpointDir(), ec);
  return summary;
}

}  // namespace

std::string SourceRevision() {
  FILE* p = popen("git rev-parse HEAD 2>/dev/null", "r");
  if (!p) return "unknown (cannot run git)";
  char buf[128] = {0};
  std::string rev;
  if (std::fgets(buf, sizeof(buf), p)) rev = buf;
  pclose(p);
  while (!rev.empty() && (rev.back() == '\n' || rev.back() == '\r')) rev.pop_back();
  if (rev.size() != 40) return "unknown (not a git work tree)";
  FILE* s = popen("git status --porcelain --untracked-files=no 2>/dev/null", "r");
  if (s) {
    if (std::fgets(buf, sizeof(buf), s)) rev += "-dirty";
    pclose(s);
  }
  return rev;
}

Result<TrainSummary> RunTraining(const TrainConfig& config, const TrainOptions& options) {
  if (options.data_paths.empty()) return InvalidArgumentError("no data files given");
  if (options.out_dir.empty()) return InvalidArgumentError("no output directory given");
  Pipeline pipeline(config, options);
  try {
    return pipeline.Run();
  } catch (const c10::Error& e) {
    return InternalError(std::string("training: torch error: ") + e.what_without_backtrace());
  }
}

}  // namespace curb::learning
