// The reference sampling planner of the paper (Sec. IV "Motion Plan for Optimization"):
// 7 lateral targets x 13 target speeds over a 5 s horizon in the Frenet frame, quintic
// lateral and quartic longitudinal profiles, a jerk + speed + lane cost, and a
// ConstraintOracle that decides which candidates are allowed.
#pragma once

#include <string>
#include <vector>

#include "curb/core/config_reader.hpp"
#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/planner/constraint_oracle.hpp"
#include "curb/planner/polynomial.hpp"
#include "curb/road/frenet_scene.hpp"
#include "curb/road/road_model.hpp"

namespace curb {

/// Options of the metrics (curb/planner/metrics.hpp), kept with the planner's config.
struct MetricsConfig {
  /// Others whose logged future ends more than this before a planned time are left out
  /// at that time (they left the recording), s.
  double max_extrapolation_s = 0.5;
};

/// Typed configuration of FrenetPlanner (config/planner.yaml).
struct PlannerConfig {
  double horizon_s = 5.0;            ///< T: duration of every candidate.
  double trajectory_dt_s = 0.1;      ///< Time between the points of a candidate trajectory.
  double slice_dt_s = 0.5;           ///< Time between the grid slices t_k (ego_at_slices).
  int num_lateral_targets = 7;       ///< From the left lane centre to the right lane centre.
  int num_speed_targets = 13;        ///< Evenly spaced from min to max target speed.
  double min_target_speed_mps = 0.0;
  double max_target_speed_mps = 24.0;
  double lateral_jerk_weight = 1.0;       ///< Weight of the lateral jerk integral (m^2/s^5).
  double longitudinal_jerk_weight = 1.0;  ///< Weight of the longitudinal jerk integral.
  double speed_weight = 1.0;              ///< Weight of (speed at T - speed limit)^2.
  double lane_offset_weight = 1.0;        ///< Weight of (d at T - ego lane centre)^2.
  /// Lane width used to place the outer lateral targets when the road has only one lane
  /// centre and no usable edges around the ego, m.
  double fallback_lane_width_m = 3.7;
  /// Low-speed mode (Werling et al. 2010): a candidate whose speed falls below this at any
  /// time (its start or target ds/dt is below it) moves laterally as a function of the arc
  /// length it travels, d(s - s0), not of time, so that a slow or standing ego does not slide
  /// sideways. 0 turns the mode off (the paper's planner: d(t) for every candidate), m/s.
  double low_speed_threshold_mps = 5.0;
  /// A low-speed candidate follows a lateral path d(sigma) planned over at least this arc
  /// length, and over the arc length it travels when that is longer; it moves along it as far
  /// as its speed takes it within the horizon. So a standing or creeping ego keeps its heading
  /// instead of turning on the spot, m.
  double low_speed_min_path_m = 10.0;
  /// Largest heading against the road that the lateral path of a low-speed candidate reaches:
  /// its lateral shift is limited to (8/15) tan(this) times the path's length (a quintic
  /// shift's steepest slope is 15/8 shift / length), rad.
  double low_speed_max_heading_rad = 0.3;
  /// When no candidate passes the oracle's check, ask it again with CheckOptions::relaxed
  /// and take the cheapest candidate allowed then (a learned backend's fallback threshold;
  /// backends without a relaxed constraint answer the same, so there is still no solution).
  /// false: the paper's planner, one strict check.
  bool relaxed_fallback = true;
  /// 0: one Check of every candidate. N >= 1: Check the candidates in order of cost, N at a
  /// time, and stop after the first batch with an allowed one: the same choice (every cheaper
  /// candidate was checked and not allowed; ties by index as with one Check), fewer poses for
  /// the oracle when a cheap candidate is allowed. The relaxed fallback checks the same way.
  int check_batch_candidates = 0;
  MetricsConfig metrics;
};

/// Reads a PlannerConfig from an open reader (top-level keys as in config/planner.yaml,
/// `metrics` as a section) and checks cross-field consistency (horizon a multiple of both
/// time steps, slice step a multiple of the trajectory step, min <= max speed). Errors name
/// the key; call reader.Finish() afterwards for unknown keys (the Load functions do).
void ReadPlannerConfig(ConfigReader& reader, PlannerConfig& config);
/// Loads config/planner.yaml strictly (unknown keys, wrong types, out-of-range values are
/// kInvalidArgument naming the file and key; a missing file is kNotFound).
Result<PlannerConfig> LoadPlannerConfig(const std::string& path);
/// Same, from YAML text; `origin` names it in messages.
Result<PlannerConfig> ParsePlannerConfig(const std::string& yaml_text, const std::string& origin);

/// One sample of a candidate in the Frenet frame at time t_s (s, d and their derivatives).
struct FrenetSample {
  double t_s = 0.0;
  double s_m = 0.0, s_dot_mps = 0.0, s_ddot_mps2 = 0.0;
  double d_m = 0.0, d_dot_mps = 0.0, d_ddot_mps2 = 0.0;
};

/// One candidate motion. Index in FrenetPlanner::Candidates() is
/// lateral_index * num_speed_targets + speed_index.
struct Candidate {
  int lateral_index = 0;     ///< 0 = leftmost target.
  int speed_index = 0;       ///< 0 = slowest target.
  /// Lateral offset at T: the lateral target, or in the low-speed mode where the candidate
  /// gets to on its lateral path by T (the target when it travels the whole path and the
  /// target is within the reach limit, PlannerConfig::low_speed_max_heading_rad).
  double target_d_m = 0.0;
  double target_speed_mps = 0.0;  ///< ds/dt at T.
  /// False: `lateral` is d(t), t in [0, T]. True (low-speed mode): `lateral` is d(sigma) of
  /// the arc length travelled sigma = s(t) - s(0), a path over
  /// [0, max(s(T) - s(0), PlannerConfig::low_speed_min_path_m)] evaluated up to s(T) - s(0).
  bool lateral_in_arc_length = false;
  Polynomial lateral;        ///< d(t) or d(sigma), see lateral_in_arc_length.
  Polynomial longitudinal;   ///< s(t), t in [0, T].
  /// Timed poses in the scene frame at t = 0, dt, ..., T (yaw from the path, speed along it).
  Trajectory trajectory;
  /// The same samples in the Frenet frame.
  std::vector<FrenetSample> frenet;
  /// The ego at the grid slices t_k = k * slice_dt (k = 0 .. T / slice_dt), Frenet.
  std::vector<FrenetAgentState> ego_at_slices;
  double lateral_jerk = 0.0;       ///< Integral of d'''^2 over [0, T], m^2/s^5.
  double longitudinal_jerk = 0.0;  ///< Integral of s'''^2 over [0, T], m^2/s^5.
  double speed_error_mps = 0.0;    ///< Target speed - speed limit.
  double lane_offset_m = 0.0;      ///< target_d_m - ego lane centre.
  double cost = 0.0;               ///< Weighted sum of the four terms (squared errors).
};

/// Outcome of planning one scene. Not finding a solution is a result, not an error.
struct PlanResult {
  bool has_solution = false;
  int chosen_index = -1;  ///< Index into candidates of the cheapest allowed one, -1 if none.
  std::vector<Candidate> candidates;         ///< All candidates, with cost.
  /// The oracle's verdict per candidate: of the relaxed check when relaxed_check. With
  /// PlannerConfig::check_batch_candidates, candidates the planner never checked (more
  /// expensive than the chosen one) have is_valid = false, reason kNone and checked[i] = 0.
  std::vector<TrajectoryVerdict> verdicts;
  /// Per candidate, 1 when verdicts[i] is the oracle's answer.
  std::vector<char> checked;
  /// The strict check allowed no candidate, and the planner asked again relaxed
  /// (PlannerConfig::relaxed_fallback): has_solution and chosen_index are the relaxed check's.
  bool relaxed_check = false;
  double speed_limit_mps = 0.0;    ///< The speed limit used by the cost.
  double ego_lane_center_d_m = 0.0;  ///< The lane centre used by the cost.

