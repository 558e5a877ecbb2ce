// The typed configuration of `curb train` (config/train.yaml): data selection, the density
// model, Algorithm 1 for the constraint function g, and the dense drivable-area model.
#pragma once

#include <string>

#include "curb/core/config_reader.hpp"
#include "curb/core/status.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/grid/grid_encoder.hpp"
#include "curb/learning/beta_schedule.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/model/learned_variant.hpp"
#include "curb/model/network_config.hpp"
#include "curb/planner/frenet_planner.hpp"

namespace curb::learning {

/// Which demonstrations are used and how windows are split.
struct DataConfig {
  int frame_stride = 5;              ///< Every n-th frame starts a demonstration (10 Hz data).
  double validation_fraction = 0.2;  ///< Share of the training windows used for validation.
  double neighbour_radius_m = 60.0;  ///< Others farther from the ego are left out of a scene.
};

/// The density model p: a VAE trained with a cyclical beta schedule.
struct VaeTrainConfig {
  model::VaeArchitecture arch;
  int epochs = 6;
  int batch_size = 64;
  double learning_rate = 1e-3;
  int beta_cycles = 3;               ///< Cycles of the schedule over all training steps.
  double beta_ramp_proportion = 0.5; ///< R: share of each cycle with a rising beta.
  double beta_max = 1.0;
  /// The KL term is the sum over latent dimensions divided by this (the reconstruction term
  /// is a per-element mean), so that beta_max = 1 weighs them like a per-element ELBO.
  double kl_normaliser = 28672.0;
  double ood_quantile = 0.99;        ///< p_th = this quantile of the validation experts' scores.
};

/// The "too close" samples of Figure 2: the nearest other is moved in front of the ego.
struct Figure2Config {
  double gap_m = 1.0;                ///< Bumper-to-bumper gap to the ego's front, m.
  double reference_quantile = 0.95;  ///< Separation = share of too-close scores above this quantile of experts.
  int max_samples = 2000;            ///< Validation pairs scored (seeded subset).
};

/// Algorithm 1: the constraint function g.
struct ConstraintTrainConfig {
  model::ClassifierArchitecture classifier;
  int max_iterations = 8;
  int min_iterations = 3;
  /// Training demonstrations planned per iteration (a seeded random subset; 0 = all).
  int demos_per_iteration = 300;
  int steps_per_iteration = 150;     ///< Gradient steps on g after each labelling pass.
  int batch_size = 64;               ///< Pairs per step: half expert (free), half constrained.
  double learning_rate = 5e-4;
  double reconstruction_weight = 1.0;  ///< Weight of the RMSE term (expert pairs only).
  double kl_weight = 1.0;              ///< Weight of the normalised KL term (expert pairs only).
  /// Convergence: stop after min_iterations once the planner's no-solution, collision and
  /// off-road rates (percent) each changed by less than this from the previous iteration and
  /// fewer than label_tolerance new constrained labels per planned demonstration were found.
  double rate_tolerance_pct = 0.5;
  double label_tolerance = 0.2;
  /// Beyond the paper: add physically obvious constrained pairs (the ego placed onto another
  /// vehicle or beyond a road edge), this many per training demonstration (0 = off).
  int obvious_per_demo = 2;
  /// Beyond the paper: constrained pairs at the boundary of a collision (the ego's footprint
  /// overlapping a logged other's by contact_min_overlap_m..contact_max_overlap_m, see
  /// ContactConstrainedPairs), this many per training demonstration (0 = off).
  int obvious_contact_per_demo = 0;
  double contact_min_overlap_m = 0.25;
  double contact_max_overlap_m = 1.5;
  /// Beyond the paper: planner pairs that collide with a logged vehicle or leave the road
  /// (EvaluateOutcome at that slice) are labelled constrained whatever their density.
  bool label_metric_violations = true;
  /// Beyond the paper: planner pairs of ordinary density (p >= p_th) from planned
  /// trajectories that neither collide nor leave the road are labelled free, and this share
  /// of every batch's free half is drawn from them (the rest from the experts). Without them
  /// g only ever sees planner pairs labelled constrained and learns "unlike the expert" rather
  /// than "low density". 0 = off (the paper).
  double planner_free_share = 0.0;
  /// Beyond the paper: a planner pair is constrained when its density score exceeds
  /// max(p_th, (1 + margin) * the score of the expert's own pair at the same slice of the
  /// same demonstration): in a scene that is rare as a whole (a stop-and-go queue, a ramp)
  /// the expert's pair is already above p_th, and only actions less likely than the expert's
  /// count as constrained. Ordinary scenes keep the paper's rule. 0 = off (the paper).
  double expert_relative_margin = 0.0;
  /// Beyond the paper, with expert_relative_margin > 0: the planner pairs that only the margin
  /// kept from the constrained label (density score above p_th, not above the margin) are
  /// constrained for the dense model (PairSource::kPlannerRareScene), so that the dense model
  /// learns the paper's labels while g learns the relative ones. false = both learn the
  /// relative labels.
  bool dense_learns_rare_scene_pairs = false;
  /// Beyond the paper: when g leaves the planner no solution, this many of the cheapest
  /// candidates that neither collide nor leave the road are labelled like a solution's pairs
  /// (low density: constrained; ordinary density: free when planner_free_share > 0), so that
  /// g's false constraints get feedback. 0 = off (the paper: a no-solution adds no labels).
  int no_solution_fallback_candidates = 0;
  /// Beyond the paper: after training, the free-logit thresholds of g and of the dense model
  /// are set from the planner itself: on this many validation demonstrations (seeded subset;
  /// 0 = off: keep the pair-level thresholds) the planner's collision, off-road and
  /// no-solution rates are measured for every threshold from planner_calibration_min_logit to
  /// planner_calibration_max_logit in steps of planner_calibration_step
  /// (CalibrateFreeLogitThreshold), and BestThreshold keeps the one with the smallest
  /// off-road + no-solution rate among those with at most planner_calibration_max_collision_pct
  /// collisions (safety first; when no threshold meets it, the fewest collisions of the sweep).
  /// Keys planner_calibration_demos (max_demos), _consistent_only, _max_collision_pct,
  /// _min_logit, _max_logit, _step. With planner_calibration_fallback (default false) the
  /// fallback thresholds of the relaxed constraint follow (CalibrateFallbackThreshold: the
  /// consistent validation demonstrations, at most
  /// planner_calibration_fallback_max_added_collision_pct more collisions than the strict
  /// threshold alone); without, they equal the strict ones.
  CalibrationConfig planner_calibration;
  /// Beyond the paper: after training, the free-logit threshold is lowered (never raised
  /// above 0) to this quantile of the validation experts' logits, so that at least
  /// 1 - quantile of the experts' pairs are free (0 = keep the threshold at 0).
  double expert_free_quantile = 0.0;
};

/// The dense drivable-area model (beyond the paper): the architecture (with its velocity
/// bins) and the training of the class-balanced BCE on the interpolated logit at each
/// labelled pair's cell and velocity.
struct DenseTrainConfig {
  model::DenseArchitecture arch;
  int epochs = 4;
  int batch_size = 64;
  double learning_rate = 1e-3;
  /// As ConstraintTrainConfig::expert_free_quantile, for the dense model's threshold.
  double expert_free_quantile = 0.0;
};

/// Everything of config/train.yaml.
struct TrainConfig {
  int seed = 7;
  int torch_threads = 1;
  bool checkpoints = true;           ///< Write OUT/checkpoint/ after every epoch/iteration and resume from it.
  DataConfig data;
  grid::GridConfig grid;
  PlannerConfig planner;
  VaeTrainConfig vae;
  Figure2Config figure2;
  ConstraintTrainConfig constraint;
  DenseTrainConfig dense;
  std::string source_text;           ///< The YAML text it was read from.
};

/// The expert_free_quantile of the variant's config section: constraint (g) or dense.
inline double ExpertFreeQuantile(const TrainConfig& config, model::LearnedVariant variant) {
  return variant == model::LearnedVariant::kDense ? config.dense.expert_free_quantile
                                                  : config.constraint.expert_free_quantile;
}

/// Loads a TrainConfig strictly (unknown keys, wrong types and out-of-range values are
/// kInvalidArgument naming the file and key; a missing file is kNotFound).
Result<TrainConfig> LoadTrainConfig(const std::string& path);
/// Same from text; `origin` names it in messages.
Result<TrainConfig> ParseTrainConfig(const std::string& yaml_text, const std::string& origin);

/// The DemonstrationConfig the data section implies (horizon and step from the grid config).
DemonstrationConfig MakeDemonstrationConfig(const TrainConfig& config);

}  // namespace curb::learning
