#include "curb/learning/train_config.hpp"

#include <cmath>

#include "curb/core/load_config.hpp"

namespace curb::learning {
namespace {

void ReadAll(ConfigReader& r, TrainConfig& c) {
  r.Get("seed", c.seed, 0, 1 << 30);
  r.Get("torch_threads", c.torch_threads, 1, 64);
  r.Get("checkpoints", c.checkpoints);
  r.Section("data", [&](ConfigReader& d) {
    d.Get("frame_stride", c.data.frame_stride, 1, 1000);
    d.Get("validation_fraction", c.data.validation_fraction, 0.0, 0.9);
    d.Get("neighbour_radius_m", c.data.neighbour_radius_m, 1.0, 1000.0);
  });
  r.Section("grid", [&](ConfigReader& g) { grid::ReadGridConfig(g, c.grid); });
  r.Section("planner", [&](ConfigReader& p) { ReadPlannerConfig(p, c.planner); });
  r.Section("vae", [&](ConfigReader& v) {
    v.Section("arch", [&](ConfigReader& a) { model::ReadVaeArchitecture(a, c.vae.arch); });
    v.Get("epochs", c.vae.epochs, 0, 10000);
    v.Get("batch_size", c.vae.batch_size, 1, 4096);
    v.Get("learning_rate", c.vae.learning_rate, 1e-7, 1.0);
    v.Get("beta_cycles", c.vae.beta_cycles, 1, 1000);
    v.Get("beta_ramp_proportion", c.vae.beta_ramp_proportion, 1e-6, 1.0);
    v.Get("beta_max", c.vae.beta_max, 0.0, 1000.0);
    v.Get("kl_normaliser", c.vae.kl_normaliser, 1e-6, 1e9);
    v.Get("ood_quantile", c.vae.ood_quantile, 0.5, 1.0);
  });
  r.Section("figure2", [&](ConfigReader& f) {
    f.Get("gap_m", c.figure2.gap_m, -5.0, 20.0);
    f.Get("reference_quantile", c.figure2.reference_quantile, 0.5, 1.0);
    f.Get("max_samples", c.figure2.max_samples, 1, 1000000);
  });
  r.Section("constraint", [&](ConfigReader& g) {
    g.Section("classifier", [&](ConfigReader& a) { model::ReadClassifierArchitecture(a, c.constraint.classifier); });
    g.Get("max_iterations", c.constraint.max_iterations, 0, 1000);
    g.Get("min_iterations", c.constraint.min_iterations, 0, 1000);
    g.Get("demos_per_iteration", c.constraint.demos_per_iteration, 0, 10000000);
    g.Get("steps_per_iteration", c.constraint.steps_per_iteration, 0, 1000000);
    g.Get("batch_size", c.constraint.batch_size, 2, 4096);
    g.Get("learning_rate", c.constraint.learning_rate, 1e-7, 1.0);
    g.Get("reconstruction_weight", c.constraint.reconstruction_weight, 0.0, 1000.0);
    g.Get("kl_weight", c.constraint.kl_weight, 0.0, 1000.0);
    g.Get("rate_tolerance_pct", c.constraint.rate_tolerance_pct, 0.0, 100.0);
    g.Get("label_tolerance", c.constraint.label_tolerance, 0.0, 1000.0);
    g.Get("obvious_per_demo", c.constraint.obvious_per_demo, 0, 100);
    g.Get("obvious_contact_per_demo", c.constraint.obvious_contact_per_demo, 0, 100);
    g.Get("contact_min_overlap_m", c.constraint.contact_min_overlap_m, 0.0, 10.0);
    g.Get("contact_max_overlap_m", c.constraint.contact_max_overlap_m, 0.0, 10.0);
    g.Get("label_metric_violations", c.constraint.label_metric_violations);
    g.Get("planner_free_share", c.constraint.planner_free_share, 0.0, 0.9);
    g.Get("expert_relative_margin", c.constraint.expert_relative_margin, 0.0, 10.0);
    g.Get("dense_learns_rare_scene_pairs", c.constraint.dense_learns_rare_scene_pairs);
    g.Get("no_solution_fallback_candidates", c.constraint.no_solution_fallback_candidates, 0, 91);
    CalibrationConfig& cal = c.constraint.planner_calibration;
    g.Get("planner_calibration_demos", cal.max_demos, 0, 1000000);
    g.Get("planner_calibration_consistent_only", cal.consistent_only);
    g.Get("planner_calibration_min_logit", cal.min_logit, -50.0, 50.0);
    g.Get("planner_calibration_max_logit", cal.max_logit, -50.0, 50.0);
    g.Get("planner_calibration_step", cal.step, 0.01, 10.0);
    g.Get("planner_calibration_max_collision_pct", cal.max_collision_pct, 0.0, 100.0);
    g.Get("planner_calibration_fallback", cal.fallback);
    g.Get("planner_calibration_fallback_max_added_collision_pct", cal.fallback_max_added_collision_pct, 0.0, 100.0);
    g.Get("expert_free_quantile", c.constraint.expert_free_quantile, 0.0, 0.5);
  });
  r.Section("dense", [&](ConfigReader& d) {
    d.Section("arch", [&](ConfigReader& a) { model::ReadDenseArchitecture(a, c.dense.arch); });
    d.Get("epochs", c.dense.epochs, 0, 10000);
    d.Get("batch_size", c.dense.batch_size, 1, 4096);
    d.Get("learning_rate", c.dense.learning_rate, 1e-7, 1.0);
    d.Get("expert_free_quantile", c.dense.expert_free_quantile, 0.0, 0.5);
  });
  if (c.constraint.min_iterations > c.constraint.max_iterations) {
    r.Fail("constraint", "min_iterations must not exceed max_iterations");
  }
  if (c.constraint.contact_min_overlap_m > c.constraint.contact_max_overlap_m) {
    r.Fail("constraint", "contact_min_overlap_m must not exceed contact_max_overlap_m");
  }
  if (c.constraint.planner_calibration.min_logit > c.constraint.planner_calibration.max_logit) {
    r.Fail("constraint", "planner_calibration_min_logit must not exceed planner_calibration_max_logit");
  }
}

// The cross-section checks of a config read strictly; `origin` names it in messages.
Result<TrainConfig> Checked(TrainConfig c, const std::string& origin) {
  CURB_RETURN_IF_ERROR(c.grid.Validate().WithContext(origin + ": grid"));
  CURB_RETURN_IF_ERROR(model::ValidateVaeArchitecture(c.vae.arch).WithContext(origin));
  CURB_RETURN_IF_ERROR(model::ValidateClassifierArchitecture(c.constraint.classifier).WithContext(origin));
  CURB_RETURN_IF_ERROR(model::ValidateDenseArchitecture(c.dense.arch).WithContext(origin));
  if (c.vae.arch.in_channels != grid::kNumChannels || c.vae.arch.rows != c.grid.spec.rows ||
      c.vae.arch.cols != c.grid.spec.cols) {
    return InvalidArgumentError(origin + ": vae.arch: in_channels/rows/cols must match the grid (" +
                                std::to_string(grid::kNumChannels) + " x " + std::to_string(c.grid.spec.rows) + " x " +
                                std::to_string(c.grid.spec.cols) + ")");
  }
  if (c.dense.arch.in_channels != grid::kNumStateChannels || c.dense.arch.rows != c.grid.spec.rows ||
      c.dense.arch.cols != c.grid.spec.cols) {
    return InvalidArgumentError(origin + ": dense.arch: in_channels must be " +
                                std::to_string(grid::kNumStateChannels) +
                                " (the state channels) and rows/cols match the grid");
  }
  if (c.dense.arch.bilinear_position) {
    return InvalidArgumentError(origin + ": dense.arch.bilinear_position: the dense model is trained at cells "
                                "(bilinear_position is the distilled student's, config/distill.yaml)");
  }
  const double horizon = (c.grid.num_slices - 1) * c.grid.slice_dt_s;
  if (std::abs(horizon - c.planner.horizon_s) > 1e-9 || std::abs(c.grid.slice_dt_s - c.planner.slice_dt_s) > 1e-9) {
    return InvalidArgumentError(origin + ": planner.horizon_s/slice_dt_s must match the grid's slices");
  }
  CURB_RETURN_IF_ERROR_CTX(FrenetPlanner::Create(c.planner).status(), origin + ": planner");
  return c;
}

}  // namespace

Result<TrainConfig> ParseTrainConfig(const std::string& yaml_text, const std::string& origin) {
  TrainConfig initial;
  initial.source_text = yaml_text;
  CURB_ASSIGN_OR_RETURN(TrainConfig c, ParseConfig(yaml_text, origin, &ReadAll, std::move(initial)));
  return Checked(std::move(c), origin);
}

Result<TrainConfig> LoadTrainConfig(const std::string& path) { return LoadConfig(path, &ParseTrainConfig); }

DemonstrationConfig MakeDemonstrationConfig(const TrainConfig& config) {
  DemonstrationConfig d;
  d.horizon_s = (config.grid.num_slices - 1) * config.grid.slice_dt_s;
  d.dt_s = config.grid.slice_dt_s;
  d.neighbour_radius_m = config.data.neighbour_radius_m;
  d.frame_stride = config.data.frame_stride;
  return d;
}

}  // namespace curb::learning
