// The trivial ConstraintOracle: everything that is well-formed is allowed.
#pragma once

#include <string>
#include <vector>

#include "curb/planner/constraint_oracle.hpp"

namespace curb {

/// Allows every well-formed trajectory (malformed ones get kInvalidInput verdicts, oversized
/// requests kResourceExhausted); the drivable area is free everywhere. The lower bound of
/// every evaluation: what the planner does with no constraints at all.
class UnconstrainedOracle final : public ConstraintOracle {
 public:
  std::string name() const override { return "unconstrained"; }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                              const std::vector<Trajectory>& trajectories,
                                              const CheckOptions& options) override;
  Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) override;
};

}  // namespace curb
