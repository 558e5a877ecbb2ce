#include "curb/planner/frenet_planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "curb/core/load_config.hpp"

namespace curb {

namespace {

// Number of steps of `step` in `total` when it divides it (to 1e-6 relative), else -1.
int StepsIn(double total, double step) {
  if (!(step > 0.0) || !(total > 0.0)) return -1;
  const double n = total / step;
  const double rounded = std::round(n);
  if (rounded < 1.0 || std::abs(n - rounded) > 1e-6 * std::max(1.0, rounded)) return -1;
  return static_cast<int>(rounded);
}

// Cross-field checks; returns (key, message) of the first problem or an empty key.
std::pair<std::string, std::string> CrossCheck(const PlannerConfig& c) {
  if (c.check_batch_candidates < 0) return {"check_batch_candidates", "must be 0 (all at once) or a batch size"};
  if (StepsIn(c.horizon_s, c.trajectory_dt_s) < 0) {
    return {"trajectory_dt_s", "must divide horizon_s into a whole number of steps"};
  }
  if (StepsIn(c.horizon_s, c.slice_dt_s) < 0) {
    return {"slice_dt_s", "must divide horizon_s into a whole number of slices"};
  }
  if (StepsIn(c.slice_dt_s, c.trajectory_dt_s) < 0) {
    return {"slice_dt_s", "must be a whole multiple of trajectory_dt_s"};
  }
  if (c.min_target_speed_mps > c.max_target_speed_mps) {
    return {"max_target_speed_mps", "must not be below min_target_speed_mps"};
  }
  return {"", ""};
}

struct Range {
  double lo, hi;
};
// Bounds shared by the YAML reader and Create().
constexpr Range kHorizon{0.5, 20.0}, kTrajDt{0.01, 1.0}, kSliceDt{0.01, 5.0}, kSpeed{0.0, 60.0},
    kWeight{0.0, 1e6}, kLaneWidth{1.0, 10.0}, kExtrapolation{0.0, 10.0}, kLowSpeed{0.0, 60.0},
    kMinPath{0.5, 200.0}, kReachHeading{0.01, 1.2};
constexpr int kMaxLateral = 21, kMaxSpeeds = 101;

bool In(double v, Range r) { return std::isfinite(v) && v >= r.lo && v <= r.hi; }

Status ValidateConfig(const PlannerConfig& c) {
  const auto bad = [](const std::string& key, double v, Range r) {
    std::ostringstream os;
    os << "planner config: " << key << " = " << v << " out of range [" << r.lo << ", " << r.hi << "]";
    return InvalidArgumentError(os.str());
  };
  if (!In(c.horizon_s, kHorizon)) return bad("horizon_s", c.horizon_s, kHorizon);
  if (!In(c.trajectory_dt_s, kTrajDt)) return bad("trajectory_dt_s", c.trajectory_dt_s, kTrajDt);
  if (!In(c.slice_dt_s, kSliceDt)) return bad("slice_dt_s", c.slice_dt_s, kSliceDt);
  if (c.num_lateral_targets < 1 || c.num_lateral_targets > kMaxLateral) {
    return InvalidArgumentError("planner config: num_lateral_targets must be in [1, " +
                                std::to_string(kMaxLateral) + "]");
  }
  if (c.num_speed_targets < 2 || c.num_speed_targets > kMaxSpeeds) {
    return InvalidArgumentError("planner config: num_speed_targets must be in [2, " +
                                std::to_string(kMaxSpeeds) + "]");
  }
  if (!In(c.min_target_speed_mps, kSpeed)) return bad("min_target_speed_mps", c.min_target_speed_mps, kSpeed);
  if (!In(c.max_target_speed_mps, kSpeed)) return bad("max_target_speed_mps", c.max_target_speed_mps, kSpeed);
  if (!In(c.lateral_jerk_weight, kWeight)) return bad("lateral_jerk_weight", c.lateral_jerk_weight, kWeight);
  if (!In(c.longitudinal_jerk_weight, kWeight)) {
    return bad("longitudinal_jerk_weight", c.longitudinal_jerk_weight, kWeight);
  }
  if (!In(c.speed_weight, kWeight)) return bad("speed_weight", c.speed_weight, kWeight);
  if (!In(c.lane_offset_weight, kWeight)) return bad("lane_offset_weight", c.lane_offset_weight, kWeight);
  if (!In(c.fallback_lane_width_m, kLaneWidth)) {
    return bad("fallback_lane_width_m", c.fallback_lane_width_m, kLaneWidth);
  }
  if (!In(c.low_speed_threshold_mps, kLowSpeed)) {
    return bad("low_speed_threshold_mps", c.low_speed_threshold_mps, kLowSpeed);
  }
  if (!In(c.low_speed_min_path_m, kMinPath)) return bad("low_speed_min_path_m", c.low_speed_min_path_m, kMinPath);
  if (!In(c.low_speed_max_heading_rad, kReachHeading)) {
    return bad("low_speed_max_heading_rad", c.low_speed_max_heading_rad, kReachHeading);
  }
  if (!In(c.metrics.max_extrapolation_s, kExtrapolation)) {
    return bad("metrics.max_extrapolation_s", c.metrics.max_extrapolation_s, kExtrapolation);
  }
  const auto [key, message] = CrossCheck(c);
  if (!key.empty()) return InvalidArgumentError("planner config: " + key + ": " + message);
  return Status::Ok();
}

}  // namespace

void ReadPlannerConfig(ConfigReader& reader, PlannerConfig& c) {
  for (const char* key : {"horizon_s", "trajectory_dt_s", "slice_dt_s", "num_lateral_targets", "num_speed_targets",
                          "min_target_speed_mps", "max_target_speed_mps", "lateral_jerk_weight",
                          "longitudinal_jerk_weight", "speed_weight", "lane_offset_weight", "fallback_lane_width_m",
                          "low_speed_threshold_mps", "low_speed_min_path_m", "low_speed_max_heading_rad",
                          "relaxed_fallback", "metrics"}) {
    reader.Require(key);
  }
  reader.Get("horizon_s", c.horizon_s, kHorizon.lo, kHorizon.hi);
  reader.Get("trajectory_dt_s", c.trajectory_dt_s, kTrajDt.lo, kTrajDt.hi);
  reader.Get("slice_dt_s", c.slice_dt_s, kSliceDt.lo, kSliceDt.hi);
  reader.Get("num_lateral_targets", c.num_lateral_targets, 1, kMaxLateral);
  reader.Get("num_speed_targets", c.num_speed_targets, 2, kMaxSpeeds);
  reader.Get("min_target_speed_mps", c.min_target_speed_mps, kSpeed.lo, kSpeed.hi);
  reader.Get("max_target_speed_mps", c.max_target_speed_mps, kSpeed.lo, kSpeed.hi);
  reader.Get("lateral_jerk_weight", c.lateral_jerk_weight, kWeight.lo, kWeight.hi);
  reader.Get("longitudinal_jerk_weight", c.longitudinal_jerk_weight, kWeight.lo, kWeight.hi);
  reader.Get("speed_weight", c.speed_weight, kWeight.lo, kWeight.hi);
  reader.Get("lane_offset_weight", c.lane_offset_weight, kWeight.lo, kWeight.hi);
  reader.Get("fallback_lane_width_m", c.fallback_lane_width_m, kLaneWidth.lo, kLaneWidth.hi);
  reader.Get("low_speed_threshold_mps", c.low_speed_threshold_mps, kLowSpeed.lo, kLowSpeed.hi);
  reader.Get("low_speed_min_path_m", c.low_speed_min_path_m, kMinPath.lo, kMinPath.hi);
  reader.Get("low_speed_max_heading_rad", c.low_speed_max_heading_rad, kReachHeading.lo, kReachHeading.hi);
  reader.Get("relaxed_fallback", c.relaxed_fallback);
  reader.Get("check_batch_candidates", c.check_batch_candidates, 0, kMaxLateral * kMaxSpeeds);  // optional: 0
  reader.Section("metrics", [&](ConfigReader& m) {
    m.Require("max_extrapolation_s");
    m.Get("max_extrapolation_s", c.metrics.max_extrapolation_s, kExtrapolation.lo, kExtrapolation.hi);
  });
  const auto [key, message] = CrossCheck(c);
  if (!key.empty()) reader.Fail(key, message);
}

Result<PlannerConfig> LoadPlannerConfig(const std::string& path) { return LoadConfig(path, &ParsePlannerConfig); }

Result<PlannerConfig> ParsePlannerConfig(const std::string& yaml_text, const std::string& origin) {
  return ParseConfig(yaml_text, origin, &ReadPlannerConfig);
}

Result<LateralTargets> ComputeLateralTargets(const RoadModel& road, double s_m, double d_m,
                                             const PlannerConfig& config) {
  const std::vector<double> centers = road.LaneCentersD(s_m);
  if (centers.empty()) {
    std::ostringstream os;
    os << "road model has no lane centres at s = " << s_m << " m";
    return FailedPreconditionError(os.str());
  }
  const int n = static_cast<int>(centers.size());
  const int i = road.LaneIndexAt(s_m, d_m);
  if (i < 0 || i >= n) {
    return InternalError("RoadModel::LaneIndexAt returned " + std::to_string(i) + " for " + std::to_string(n) +
                         " lane centres");
  }
  const double c = centers[static_cast<std::size_t>(i)];
  double width = 0.0;
  if (i > 0 && i < n - 1) {
    width = 0.5 * (centers[i - 1] - centers[i + 1]);
  } else if (i > 0) {
    width = centers[i - 1] - c;
  } else if (i < n - 1) {
    width = c - centers[i + 1];
  } else {
    const double left = road.LeftEdgeD(s_m), right = road.RightEdgeD(s_m);
    width = (std::isfinite(left) && std::isfinite(right) && left > right) ? left - right : config.fallback_lane_width_m;
  }
  if (!(width > 0.0) || !std::isfinite(width)) width = config.fallback_lane_width_m;
  const double left_target = i > 0 ? centers[i - 1] : c + width;
  const double right_target = i < n - 1 ? centers[i + 1] : c - width;

  LateralTargets out;
  out.ego_lane_center_d_m = c;
  out.ego_lane_width_m = width;
  const int m = config.num_lateral_targets;
  if (m == 1) {
    out.targets_d_m = {c};
  } else {
    for (int j = 0; j < m; ++j) out.targets_d_m.push_back(left_target + (right_target - left_target) * j / (m - 1));
  }
  return out;
}

Result<FrenetPlanner> FrenetPlanner::Create(PlannerConfig config) {
  CURB_RETURN_IF_ERROR(ValidateConfig(config));
  return FrenetPlanner(std::move(config));
}

std::vector<double> FrenetPlanner::TargetSpeeds() const {
  std::vector<double> speeds;
  const int n = config_.num_speed_targets;
  for (int j = 0; j < n; ++j) {
    speeds.push_back(config_.min_target_speed_mps +
                     (config_.max_target_speed_mps - config_.min_target_speed_mps) * j / (n - 1));
  }
  return speeds;
}

namespace {
// 1 - kappa * d, the ratio of the tangential speed at offset d to ds/dt, kept away from 0.
double ArcFactor(double kappa, double d) { return std::max(0.1, 1.0 - kappa * d); }

// WrapAngle for angles within a few turns of (-pi, pi] (sums of two wrapped angles).
double WrapNear(double a) {
  constexpr double kPi = 3.14159265358979323846;
  while (a > kPi) a -= 2.0 * kPi;
  while (a <= -kPi) a += 2.0 * kPi;
  return a;
}

// d and its first three time derivatives at one time; in the low-speed mode also the path's
// slope dd/dsigma (0 in the time mode).
struct LateralState {
  double d, d_dot, d_ddot, d_dddot, path_slope;
};

// The lateral profile of a candidate at t: d(t) (time mode) or d(sigma(t)) with
// sigma = s(t) - s(0) (low-speed mode), by the chain rule.
LateralState LateralAt(const Candidate& c, double t) {
  if (!c.lateral_in_arc_length) {
    return {c.lateral.Eval(t), c.lateral.Eval(t, 1), c.lateral.Eval(t, 2), c.lateral.Eval(t, 3), 0.0};
  }
  const double sigma = c.longitudinal.Eval(t) - c.longitudinal.Eval(0.0);
  const double v = c.longitudinal.Eval(t, 1), a = c.longitudinal.Eval(t, 2), j = c.longitudinal.Eval(t, 3);
  const double p1 = c.lateral.Eval(sigma, 1), p2 = c.lateral.Eval(sigma, 2), p3 = c.lateral.Eval(sigma, 3);
  return {c.lateral.Eval(sigma), p1 * v, p2 * v * v + p1 * a, p3 * v * v * v + 3.0 * p2 * v * a + p1 * j, p1};
}

// The lateral jerk cost (integral of the squared third time derivative of d over [0, T]) of a
// low-speed candidate: composite Simpson over 200 intervals of a smooth integrand.
double LowSpeedLateralJerk(const Candidate& c, double horizon_s) {
  constexpr int kIntervals = 200;
  const double h = horizon_s / kIntervals;
  double total = 0.0;
  for (int i = 0; i <= kIntervals; ++i) {
    const double jerk = LateralAt(c, h * i).d_dddot;
    const double w = (i == 0 || i == kIntervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    total += w * jerk * jerk;
  }
  return total * h / 3.0;
}
}  // namespace

Result<std::vector<Candidate>> FrenetPlanner::Candidates(const Scene& scene, const RoadModel& road) const {
  CURB_RETURN_IF_ERROR(ValidateScene(scene));
  const double limit = road.speed_limit_mps();
  if (!std::isfinite(limit) || limit <= 0.0) {
    return FailedPreconditionError("road model has no usable speed limit (speed_limit_mps = " +
                                   std::to_string(limit) + ")");
  }
  const ReferencePath& ref = road.reference();
  const FrenetAgentState ego = ToFrenet(scene.ego, road);
  if (!std::isfinite(ego.s_m) || !std::isfinite(ego.d_m) || !std::isfinite(ego.vs_mps) ||
      !std::isfinite(ego.vd_mps)) {
    return InvalidArgumentError("ego state has no finite Frenet coordinates on the road");
  }
  CURB_ASSIGN_OR_RETURN(const LateralTargets lateral, ComputeLateralTargets(road, ego.s_m, ego.d_m, config_));
  const std::vector<double> speeds = TargetSpeeds();

  const double horizon = config_.horizon_s;
  const int steps = StepsIn(horizon, config_.trajectory_dt_s);
  const int slice_stride = StepsIn(config_.slice_dt_s, config_.trajectory_dt_s);
  const double s_dot0 = ego.vs_mps / ArcFactor(ref.CurvatureAt(ego.s_m), ego.d_m);

  std::vector<Candidate> out;
  out.reserve(lateral.targets_d_m.size() * speeds.size());
  // Low-speed mode: the start slope dd/ds, from the velocity when the ego moves (ds/dt above
  // kSlopeFromVelocityMps), else from its heading (within the largest reach heading's range,
  // so a heading across the road counts as the steepest); limited to the reach heading.
  constexpr double kSlopeFromVelocityMps = 0.1;
  const double max_slope = std::tan(config_.low_speed_max_heading_rad);
  const double heading_slope = std::tan(std::clamp(ego.heading_rad, -kReachHeading.hi, kReachHeading.hi));
  const double start_slope =
      std::clamp(s_dot0 > kSlopeFromVelocityMps ? ego.vd_mps / s_dot0 : heading_slope, -max_slope, max_slope);
  for (std::size_t li = 0; li < lateral.targets_d_m.size(); ++li) {
    const double target_d = lateral.targets_d_m[li];
    const Polynomial d_of_t = Polynomial::Quintic(ego.d_m, ego.vd_mps, 0.0, target_d, 0.0, 0.0, horizon);
    const double time_mode_jerk = d_of_t.SquaredDerivativeIntegral(3, horizon);
    for (std::size_t si = 0; si < speeds.size(); ++si) {
      Candidate c;
      c.lateral_index = static_cast<int>(li);
      c.speed_index = static_cast<int>(si);
      c.target_d_m = target_d;
      c.target_speed_mps = speeds[si];
      c.longitudinal = Polynomial::Quartic(ego.s_m, s_dot0, 0.0, speeds[si], 0.0, horizon);
      c.lateral_in_arc_length = std::min(s_dot0, speeds[si]) < config_.low_speed_threshold_mps;
      if (c.lateral_in_arc_length) {
        // The speed profile is monotone, so the arc length travelled is s(T) - s(0) >= 0.
        const double travel = c.longitudinal.Eval(horizon) - ego.s_m;
        const double path = std::max(travel, config_.low_speed_min_path_m);
        const double reach = (8.0 / 15.0) * max_slope * path;
        const double end_d = ego.d_m + std::clamp(target_d - ego.d_m, -reach, reach);
        c.lateral = Polynomial::Quintic(ego.d_m, start_slope, 0.0, end_d, 0.0, 0.0, path);
        c.target_d_m = c.lateral.Eval(travel);
      } else {
        c.lateral = d_of_t;
      }
      c.trajectory.points.reserve(static_cast<std::size_t>(steps) + 1);
      c.frenet.reserve(static_cast<std::size_t>(steps) + 1);
      double previous_yaw = scene.ego.yaw_rad;
      for (int k = 0; k <= steps; ++k) {
        const double t = horizon * k / steps;
        FrenetSample f;
        f.t_s = t;
        f.s_m = c.longitudinal.Eval(t);
        f.s_dot_mps = c.longitudinal.Eval(t, 1);
        f.s_ddot_mps2 = c.longitudinal.Eval(t, 2);
        const LateralState lat = LateralAt(c, t);
        f.d_m = lat.d;
        f.d_dot_mps = lat.d_dot;
        f.d_ddot_mps2 = lat.d_ddot;
        const Vec2 tangent = ref.TangentAt(f.s_m);
        const Vec2 normal(-tangent.y(), tangent.x());
        const double arc_factor = ArcFactor(ref.CurvatureAt(f.s_m), f.d_m);
        const double v_tangent = f.s_dot_mps * arc_factor;
        const double speed = std::hypot(v_tangent, f.d_dot_mps);
        // Direction of motion in the scene frame: v_tangent along the tangent, d' along the
        // normal; in the low-speed mode the path's own direction (1 - kappa d, dd/dsigma),
        // the same where the ego moves and defined however slowly it does.
        const Vec2 direction = c.lateral_in_arc_length
                                   ? arc_factor * tangent + lat.path_slope * normal
                                   : v_tangent * tangent + f.d_dot_mps * normal;
        // Standing still the path has no direction: keep the last heading.
        const double yaw = speed > 1e-3 ? std::atan2(direction.y(), direction.x()) : previous_yaw;
        previous_yaw = yaw;
        const Vec2 p = ref.ToCartesian({f.s_m, f.d_m});
        c.trajectory.points.push_back({t, p.x(), p.y(), yaw, speed});
        if (k % slice_stride == 0) {
          FrenetAgentState e;
          e.id = scene.ego.id;
          e.s_m = f.s_m;
          e.d_m = f.d_m;
          e.heading_rad = WrapNear(yaw - std::atan2(tangent.y(), tangent.x()));
          e.vs_mps = v_tangent;
          e.vd_mps = f.d_dot_mps;
          e.length_m = scene.ego.length_m;
          e.width_m = scene.ego.width_m;
          c.ego_at_slices.push_back(e);
        }
        c.frenet.push_back(f);
      }
      c.lateral_jerk = c.lateral_in_arc_length ? LowSpeedLateralJerk(c, horizon) : time_mode_jerk;
      c.longitudinal_jerk = c.longitudinal.SquaredDerivativeIntegral(3, horizon);
      c.speed_error_mps = speeds[si] - limit;
      c.lane_offset_m = c.target_d_m - lateral.ego_lane_center_d_m;
      c.cost = config_.lateral_jerk_weight * c.lateral_jerk + config_.longitudinal_jerk_weight * c.longitudinal_jerk +
               config_.speed_weight * c.speed_error_mps * c.speed_error_mps +
               config_.lane_offset_weight * c.lane_offset_m * c.lane_offset_m;
      out.push_back(std::move(c));
    }
  }
  return out;
}

Trajectory PlannedFuture(const Trajectory& candidate, int* dropped) {
  const auto& pts = candidate.points;
  const auto first = std::find_if(pts.begin(), pts.end(), [](const TrajectoryPoint& p) { return p.t_s > 0.0; });
  if (dropped) *dropped = static_cast<int>(first - pts.begin());
  Trajectory future;
  future.points.assign(first, pts.end());
  return future;
}

Result<PlanResult> FrenetPlanner::Plan(const Scene& scene, const RoadModel& road, ConstraintOracle& oracle) const {
  PlanResult result;
  CURB_ASSIGN_OR_RETURN(result.candidates, Candidates(scene, road));
  result.speed_limit_mps = road.speed_limit_mps();
  const FrenetAgentState ego = ToFrenet(scene.ego, road);
  CURB_ASSIGN_OR_RETURN(const LateralTargets lateral, ComputeLateralTargets(road, ego.s_m, ego.d_m, config_));
  result.ego_lane_center_d_m = lateral.ego_lane_center_d_m;

  // The oracle judges what the planner decides: every point after the start. The start point
  // (t = 0) is the ego's current state, the same for every candidate.
  std::vector<Trajectory> trajectories;
  std::vector<int> dropped(result.candidates.size(), 0);
  trajectories.reserve(result.candidates.size());
  for (std::size_t i = 0; i < result.candidates.size(); ++i) {
    trajectories.push_back(PlannedFuture(result.candidates[i].trajectory, &dropped[i]));
  }
  // The cheapest candidate the oracle allows under `options`; -1 when none. In batches of
  // check_batch_candidates in order of cost (stable: ties by index), stopping after the first
  // batch that allows one; else one Check of all.
  const std::size_t n = result.candidates.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return result.candidates[a].cost < result.candidates[b].cost;
  });
  const std::size_t batch = config_.check_batch_candidates > 0
                                ? std::min(n, static_cast<std::size_t>(config_.check_batch_candidates))
                                : n;
  const auto choose = [&](const CheckOptions& options) -> Result<int> {
    TrajectoryVerdict unchecked;
    unchecked.is_valid = false;
    result.verdicts.assign(n, unchecked);
    result.checked.assign(n, 0);
    int chosen = -1;
    double best = std::numeric_limits<double>::infinity();
    std::vector<Trajectory> subset;
    for (std::size_t start = 0; start < n; start += batch) {
      const std::size_t end = std::min(n, start + batch);
      std::vector<TrajectoryVerdict> verdicts;
      if (batch == n) {
        CURB_ASSIGN_OR_RETURN(verdicts, oracle.Check(scene, road, trajectories, options));
      } else {
        subset.clear();
        for (std::size_t j = start; j < end; ++j) subset.push_back(trajectories[order[j]]);
        CURB_ASSIGN_OR_RETURN(verdicts, oracle.Check(scene, road, subset, options));
      }
      if (verdicts.size() != end - start) {
        return InternalError("oracle '" + oracle.name() + "' returned " + std::to_string(verdicts.size()) +
                             " verdicts for " + std::to_string(end - start) + " trajectories");
      }
      for (std::size_t j = start; j < end; ++j) {
        const std::size_t i = batch == n ? j : order[j];
        TrajectoryVerdict& v = result.verdicts[i];
        v = verdicts[j - start];
        result.checked[i] = 1;
        if (v.first_violation_index >= 0) v.first_violation_index += dropped[i];
      }
      for (std::size_t i = 0; i < n; ++i) {
        if (result.checked[i] && result.verdicts[i].is_valid && result.candidates[i].cost < best) {
          best = result.candidates[i].cost;
          chosen = static_cast<int>(i);
        }
      }
      if (chosen >= 0) break;  // every candidate not checked yet costs at least as much
    }
    return chosen;
  };
  CheckOptions options;
  options.stop_at_first_violation = true;
  CURB_ASSIGN_OR_RETURN(result.chosen_index, choose(options));
  if (result.chosen_index < 0 && config_.relaxed_fallback) {
    options.relaxed = true;
    result.relaxed_check = true;
    CURB_ASSIGN_OR_RETURN(result.chosen_index, choose(options));
  }
  result.has_solution = result.chosen_index >= 0;
  return result;
}

}  // namespace curb
