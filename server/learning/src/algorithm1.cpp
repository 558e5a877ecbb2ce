#include "curb/learning/algorithm1.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "curb/model/learned_oracle.hpp"
#include "training_common.hpp"

namespace curb::learning {

ConstraintLearner::ConstraintLearner(const TrainConfig& config, const DemoStore& store,
                                     const grid::GridEncoder& encoder, std::span<const int> train_demos,
                                     std::span<const LabelledPair> train_experts,
                                     std::shared_ptr<model::LearnedModel> model, TrainingLabels& labels,
                                     TrainingCheckpoint& progress, Hooks hooks)
    : config_(config),
      store_(store),
      encoder_(encoder),
      train_demos_(train_demos),
      train_experts_(train_experts),
      model_(std::move(model)),
      labels_(labels),
      progress_(progress),
      hooks_(std::move(hooks)) {}

Status ConstraintLearner::Run() {
  const ConstraintTrainConfig& gc = config_.constraint;
  model_->metadata.ood_threshold = progress_.ood_threshold;
  if (progress_.step == 0) InitialiseG();
  CURB_RETURN_IF_ERROR(Prepare());
  std::mt19937_64 rng;
  const auto phase_start = TrainingClock::now();
  const int first_iteration = progress_.step;
  for (int it = progress_.step; it < gc.max_iterations; ++it) {
    SeedAll(config_.seed, kPhaseConstraint, it, rng);
    const auto it_start = TrainingClock::now();
    CURB_ASSIGN_OR_RETURN(Rollout rollout, RollOutPlanner(it, it_start, rng));
    CURB_ASSIGN_OR_RETURN(const int added, LabelPairs(it, rollout));
    const EvalSummary summary = rollout.metrics.Summary();
    const double plan_s = SecondsSince(it_start);
    CURB_ASSIGN_OR_RETURN(const GUpdate update, UpdateG(rng));
    LogIteration(it, first_iteration, phase_start, it_start, plan_s, summary, added, update);
    const bool converged = TestConvergence(it, summary, added);
    RecordIteration(it, summary, converged);
    CURB_RETURN_IF_ERROR(hooks_.save_checkpoint(*optimizer_));
    if (converged) break;
  }
  return Status::Ok();
}

void ConstraintLearner::InitialiseG() {
  const ConstraintTrainConfig& gc = config_.constraint;
  model_->constraint->InitialiseFrom(model_->density);
  const bool fresh = labels_.constrained.empty();
  if (gc.obvious_per_demo > 0 && fresh) {
    std::mt19937_64 rng(SeedFor(config_.seed, kPhaseConstraint, 999));
    labels_.constrained = ObviousConstrainedPairs(store_, train_demos_, gc.obvious_per_demo, rng);
    Log(Fmt("[alg1] beyond the paper: %zu obvious constrained pairs (ego on another vehicle / off the road)",
            labels_.constrained.size()));
  }
  if (gc.obvious_contact_per_demo > 0 && fresh) {
    std::mt19937_64 rng(SeedFor(config_.seed, kPhaseConstraint, 998));
    const std::vector<LabelledPair> contact =
        ContactConstrainedPairs(store_, train_demos_, gc.obvious_contact_per_demo, gc.contact_min_overlap_m,
                                gc.contact_max_overlap_m, rng);
    labels_.constrained.insert(labels_.constrained.end(), contact.begin(), contact.end());
    Log(Fmt("[alg1] beyond the paper: %zu contact constrained pairs (ego touching another vehicle, "
            "overlap %.2f-%.2f m)",
            contact.size(), gc.contact_min_overlap_m, gc.contact_max_overlap_m));
  }
}

Status ConstraintLearner::Prepare() {
  const ConstraintTrainConfig& gc = config_.constraint;
  optimizer_ = std::make_unique<torch::optim::Adam>(model_->constraint->parameters(),
                                                    torch::optim::AdamOptions(gc.learning_rate));
  CURB_RETURN_IF_ERROR(hooks_.resume_optimizer(*optimizer_));
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(config_.planner));
  planner_.emplace(std::move(planner));
  CURB_ASSIGN_OR_RETURN(learned_, model::MakeLearnedOracle(model_, "learned", config_.grid));
  weights_ = ConstraintLossWeights{gc.reconstruction_weight, gc.kl_weight, config_.vae.kl_normaliser,
                                   model_->metadata.free_logit_threshold};
  return ScoreExperts();
}

