// The cyclical KL weight schedule of Fu et al. 2019 ("Cyclical Annealing Schedule: A Simple
// Approach to Mitigating KL Vanishing"), used to train the density model's VAE.
#pragma once

#include "curb/core/status.hpp"

namespace curb::learning {

/// beta(t) for training step t in [0, total_steps): the steps are split into `cycles` cycles
/// of period P = ceil(total_steps / cycles) steps; with tau = (t mod P) / P, beta rises
/// linearly from 0 to beta_max over the first `ramp_proportion` (R) of every cycle
/// (beta = beta_max * tau / R) and stays at beta_max for the rest (tau > R).
/// Steps at or beyond total_steps keep the last value of the schedule's final cycle.
struct CyclicalBetaSchedule {
  int total_steps = 1;
  int cycles = 4;
  double ramp_proportion = 0.5;
  double beta_max = 1.0;

  /// kInvalidArgument unless total_steps >= 1, 1 <= cycles <= total_steps, 0 < R <= 1,
  /// beta_max >= 0.
  Status Validate() const;
  /// The weight at step t (t < 0 is treated as 0).
  double operator()(int step) const;
};

}  // namespace curb::learning
