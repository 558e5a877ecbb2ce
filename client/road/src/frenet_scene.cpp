#include "curb/road/frenet_scene.hpp"

#include <cmath>

namespace curb {
namespace {

AgentState Extrapolate(const AgentState& agent, double dt_s) {
  AgentState out = agent;
  out.future.points.clear();
  out.center_m = agent.center_m + dt_s * agent.velocity_mps;
  return out;
}

AgentState FromPoint(const AgentState& agent, const TrajectoryPoint& p) {
  AgentState out = agent;
  out.future.points.clear();
  out.center_m = Vec2(p.x_m, p.y_m);
  out.yaw_rad = p.yaw_rad;
  out.velocity_mps = p.speed_mps * Vec2(std::cos(p.yaw_rad), std::sin(p.yaw_rad));
  return out;
}

}  // namespace

FrenetAgentState ToFrenet(const AgentState& agent, const RoadModel& road) {
  const ReferencePath& path = road.reference();
  const FrenetPoint f = path.ToFrenet(agent.center_m);
  const Vec2 t = path.TangentAt(f.s_m);
  const Vec2 n(-t.y(), t.x());
  FrenetAgentState out;
  out.id = agent.id;
  out.s_m = f.s_m;
  out.d_m = f.d_m;
  out.heading_rad = WrapAngle(agent.yaw_rad - std::atan2(t.y(), t.x()));
  out.vs_mps = agent.velocity_mps.dot(t);
  out.vd_mps = agent.velocity_mps.dot(n);
  out.length_m = agent.length_m;
  out.width_m = agent.width_m;
  return out;
}

std::optional<AgentState> AgentAt(const AgentState& agent, double t_s, double max_extrapolation_s) {
  const auto& pts = agent.future.points;
  if (pts.empty()) return Extrapolate(agent, t_s);
  if (t_s < pts.front().t_s) return Extrapolate(agent, t_s);
  if (t_s > pts.back().t_s) {
    const double over = t_s - pts.back().t_s;
    if (over > max_extrapolation_s) return std::nullopt;
    AgentState last = FromPoint(agent, pts.back());
    return Extrapolate(last, over);
  }
  // Binary search for the bracketing pair.
  std::size_t lo = 0;
  std::size_t hi = pts.size() - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (pts[mid].t_s <= t_s) lo = mid; else hi = mid;
  }
  const TrajectoryPoint& a = pts[lo];
  const TrajectoryPoint& b = pts[hi];
  const double span = b.t_s - a.t_s;
  const double w = span > 0.0 ? (t_s - a.t_s) / span : 0.0;
  TrajectoryPoint p;
  p.t_s = t_s;
  p.x_m = a.x_m + w * (b.x_m - a.x_m);
  p.y_m = a.y_m + w * (b.y_m - a.y_m);
  p.yaw_rad = WrapAngle(a.yaw_rad + w * WrapAngle(b.yaw_rad - a.yaw_rad));
  p.speed_mps = a.speed_mps + w * (b.speed_mps - a.speed_mps);
  return FromPoint(agent, p);
}

std::vector<FrenetAgentState> OthersAt(const Scene& scene, const RoadModel& road, double t_s,
                                       double max_extrapolation_s) {
  std::vector<FrenetAgentState> out;
  out.reserve(scene.objects.size());
  for (const AgentState& other : scene.objects) {
    const auto state = AgentAt(other, t_s, max_extrapolation_s);
    if (state) out.push_back(ToFrenet(*state, road));
  }
  return out;
}

}  // namespace curb