Status ConstraintLearner::ScoreExperts() {
  const ConstraintTrainConfig& gc = config_.constraint;
  if (!(gc.expert_relative_margin > 0.0)) return Status::Ok();
  CURB_ASSIGN_OR_RETURN(std::vector<double> s, ScorePairs(model_->density, store_, encoder_, train_experts_, 128));
  int rare = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    expert_score_[{train_experts_[i].demo, train_experts_[i].slice}] = s[i];
    rare += s[i] > progress_.ood_threshold ? 1 : 0;
  }
  Log(Fmt("[alg1] beyond the paper: %d of %zu training expert pairs score above p_th; planner pairs there are "
          "constrained only above (1 + %.2f) x the expert's score",
          rare, s.size(), gc.expert_relative_margin));
  return Status::Ok();
}

Result<ConstraintLearner::Rollout> ConstraintLearner::RollOutPlanner(
    int iteration, std::chrono::steady_clock::time_point iteration_start, std::mt19937_64& rng) {
  const ConstraintTrainConfig& gc = config_.constraint;
  std::vector<int> subset(train_demos_.begin(), train_demos_.end());
  std::shuffle(subset.begin(), subset.end(), rng);
  if (gc.demos_per_iteration > 0 && subset.size() > static_cast<std::size_t>(gc.demos_per_iteration)) {
    subset.resize(static_cast<std::size_t>(gc.demos_per_iteration));
  }
  // The first iteration plans with the empty constraint set (g allows everything).
  ConstraintOracle& oracle = iteration == 0 ? static_cast<ConstraintOracle&>(unconstrained_) : *learned_;
  Rollout rollout;
  for (std::size_t j = 0; j < subset.size(); ++j) {
    if (!PlanDemonstration(iteration, subset[j], oracle, rollout)) continue;
    if ((j + 1) % std::max<std::size_t>(1, subset.size() / 4) == 0 && j + 1 < subset.size()) {
      Log(Fmt("[alg1] iteration %d: planned %zu/%zu demonstrations (%.1f/s)", iteration + 1, j + 1, subset.size(),
              (j + 1) / SecondsSince(iteration_start)));
    }
  }
  if (rollout.planner_errors > 0) {
    Log(Fmt("[alg1] iteration %d: the planner failed on %d demonstrations (first: %s)", iteration + 1,
            rollout.planner_errors, rollout.first_error.c_str()));
  }
  return rollout;
}

bool ConstraintLearner::PlanDemonstration(int iteration, int demo_index, ConstraintOracle& oracle,
                                          Rollout& rollout) {
  const ConstraintTrainConfig& gc = config_.constraint;
  const auto d = static_cast<std::size_t>(demo_index);
  const Demonstration& demo = store_.demos[d];
  // The pair of a planned candidate at slice k: constrained until labelled otherwise.
  const auto planner_pair = [&](std::size_t k, const Candidate& candidate) {
    LabelledPair p;
    p.demo = demo_index;
    p.slice = static_cast<int>(k);
    p.ego = candidate.ego_at_slices[k];
    p.free = false;
    p.source = PairSource::kPlanner;
    p.iteration = iteration + 1;
    return p;
  };
  auto plan = planner_->Plan(demo.scene, store_.road(d), oracle);
  if (!plan.ok()) {
    if (rollout.planner_errors++ == 0) rollout.first_error = plan.status().ToString();
    return false;
  }
  if (!plan->has_solution) {
    rollout.metrics.AddNoSolution();
    if (gc.no_solution_fallback_candidates > 0) {
      std::vector<std::size_t> order(plan->candidates.size());
      std::iota(order.begin(), order.end(), std::size_t{0});
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return plan->candidates[a].cost < plan->candidates[b].cost;
      });
      int taken = 0;
      for (std::size_t idx : order) {
        if (taken >= gc.no_solution_fallback_candidates) break;
        const Candidate& fc = plan->candidates[idx];
        auto fo = EvaluateOutcome(fc.trajectory, demo.scene, store_.road(d), config_.planner.metrics);
        if (!fo.ok() || fo->collision || fo->off_road) continue;
        ++taken;
        for (std::size_t k = 1; k < fc.ego_at_slices.size(); ++k) {
          rollout.planned.push_back(planner_pair(k, fc));
          rollout.violating.push_back(0);
          rollout.clean.push_back(1);
          ++rollout.fallback_pairs;
        }
      }
    }
    return false;
  }
  const Candidate& c = plan->chosen();
  auto outcome = EvaluateOutcome(c.trajectory, demo.scene, store_.road(d), config_.planner.metrics);
  auto errors = ComputeDisplacementErrors(c.trajectory, demo.expert);
  if (outcome.ok()) {
    rollout.metrics.AddSolved(*outcome, errors.ok() ? std::optional(*errors) : std::nullopt);
  }
  for (std::size_t k = 1; k < c.ego_at_slices.size(); ++k) {
    rollout.planned.push_back(planner_pair(k, c));
    bool bad = false;
    if (gc.label_metric_violations && outcome.ok() && (outcome->collision || outcome->off_road)) {
      const double t = static_cast<double>(k) * config_.grid.slice_dt_s;
      for (const TrajectoryPoint& pt : c.trajectory.points) {
        if (std::abs(pt.t_s - t) > 1e-6) continue;
        Trajectory single;
        single.points.push_back(pt);
        auto o = EvaluateOutcome(single, demo.scene, store_.road(d), config_.planner.metrics);
        bad = o.ok() && (o->collision || o->off_road);
        break;
      }
    }
    rollout.violating.push_back(bad ? 1 : 0);
    rollout.clean.push_back(outcome.ok() && !outcome->collision && !outcome->off_road ? 1 : 0);
  }
  return true;
}

