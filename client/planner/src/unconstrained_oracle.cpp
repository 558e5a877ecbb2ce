#include "curb/planner/unconstrained_oracle.hpp"

#include <limits>

namespace curb {

Result<std::vector<TrajectoryVerdict>> UnconstrainedOracle::Check(const Scene& scene, const RoadModel& road,
                                                                 const std::vector<Trajectory>& trajectories,
                                                                 const CheckOptions& options) {
  CURB_RETURN_IF_ERROR(ValidateCheckRequest(trajectories));
  CURB_RETURN_IF_ERROR(ValidateScene(scene));
  return JudgeEach(trajectories, [](const Trajectory&) -> Result<TrajectoryVerdict> {
    TrajectoryVerdict verdict;
    // Nothing constrains the ego: the boundary is infinitely far away.
    verdict.margin = std::numeric_limits<double>::infinity();
    return verdict;
  });
}

Result<DrivableMask> UnconstrainedOracle::DrivableArea(const Scene& scene, const RoadModel& road) {
  CURB_RETURN_IF_ERROR(ValidateScene(scene));
  return MakeDrivableMask(scene, road, GridSpec{}, 255);
}

}  // namespace curb
