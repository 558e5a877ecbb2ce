#include "curb/planner/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "curb/planner/constraint_oracle.hpp"
#include "curb/road/frenet_scene.hpp"

namespace curb {

namespace {
Status CheckTrajectory(const Trajectory& trajectory, const char* what) {
  if (std::optional<TrajectoryVerdict> invalid = ValidateTrajectory(trajectory)) {
    if (invalid->first_violation_index < 0) return InvalidArgumentError(std::string(what) + " trajectory is empty");
    return InvalidArgumentError(std::string(what) + " trajectory: point " +
                                std::to_string(invalid->first_violation_index) +
                                " is not finite or does not increase t_s");
  }
  return Status::Ok();
}
}  // namespace

Result<TrajectoryOutcome> EvaluateOutcome(const Trajectory& planned, const Scene& scene, const RoadModel& road,
                                          const MetricsConfig& config) {
  CURB_RETURN_IF_ERROR(CheckTrajectory(planned, "planned"));
  CURB_RETURN_IF_ERROR(ValidateScene(scene));
  if (road.left_edge_frenet().empty() || road.right_edge_frenet().empty()) {
    return FailedPreconditionError("metrics: the road model has no road edges");
  }
  const ReferencePath& ref = road.reference();
  TrajectoryOutcome outcome;
  outcome.min_edge_clearance_m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < planned.points.size(); ++i) {
    const TrajectoryPoint& p = planned.points[i];
    const OrientedBox ego{Vec2(p.x_m, p.y_m), p.yaw_rad, scene.ego.length_m, scene.ego.width_m};
    double clearance = std::numeric_limits<double>::infinity();
    for (const Vec2& corner : ego.Corners()) {
      const FrenetPoint f = ref.ToFrenet(corner);
      clearance = std::min({clearance, road.LeftEdgeD(f.s_m) - f.d_m, f.d_m - road.RightEdgeD(f.s_m)});
    }
    outcome.min_edge_clearance_m = std::min(outcome.min_edge_clearance_m, clearance);
    if (!(clearance >= 0.0) && !outcome.off_road) {
      outcome.off_road = true;
      outcome.off_road_index = static_cast<int>(i);
      outcome.off_road_time_s = p.t_s;
    }
    if (outcome.collision) continue;
    for (const AgentState& agent : scene.objects) {
      const std::optional<AgentState> other = AgentAt(agent, p.t_s, config.max_extrapolation_s);
      if (other && BoxesOverlap(ego, other->Box())) {
        outcome.collision = true;
        outcome.collision_index = static_cast<int>(i);
        outcome.collision_time_s = p.t_s;
        outcome.collision_object_id = other->id;
        break;
      }
    }
  }
  return outcome;
}

Result<DisplacementErrors> ComputeDisplacementErrors(const Trajectory& planned, const Trajectory& reference) {
  CURB_RETURN_IF_ERROR(CheckTrajectory(planned, "planned"));
  CURB_RETURN_IF_ERROR(CheckTrajectory(reference, "reference"));
  const auto& pts = planned.points;
  constexpr double kTolerance_s = 1e-9;
  DisplacementErrors errors;
  double sum = 0.0;
  std::size_t j = 0;  // planned segment [j, j+1] holding the current reference time
  for (const TrajectoryPoint& r : reference.points) {
    if (r.t_s <= kTolerance_s) continue;
    if (r.t_s < pts.front().t_s - kTolerance_s || r.t_s > pts.back().t_s + kTolerance_s) continue;
    while (j + 1 < pts.size() && pts[j + 1].t_s < r.t_s) ++j;
    Vec2 at(pts[j].x_m, pts[j].y_m);
    if (j + 1 < pts.size()) {
      const double w = std::clamp((r.t_s - pts[j].t_s) / (pts[j + 1].t_s - pts[j].t_s), 0.0, 1.0);
      at += w * (Vec2(pts[j + 1].x_m, pts[j + 1].y_m) - at);
    }
    const double e = (at - Vec2(r.x_m, r.y_m)).norm();
    sum += e;
    errors.fde_m = e;
    ++errors.num_points;
  }
  if (errors.num_points == 0) {
    return InvalidArgumentError("displacement errors: no reference point with t_s > 0 lies within the planned span [" +
                                std::to_string(pts.front().t_s) + ", " + std::to_string(pts.back().t_s) + "] s");
  }
  errors.ade_m = sum / errors.num_points;
  return errors;
}

void MetricsAccumulator::AddSolved(const TrajectoryOutcome& outcome, const std::optional<DisplacementErrors>& errors) {
  ++n_;
  ++solved_;
  if (outcome.collision) ++collisions_;
  if (outcome.off_road) ++off_road_;
  if (errors) {
    ++with_errors_;
    sum_ade_m_ += errors->ade_m;
    sum_fde_m_ += errors->fde_m;
  }
}

void MetricsAccumulator::AddNoSolution() {
  ++n_;
  ++no_solution_;
}

void MetricsAccumulator::Merge(const MetricsAccumulator& other) {
  n_ += other.n_;
  solved_ += other.solved_;
  collisions_ += other.collisions_;
  off_road_ += other.off_road_;
  no_solution_ += other.no_solution_;
  with_errors_ += other.with_errors_;
  sum_ade_m_ += other.sum_ade_m_;
  sum_fde_m_ += other.sum_fde_m_;
}

EvalSummary MetricsAccumulator::Summary() const {
  EvalSummary s;
  s.n = n_;
  s.num_solved = solved_;
  s.num_collisions = collisions_;
  s.num_off_road = off_road_;
  s.num_no_solution = no_solution_;
  if (n_ > 0) {
    s.collision_pct = 100.0 * collisions_ / n_;
    s.offroad_pct = 100.0 * off_road_ / n_;
    s.no_solution_pct = 100.0 * no_solution_ / n_;
  }
  if (with_errors_ > 0) {
    s.ade_m = sum_ade_m_ / with_errors_;
    s.fde_m = sum_fde_m_ / with_errors_;
  }
  return s;
}

}  // namespace curb
