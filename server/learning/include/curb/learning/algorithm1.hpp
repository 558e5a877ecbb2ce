// Algorithm 1 of the paper ("Constraints inference algorithm", how_to_not_drive.tex): the
// constraint function g, initialised from the density model p, learned by repeating
//   1. RollOutPlanner: plan a seeded subset of the training demonstrations with the current g
//      (FrenetPlanner with the learned oracle in process; the first iteration plans with no
//      constraint at all),
//   2. LabelPairs: the experts' pairs are free; the planner's pairs of low density (p < p_th:
//      VAE score above the OOD threshold) are constrained,
//   3. UpdateG: gradient steps of g on batches of half free and half constrained pairs (Eq. 2),
//   4. TestConvergence: the planner's rates moved less than constraint.rate_tolerance_pct and
//      fewer than constraint.label_tolerance new labels per demonstration were found,
// until converged or constraint.max_iterations (ConstraintTrainConfig). The options beyond the
// paper of ConstraintTrainConfig add labels at InitialiseG (obvious and contact pairs) and at
// LabelPairs (metric violations, ordinary-density planner pairs as free, rare-scene pairs for
// the dense model, fallback candidates of demonstrations without a solution).
//
// Includes torch (via curb/learning/checkpoint.hpp): for the training code only.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/grid/grid_encoder.hpp"
#include "curb/learning/checkpoint.hpp"
#include "curb/learning/demo_store.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/planner/unconstrained_oracle.hpp"

namespace curb::learning {

/// Algorithm 1 over the training demonstrations of a `curb train` run: learns model->constraint
/// (g) in place, adds its labels to `labels` and keeps its progress in `progress` (the run's
/// checkpoint state), so that a run resumed at progress.step repeats the uninterrupted one.
class ConstraintLearner {
 public:
  /// What Algorithm 1 asks of the training run around it.
  struct Hooks {
    std::function<void(const std::string&)> log;  ///< One progress line.
    /// Restores the optimizer's state when the run resumes inside Algorithm 1
    /// (LoadCheckpointOptimizer); called once, before the first iteration.
    std::function<Status(torch::optim::Optimizer&)> resume_optimizer;
    /// Writes a checkpoint of the model, the labels, `progress` and the optimizer; called at the
    /// end of every iteration. An error ends Run with it.
    std::function<Status(torch::optim::Optimizer&)> save_checkpoint;
  };

  /// The references must outlive the learner. `train_experts` are the expert pairs (free) of
  /// `train_demos`; `model` holds p (density, trained) and g (constraint).
  ConstraintLearner(const TrainConfig& config, const DemoStore& store, const grid::GridEncoder& encoder,
                    std::span<const int> train_demos, std::span<const LabelledPair> train_experts,
                    std::shared_ptr<model::LearnedModel> model, TrainingLabels& labels,
                    TrainingCheckpoint& progress, Hooks hooks);

  /// Runs the iterations progress.step .. constraint.max_iterations - 1, stopping early when
  /// converged (progress.step is then max_iterations). Sets model->metadata.ood_threshold to
  /// progress.ood_threshold first; at progress.step 0, InitialiseG. After every iteration
  /// progress holds step, last_rates and the alg1_* reports, and Hooks::save_checkpoint runs.
  /// Errors of the planner setup, encoding, scoring and the hooks are returned.
  Status Run();

 private:
  /// The planner's pairs of one iteration, with what the metrics say of each.
  struct Rollout {
    MetricsAccumulator metrics;       ///< Of the chosen plans (no solution counted).
    std::vector<LabelledPair> planned;  ///< Constrained until LabelPairs says otherwise.
    std::vector<char> violating;      ///< The pair collides or leaves the road at its slice.
    std::vector<char> clean;          ///< The pair's whole trajectory neither collides nor leaves the road.
    int fallback_pairs = 0;           ///< Pairs of fallback candidates of no-solution demonstrations.
    int planner_errors = 0;
    std::string first_error;
  };

  /// Sums over the steps of one UpdateG.
  struct GUpdate {
    double classification = 0.0;
    double reconstruction = 0.0;
    double kl = 0.0;
    double expert_free_rate = 0.0;
    double constrained_caught_rate = 0.0;
  };

  /// "Initialize the constraint model g": g from the density model, and (beyond the paper)
  /// the obvious and contact constrained pairs of constraint.obvious_per_demo and
  /// obvious_contact_per_demo when no labels exist yet.
  void InitialiseG();

  /// The optimizer of g (resumed through the hooks), the planner, the learned oracle, the loss
  /// weights and ScoreExperts.
  Status Prepare();

  /// Beyond the paper (constraint.expert_relative_margin > 0): the experts' own density scores
  /// per (demonstration, slice), the floor of LabelPairs' threshold there.
  Status ScoreExperts();

  /// Plans a seeded subset (constraint.demos_per_iteration, drawn with `rng`) of the training
  /// demonstrations with the current g (no constraint in iteration 0) and collects the pairs
  /// of every slice after t = 0 of each chosen plan.
  Result<Rollout> RollOutPlanner(int iteration, std::chrono::steady_clock::time_point iteration_start,
                                 std::mt19937_64& rng);

  /// Plans demonstration `demo` (an index into the store) into `rollout`; false when the planner failed or found no
  /// solution (then, with constraint.no_solution_fallback_candidates, the cheapest
  /// violation-free candidates' pairs are collected instead).
  bool PlanDemonstration(int iteration, int demo, ConstraintOracle& oracle, Rollout& rollout);

  /// Labels the rollout's pairs: density score above the threshold (p < p_th) -> constrained;
  /// beyond the paper, in this order: a metric violation -> constrained, a rare scene -> the
  /// dense model's constrained pairs, a clean pair -> free. The experts' pairs stay free.
  /// Returns the number of new constrained labels of g (low density and metric violations).
  Result<int> LabelPairs(int iteration, Rollout& rollout);

  /// constraint.steps_per_iteration gradient steps of g, each on a batch of experts (and
  /// planner free pairs) and constrained pairs drawn with `rng`.
  Result<GUpdate> UpdateG(std::mt19937_64& rng);

  /// Whether the run has converged after `iteration` (from constraint.min_iterations on):
  /// the largest change of the no-solution, collision and off-road % against the previous
  /// iteration below rate_tolerance_pct and `added` labels per demonstration below
  /// label_tolerance.
  bool TestConvergence(int iteration, const EvalSummary& summary, int added);

  /// The summary line of an iteration.
  void LogIteration(int iteration, int first_iteration, std::chrono::steady_clock::time_point phase_start,
                    std::chrono::steady_clock::time_point iteration_start, double plan_s,
                    const EvalSummary& summary, int added, const GUpdate& update);
  /// progress: step, last_rates and the alg1_* reports after `iteration`.
  void RecordIteration(int iteration, const EvalSummary& summary, bool converged);
  void Log(const std::string& line) { hooks_.log(line); }

  const TrainConfig& config_;
  const DemoStore& store_;
  const grid::GridEncoder& encoder_;
  std::span<const int> train_demos_;
  std::span<const LabelledPair> train_experts_;
  std::shared_ptr<model::LearnedModel> model_;
  TrainingLabels& labels_;
  TrainingCheckpoint& progress_;
  Hooks hooks_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  std::optional<FrenetPlanner> planner_;
  std::unique_ptr<ConstraintOracle> learned_;
  UnconstrainedOracle unconstrained_;
  ConstraintLossWeights weights_;
  std::map<std::pair<int, int>, double> expert_score_;
  std::vector<float> buffer_;
};

}  // namespace curb::learning