Result<int> ConstraintLearner::LabelPairs(int iteration, Rollout& rollout) {
  const ConstraintTrainConfig& gc = config_.constraint;
  std::vector<LabelledPair>& planned = rollout.planned;
  CURB_ASSIGN_OR_RETURN(std::vector<double> scores, ScorePairs(model_->density, store_, encoder_, planned, 128));
  int added = 0, added_metric = 0, added_free = 0, added_dense_only = 0;
  for (std::size_t i = 0; i < planned.size(); ++i) {
    double threshold = progress_.ood_threshold;
    if (gc.expert_relative_margin > 0.0) {
      const auto e = expert_score_.find({planned[i].demo, planned[i].slice});
      if (e != expert_score_.end()) threshold = std::max(threshold, (1.0 + gc.expert_relative_margin) * e->second);
    }
    if (scores[i] > threshold) {  // p < p_th: low density -> constrained
      labels_.constrained.push_back(planned[i]);
      ++added;
    } else if (rollout.violating[i]) {  // beyond the paper: a collision / off-road pair of ordinary density
      planned[i].source = PairSource::kObvious;
      labels_.constrained.push_back(planned[i]);
      ++added_metric;
    } else if (gc.dense_learns_rare_scene_pairs && scores[i] > progress_.ood_threshold) {
      // beyond the paper: kept from g's constrained label by the margin only
      planned[i].source = PairSource::kPlannerRareScene;
      labels_.dense_only_constrained.push_back(planned[i]);
      ++added_dense_only;
    } else if (gc.planner_free_share > 0.0 && rollout.clean[i]) {  // beyond the paper: ordinary density, no violation
      planned[i].free = true;
      labels_.planner_free.push_back(planned[i]);
      ++added_free;
    }
  }
  if (gc.planner_free_share > 0.0) {
    Log(Fmt("[alg1] iteration %d: %d planner pairs of ordinary density without a violation labelled free (total "
            "%zu, beyond the paper)",
            iteration + 1, added_free, labels_.planner_free.size()));
  }
  if (gc.dense_learns_rare_scene_pairs) {
    Log(Fmt("[alg1] iteration %d: %d rare-scene planner pairs above p_th kept free of g's constrained label by the "
            "margin, constrained for the dense model (total %zu, beyond the paper)",
            iteration + 1, added_dense_only, labels_.dense_only_constrained.size()));
  }
  if (gc.no_solution_fallback_candidates > 0) {
    Log(Fmt("[alg1] iteration %d: %d pairs of violation-free fallback candidates of no-solution demonstrations "
            "labelled by density (beyond the paper)",
            iteration + 1, rollout.fallback_pairs));
  }
  if (gc.label_metric_violations) {
    Log(Fmt("[alg1] iteration %d: %d of the new constrained labels have p < p_th, %d more collide or leave the "
            "road with p >= p_th (beyond the paper)",
            iteration + 1, added, added_metric));
  }
  return added + added_metric;
}

