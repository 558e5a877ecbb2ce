// The question a planner asks Curb: which of these trajectories may the ego drive in this
// scene, and where is the ego allowed to be? Implemented in-process (unconstrained,
// rule-based, learned) and remotely (curb::client::RemoteOracle over DDS), so a planner
// switches between them by changing one line.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/core/verdict.hpp"
#include "curb/road/road_model.hpp"

namespace curb {

/// The constraint function g as a service to planners.
class ConstraintOracle {
 public:
  virtual ~ConstraintOracle() = default;

  /// A short name of the backend ("unconstrained", "rule_based", "learned", "learned_dense", "remote").
  virtual std::string name() const = 0;

  /// Checks every trajectory (timed poses in the scene frame, t relative to scene.stamp_s)
  /// against the scene. Returns one verdict per trajectory in order. A non-OK status means
  /// the request could not be processed (not that a trajectory is invalid).
  virtual Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                                      const std::vector<Trajectory>& trajectories,
                                                      const CheckOptions& options) = 0;

  /// The drivable area of the scene: one slice per time step of the horizon, each an
  /// ego-centric grid (GridSpec) whose cells give the probability that the ego may be there.
  virtual Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) = 0;
};

// ---------------------------------------------------------------------------------------
// Helpers shared by every backend, so that all of them validate and lay out alike.

/// Largest number of trajectories one Check call accepts (the planner sends 91).
inline constexpr std::size_t kMaxTrajectoriesPerCheck = 1000;
/// Largest number of points one trajectory may have (5 s at 0.1 s is 51).
inline constexpr std::size_t kMaxPointsPerTrajectory = 1000;
/// Drivable-area slices: t_k = k * kMaskSliceDtS, k = 0 .. kMaskSliceCount - 1 (see MaskSlice).
inline constexpr int kMaskSliceCount = 11;
inline constexpr double kMaskSliceDtS = 0.5;

/// Checks the sizes of a Check request: kResourceExhausted naming the count (and the first
/// offending trajectory) when more than kMaxTrajectoriesPerCheck trajectories or more than
/// kMaxPointsPerTrajectory points in one trajectory are sent; else OK.
Status ValidateCheckRequest(const std::vector<Trajectory>& trajectories);

/// Checks that the scene can be evaluated: finite ego and object states with positive
/// footprints, finite points in every object's future with strictly increasing t_s.
/// kInvalidArgument naming the agent (by id) and the field otherwise.
Status ValidateScene(const Scene& scene);

/// The kInvalidInput verdict for a malformed trajectory: empty (index -1), a non-finite
/// field (index of that point) or a t_s not strictly greater than the previous one (index of
/// the later point). std::nullopt when the trajectory is well-formed.
std::optional<TrajectoryVerdict> ValidateTrajectory(const Trajectory& trajectory);

/// One verdict per trajectory, in order: ValidateTrajectory's for a malformed one, else
/// `judge(trajectory)`, a Result<TrajectoryVerdict> (its first error is returned). The loop of
/// an oracle whose trajectories are judged one by one.
template <typename Judge>
Result<std::vector<TrajectoryVerdict>> JudgeEach(const std::vector<Trajectory>& trajectories, Judge&& judge) {
  std::vector<TrajectoryVerdict> verdicts;
  verdicts.reserve(trajectories.size());
  for (const Trajectory& trajectory : trajectories) {
    if (std::optional<TrajectoryVerdict> invalid = ValidateTrajectory(trajectory)) {
      verdicts.push_back(*invalid);
      continue;
    }
    CURB_ASSIGN_OR_RETURN(TrajectoryVerdict verdict, judge(trajectory));
    verdicts.push_back(std::move(verdict));
  }
  return verdicts;
}

/// The frame of slice `k` of a drivable-area mask (the MaskSlice convention): t_s = k *
/// kMaskSliceDtS, origin at Frenet (s0 + vs0 * t_s, d0) of the ego's current state with yaw
/// along the road tangent there. free_probability is left empty.
MaskSlice MaskSliceFrame(const Scene& scene, const RoadModel& road, int k);

/// An empty mask for the scene: stamp, frame id, `spec`, and kMaskSliceCount slices whose
/// frames follow MaskSliceFrame and whose cells are all set to `fill` (255 = free).
DrivableMask MakeDrivableMask(const Scene& scene, const RoadModel& road, const GridSpec& spec,
                              std::uint8_t fill);

}  // namespace curb
