// A hand-written ConstraintOracle: stay on the road, do not hit anyone, keep a time gap to
// the vehicle ahead. The baseline the learned constraints are compared with.
#pragma once

#include <string>
#include <vector>

#include "curb/core/config_reader.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb {

/// Typed configuration of RuleBasedOracle (config/rule_based.yaml).
struct RuleBasedConfig {
  /// Required gap to the vehicle ahead: standstill_distance_m + time_gap_s * ego speed,
  /// measured bumper to bumper along the road.
  double time_gap_s = 1.0;
  double standstill_distance_m = 2.0;
  /// The time gap is enforced for points with t_s >= this (earlier points are only checked
  /// for collisions and road edges), so that a start state that already follows closely
  /// (common in dense traffic) can still be planned out of. 0 enforces it everywhere.
  double time_gap_enforced_from_s = 3.0;
  /// Extra clearance required between the ego footprint and the road edges, m.
  double road_edge_margin_m = 0.0;
  /// Footprints of others are inflated by this on every side for the collision check, m.
  double collision_margin_m = 0.0;
  /// Others whose future ends more than this before a checked time are left out, s.
  double max_extrapolation_s = 0.5;
};

/// Reads a RuleBasedConfig from an open reader; errors name the key.
void ReadRuleBasedConfig(ConfigReader& reader, RuleBasedConfig& config);
/// Loads config/rule_based.yaml strictly (kInvalidArgument / kNotFound naming file and key).
Result<RuleBasedConfig> LoadRuleBasedConfig(const std::string& path);
/// Same, from YAML text; `origin` names it in messages.
Result<RuleBasedConfig> ParseRuleBasedConfig(const std::string& yaml_text, const std::string& origin);

/// Checks every point of every trajectory, in this order: road edges (kOffRoad: a corner of
/// the ego footprint, taken in the Frenet frame from the pose's offset and heading relative
/// to the road, lies beyond RoadModel::LeftEdgeD/RightEdgeD at its s), other vehicles
/// (kCollision: the ego box overlaps another's box at that time, placed with AgentAt), and the
/// vehicle ahead (kTimeGap: an other whose centre is ahead along s and whose lateral extent
/// overlaps the ego's is closer, bumper to bumper, than the required gap).
/// Points with t_s < 0 give kOutsideGrid (others are not known before the scene).
/// The margin is the smallest clearance in metres over the evaluated points: to the edges,
/// to the others (separating-axis gap, a lower bound of the distance; minus the penetration
/// depth when overlapping) and, where enforced, gap minus required gap.
///
/// DrivableArea follows the MaskSlice convention: a cell is free (255) when an ego footprint
/// heading along the road centred there is inside the edges, overlaps nobody at t_k, and
/// (from time_gap_enforced_from_s on) keeps the time gap at the ego's current speed; else 0.
class RuleBasedOracle final : public ConstraintOracle {
 public:
  /// Validates the config; kInvalidArgument naming the field otherwise.
  static Result<RuleBasedOracle> Create(RuleBasedConfig config);

  const RuleBasedConfig& config() const { return config_; }

  std::string name() const override { return "rule_based"; }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                              const std::vector<Trajectory>& trajectories,
                                              const CheckOptions& options) override;
  Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) override;

 private:
  explicit RuleBasedOracle(RuleBasedConfig config) : config_(config) {}
  RuleBasedConfig config_;
};

}  // namespace curb