Result<ConstraintLearner::GUpdate> ConstraintLearner::UpdateG(std::mt19937_64& rng) {
  const ConstraintTrainConfig& gc = config_.constraint;
  GUpdate sums;
  const int half = gc.batch_size / 2;
  const int half_planner_free =
      labels_.planner_free.empty() ? 0 : static_cast<int>(std::lround(half * gc.planner_free_share));
  std::uniform_int_distribution<std::size_t> pick_expert(0, train_experts_.size() - 1);
  for (int s = 0; s < gc.steps_per_iteration; ++s) {
    std::vector<LabelledPair> eb, cb, fb;
    for (int i = 0; i < half - half_planner_free; ++i) eb.push_back(train_experts_[pick_expert(rng)]);
    if (half_planner_free > 0) {
      std::uniform_int_distribution<std::size_t> pick(0, labels_.planner_free.size() - 1);
      for (int i = 0; i < half_planner_free; ++i) fb.push_back(labels_.planner_free[pick(rng)]);
    }
    if (!labels_.constrained.empty()) {
      std::uniform_int_distribution<std::size_t> pick(0, labels_.constrained.size() - 1);
      for (int i = 0; i < gc.batch_size - half; ++i) cb.push_back(labels_.constrained[pick(rng)]);
    }
    CURB_ASSIGN_OR_RETURN(torch::Tensor ex, EncodeGrids(store_, encoder_, eb, buffer_));
    torch::Tensor cx;
    if (!cb.empty()) {
      CURB_ASSIGN_OR_RETURN(cx, EncodeGrids(store_, encoder_, cb, buffer_));
    }
    torch::Tensor fx;
    if (!fb.empty()) {
      CURB_ASSIGN_OR_RETURN(fx, EncodeGrids(store_, encoder_, fb, buffer_));
    }
    const ConstraintLosses l = ConstraintStep(model_->constraint, *optimizer_, ex, cx, weights_, fx);
    sums.classification += l.classification;
    sums.reconstruction += l.reconstruction;
    sums.kl += l.kl;
    sums.expert_free_rate += l.expert_free_rate;
    sums.constrained_caught_rate += l.constrained_caught_rate;
  }
  return sums;
}

void ConstraintLearner::LogIteration(int iteration, int first_iteration,
                                     std::chrono::steady_clock::time_point phase_start,
                                     std::chrono::steady_clock::time_point iteration_start, double plan_s,
                                     const EvalSummary& sum, int added, const GUpdate& update) {
  const ConstraintTrainConfig& gc = config_.constraint;
  const double steps = std::max(1, gc.steps_per_iteration);
  const double total_done = iteration + 1 - first_iteration;
  const double eta = SecondsSince(phase_start) / total_done * (gc.max_iterations - iteration - 1);
  Log(Fmt("[alg1] iteration %d/%d: planned %d (%.1f s) | no solution %.2f%% collision %.2f%% off-road %.2f%% ADE "
          "%.2f m | labels +%d constrained (total %zu constrained, %zu expert free) | g: cls %.4f rec %.4f kl %.4f, "
          "expert free %.1f%%, constrained caught %.1f%% | %s, ETA (max iterations) %s",
          iteration + 1, gc.max_iterations, sum.n, plan_s, sum.no_solution_pct, sum.collision_pct, sum.offroad_pct,
          sum.ade_m, added, labels_.constrained.size(), train_experts_.size(), update.classification / steps,
          update.reconstruction / steps, update.kl / steps, 100 * update.expert_free_rate / steps,
          100 * update.constrained_caught_rate / steps, Hms(SecondsSince(iteration_start)).c_str(),
          Hms(eta).c_str()));
}

bool ConstraintLearner::TestConvergence(int iteration, const EvalSummary& sum, int added) {
  const ConstraintTrainConfig& gc = config_.constraint;
  if (iteration + 1 < gc.min_iterations || progress_.last_rates.size() != 3 || sum.n <= 0) return false;
  const std::vector<double> rates = {sum.no_solution_pct, sum.collision_pct, sum.offroad_pct};
  double change = 0;
  for (int i = 0; i < 3; ++i) change = std::max(change, std::abs(rates[i] - progress_.last_rates[i]));
  const double per_demo = static_cast<double>(added) / sum.n;
  const bool converged = change < gc.rate_tolerance_pct && per_demo < gc.label_tolerance;
  Log(Fmt("[alg1] convergence: largest rate change %.2f%% (tolerance %.2f), new labels per demonstration %.3f "
          "(tolerance %.3f)%s",
          change, gc.rate_tolerance_pct, per_demo, gc.label_tolerance, converged ? ": converged" : ""));
  return converged;
}

void ConstraintLearner::RecordIteration(int iteration, const EvalSummary& sum, bool converged) {
  const ConstraintTrainConfig& gc = config_.constraint;
  progress_.last_rates = {sum.no_solution_pct, sum.collision_pct, sum.offroad_pct};
  progress_.reports["alg1_iterations"] = iteration + 1;
  progress_.reports["alg1_last_no_solution_pct"] = sum.no_solution_pct;
  progress_.reports["alg1_last_collision_pct"] = sum.collision_pct;
  progress_.reports["alg1_last_offroad_pct"] = sum.offroad_pct;
  progress_.reports["alg1_constrained_labels"] = static_cast<double>(labels_.constrained.size());
  progress_.reports["alg1_planner_free_labels"] = static_cast<double>(labels_.planner_free.size());
  progress_.reports["alg1_converged"] = converged ? 1.0 : 0.0;
  progress_.step = iteration + 1;
  if (converged) progress_.step = gc.max_iterations;
}

}  // namespace curb::learning
