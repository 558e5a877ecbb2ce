#include "curb/learning/beta_schedule.hpp"

#include <algorithm>
#include <string>

namespace curb::learning {

Status CyclicalBetaSchedule::Validate() const {
  if (total_steps < 1) return InvalidArgumentError("beta schedule: total_steps must be >= 1");
  if (cycles < 1 || cycles > total_steps) {
    return InvalidArgumentError("beta schedule: cycles " + std::to_string(cycles) + " must lie in [1, total_steps = " +
                                std::to_string(total_steps) + "]");
  }
  if (!(ramp_proportion > 0.0 && ramp_proportion <= 1.0)) {
    return InvalidArgumentError("beta schedule: ramp_proportion must lie in (0, 1]");
  }
  if (!(beta_max >= 0.0)) return InvalidArgumentError("beta schedule: beta_max must be >= 0");
  return Status::Ok();
}

double CyclicalBetaSchedule::operator()(int step) const {
  const int period = (total_steps + cycles - 1) / cycles;
  const int t = std::clamp(step, 0, total_steps - 1);
  const double tau = static_cast<double>(t % period) / period;
  if (tau > ramp_proportion) return beta_max;
  return beta_max * tau / ramp_proportion;
}

}  // namespace curb::learning