  /// The chosen candidate; must only be called when has_solution.
  const Candidate& chosen() const { return candidates[static_cast<std::size_t>(chosen_index)]; }
};

/// The lateral targets for an ego at Frenet (s, d): num_lateral_targets offsets evenly from
/// the centre of the lane left of the ego lane to the centre of the lane right of it
/// (missing neighbour lanes are extended by the ego lane's width), sorted left to right;
/// with one target, the ego lane centre. Also returns the ego lane centre.
struct LateralTargets {
  std::vector<double> targets_d_m;
  double ego_lane_center_d_m = 0.0;
  double ego_lane_width_m = 0.0;
};
Result<LateralTargets> ComputeLateralTargets(const RoadModel& road, double s_m, double d_m,
                                             const PlannerConfig& config);

/// The part of a candidate trajectory the planner asks its oracle about: its points with
/// t > 0 (the start point is the ego's current state, the same for every candidate).
/// Returns the future and sets `dropped` (when given) to the number of leading points left out.
Trajectory PlannedFuture(const Trajectory& candidate, int* dropped = nullptr);

/// The sampling planner. Immutable, thread-compatible (const methods may run concurrently).
class FrenetPlanner {
 public:
  /// Validates the config (same rules as ReadPlannerConfig); kInvalidArgument otherwise.
  static Result<FrenetPlanner> Create(PlannerConfig config);

  const PlannerConfig& config() const { return config_; }
  /// The target speeds, slowest first.
  std::vector<double> TargetSpeeds() const;

  /// Every candidate for the scene's ego on `road`, with its cost. The start is the ego's
  /// Frenet state (s, d, ds/dt = vs / (1 - kappa d), d' = vd) with zero accelerations (a
  /// Scene carries none). Candidates in the low-speed mode start with the ego's path slope
  /// dd/ds (vd / (ds/dt), or the tangent of its heading against the road when it stands),
  /// limited to the reach heading, so d' = vd at t = 0 unless that limit applies.
  /// kInvalidArgument when the scene fails ValidateScene; kFailedPrecondition when the road has no usable speed limit (not finite or <= 0) or no
  /// lane centres at the ego's s to place the lateral targets.
  Result<std::vector<Candidate>> Candidates(const Scene& scene, const RoadModel& road) const;

  /// Generates the candidates, asks `oracle` once (all candidates in one Check call, stop at
  /// the first violation), drops the disallowed ones and picks the cheapest (ties: lowest
  /// index). When none is allowed and relaxed_fallback is set, asks a second time with
  /// CheckOptions::relaxed and picks the same way among the candidates allowed then. The
  /// oracle is asked about each candidate's future only (its points with t > 0): the start
  /// point is the ego's current state, shared by every candidate and not the planner's
  /// choice. The verdicts' first_violation_index still index the full candidate trajectory.
  /// Errors of the oracle are returned as they are.
  Result<PlanResult> Plan(const Scene& scene, const RoadModel& road, ConstraintOracle& oracle) const;

 private:
  explicit FrenetPlanner(PlannerConfig config) : config_(std::move(config)) {}
  PlannerConfig config_;
};

}  // namespace curb
