#include "curb/planner/rule_based_oracle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "curb/core/load_config.hpp"
#include "curb/road/frenet_scene.hpp"
#include "footprint.hpp"

namespace curb {

using planner_internal::BoundingRadius;
using planner_internal::FrenetHalfExtents;
using planner_internal::HalfExtents;
using planner_internal::PreparedBox;
using planner_internal::SignedSeparation;

namespace {

struct Range {
  double lo, hi;
};
constexpr Range kTimeGap{0.0, 10.0}, kStandstill{0.0, 50.0}, kEnforcedFrom{0.0, 20.0}, kMargin{0.0, 5.0},
    kExtrapolation{0.0, 10.0};

bool In(double v, Range r) { return std::isfinite(v) && v >= r.lo && v <= r.hi; }

Status ValidateConfig(const RuleBasedConfig& c) {
  const auto check = [](const char* key, double v, Range r) -> Status {
    if (In(v, r)) return Status::Ok();
    std::ostringstream os;
    os << "rule-based oracle config: " << key << " = " << v << " out of range [" << r.lo << ", " << r.hi << "]";
    return InvalidArgumentError(os.str());
  };
  CURB_RETURN_IF_ERROR(check("time_gap_s", c.time_gap_s, kTimeGap));
  CURB_RETURN_IF_ERROR(check("standstill_distance_m", c.standstill_distance_m, kStandstill));
  CURB_RETURN_IF_ERROR(check("time_gap_enforced_from_s", c.time_gap_enforced_from_s, kEnforcedFrom));
  CURB_RETURN_IF_ERROR(check("road_edge_margin_m", c.road_edge_margin_m, kMargin));
  CURB_RETURN_IF_ERROR(check("collision_margin_m", c.collision_margin_m, kMargin));
  CURB_RETURN_IF_ERROR(check("max_extrapolation_s", c.max_extrapolation_s, kExtrapolation));
  return Status::Ok();
}

// Another road user at one time: its box (inflated by the collision margin) and Frenet state.
struct Other {
  std::int64_t id = 0;
  OrientedBox box;
  PreparedBox prepared{OrientedBox{}};
  double radius_m = 0.0;
  double s_m = 0.0, d_m = 0.0, heading_rad = 0.0;
  HalfExtents half{0.0, 0.0};
};

// The others of a scene at the times asked for, computed once per distinct time.
class OthersCache {
 public:
  OthersCache(const Scene& scene, const RoadModel& road, const RuleBasedConfig& config)
      : scene_(scene), road_(road), config_(config) {}

  const std::vector<Other>& At(double t_s) {
    auto it = cache_.find(t_s);
    if (it != cache_.end()) return it->second;
    std::vector<Other> others;
    others.reserve(scene_.objects.size());
    const double m = config_.collision_margin_m;
    for (const AgentState& agent : scene_.objects) {
      const std::optional<AgentState> at = AgentAt(agent, t_s, config_.max_extrapolation_s);
      if (!at) continue;
      Other o;
      o.id = at->id;
      o.box = {at->center_m, at->yaw_rad, at->length_m + 2.0 * m, at->width_m + 2.0 * m};
      o.radius_m = BoundingRadius(o.box.length_m, o.box.width_m);
      o.prepared = PreparedBox(o.box);
      const FrenetAgentState f = ToFrenet(*at, road_);
      o.s_m = f.s_m;
      o.d_m = f.d_m;
      o.heading_rad = f.heading_rad;
      o.half = FrenetHalfExtents(o.box.length_m, o.box.width_m, f.heading_rad);
      others.push_back(o);
    }
    return cache_.emplace(t_s, std::move(others)).first->second;
  }

 private:
  const Scene& scene_;
  const RoadModel& road_;
  const RuleBasedConfig& config_;
  std::unordered_map<double, std::vector<Other>> cache_;
};

Status CheckRoad(const RoadModel& road) {
  if (road.left_edge_frenet().empty() || road.right_edge_frenet().empty()) {
    return FailedPreconditionError("rule-based oracle: the road model has no road edges");
  }
  return Status::Ok();
}

// Beyond this bounding-circle gap, the circle gap stands in for the exact box separation.
constexpr double kExactSeparationRange_m = 3.0;

}  // namespace

void ReadRuleBasedConfig(ConfigReader& reader, RuleBasedConfig& c) {
  for (const char* key : {"time_gap_s", "standstill_distance_m", "time_gap_enforced_from_s", "road_edge_margin_m",
                          "collision_margin_m", "max_extrapolation_s"}) {
    reader.Require(key);
  }
  reader.Get("time_gap_s", c.time_gap_s, kTimeGap.lo, kTimeGap.hi);
  reader.Get("standstill_distance_m", c.standstill_distance_m, kStandstill.lo, kStandstill.hi);
  reader.Get("time_gap_enforced_from_s", c.time_gap_enforced_from_s, kEnforcedFrom.lo, kEnforcedFrom.hi);
  reader.Get("road_edge_margin_m", c.road_edge_margin_m, kMargin.lo, kMargin.hi);
  reader.Get("collision_margin_m", c.collision_margin_m, kMargin.lo, kMargin.hi);
  reader.Get("max_extrapolation_s", c.max_extrapolation_s, kExtrapolation.lo, kExtrapolation.hi);
}

Result<RuleBasedConfig> LoadRuleBasedConfig(const std::string& path) {
  return LoadConfig(path, &ParseRuleBasedConfig);
}

Result<RuleBasedConfig> ParseRuleBasedConfig(const std::string& yaml_text, const std::string& origin) {
  return ParseConfig(yaml_text, origin, &ReadRuleBasedConfig);
}

Result<RuleBasedOracle> RuleBasedOracle::Create(RuleBasedConfig config) {
  CURB_RETURN_IF_ERROR(ValidateConfig(config));
  return RuleBasedOracle(config);
}

Result<std::vector<TrajectoryVerdict>> RuleBasedOracle::Check(const Scene& scene, const RoadModel& road,
                                                             const std::vector<Trajectory>& trajectories,
                                                             const CheckOptions& options) {
  CURB_RETURN_IF_ERROR(ValidateCheckRequest(trajectories));
  CURB_RETURN_IF_ERROR(ValidateScene(scene));
  CURB_RETURN_IF_ERROR(CheckRoad(road));
  const ReferencePath& ref = road.reference();
  const double ego_length = scene.ego.length_m, ego_width = scene.ego.width_m;
  const double ego_radius = BoundingRadius(ego_length, ego_width);
  OthersCache others_at(scene, road, config_);

  return JudgeEach(trajectories, [&](const Trajectory& trajectory) -> Result<TrajectoryVerdict> {
    TrajectoryVerdict verdict;
    double margin = std::numeric_limits<double>::infinity();
    double previous_s = std::numeric_limits<double>::quiet_NaN();  // search hint along the trajectory
    const auto violate = [&](int index, double t_s, ViolationReason reason) {
      if (!verdict.is_valid) return;
      verdict.is_valid = false;
      verdict.first_violation_index = index;
      verdict.first_violation_time_s = t_s;
      verdict.reason = reason;
    };
    for (std::size_t i = 0; i < trajectory.points.size(); ++i) {
      const TrajectoryPoint& p = trajectory.points[i];
      const int index = static_cast<int>(i);
      if (p.t_s < 0.0) {
        violate(index, p.t_s, ViolationReason::kOutsideGrid);
        if (options.stop_at_first_violation) break;
        continue;
      }
      // Road edges, from the footprint corners in Frenet.
      const Vec2 xy(p.x_m, p.y_m);
      const FrenetPoint f = std::isnan(previous_s) ? ref.ToFrenet(xy) : ref.ToFrenet(xy, previous_s);
      previous_s = f.s_m;
      // cos and sin of the heading relative to the road tangent, from the two unit vectors.
      const Vec2 tangent = ref.TangentAt(f.s_m);
      const Vec2 forward(std::cos(p.yaw_rad), std::sin(p.yaw_rad));
      const double ch = tangent.dot(forward);
      const double sh = tangent.x() * forward.y() - tangent.y() * forward.x();
      // The two corners of the left side (b = +w/2) are the leftmost ones for |heading| <
      // pi/2 (and the rightmost ones beyond it): test each against the nearer edge.
      const double side = ch >= 0.0 ? 1.0 : -1.0;
      double edge_clearance = std::numeric_limits<double>::infinity();
      for (const double a : {0.5 * ego_length, -0.5 * ego_length}) {
        const double s_left = f.s_m + a * ch - side * 0.5 * ego_width * sh;
        const double d_left = f.d_m + a * sh + side * 0.5 * ego_width * ch;
        const double s_right = f.s_m + a * ch + side * 0.5 * ego_width * sh;
        const double d_right = f.d_m + a * sh - side * 0.5 * ego_width * ch;
        edge_clearance = std::min({edge_clearance, road.LeftEdgeD(s_left) - d_left, d_right - road.RightEdgeD(s_right)});
      }
      edge_clearance -= config_.road_edge_margin_m;
      const bool off_road = !(edge_clearance >= 0.0);

      // Other vehicles.
      const std::vector<Other>& others = others_at.At(p.t_s);
      const OrientedBox ego_box{xy, p.yaw_rad, ego_length, ego_width};
      std::optional<PreparedBox> ego_prepared;  // built for the first nearby other only
      double collision_clearance = std::numeric_limits<double>::infinity();
      for (const Other& o : others) {
        const double circle_gap = (xy - o.box.center).norm() - ego_radius - o.radius_m;
        if (circle_gap > kExactSeparationRange_m) {
          collision_clearance = std::min(collision_clearance, circle_gap);
          continue;
        }
        if (!ego_prepared) ego_prepared.emplace(ego_box);
        collision_clearance = std::min(collision_clearance, SignedSeparation(*ego_prepared, o.prepared));
      }
      const bool collision = collision_clearance < 0.0;

      // Time gap to the vehicles ahead whose lateral extent overlaps the ego's.
      double gap_clearance = std::numeric_limits<double>::infinity();
      if (p.t_s >= config_.time_gap_enforced_from_s) {
        const HalfExtents ego_half = FrenetHalfExtents(ego_length, ego_width, ch, sh);
        const double required =
            config_.standstill_distance_m + config_.time_gap_s * std::max(0.0, p.speed_mps * ch);
        for (const Other& o : others) {
          if (o.s_m <= f.s_m || std::abs(o.d_m - f.d_m) >= ego_half.across_m + o.half.across_m) continue;
          const double gap = (o.s_m - o.half.along_m) - (f.s_m + ego_half.along_m);
          gap_clearance = std::min(gap_clearance, gap - required);
        }
      }
      const bool time_gap = gap_clearance < 0.0;

      margin = std::min({margin, edge_clearance, collision_clearance, gap_clearance});
      if (off_road) {
        violate(index, p.t_s, ViolationReason::kOffRoad);
      } else if (collision) {
        violate(index, p.t_s, ViolationReason::kCollision);
      } else if (time_gap) {
        violate(index, p.t_s, ViolationReason::kTimeGap);
      }
      if (!verdict.is_valid && options.stop_at_first_violation) break;
    }
    verdict.margin = margin;
    return verdict;
  });
}

Result<DrivableMask> RuleBasedOracle::DrivableArea(const Scene& scene, const RoadModel& road) {
  CURB_RETURN_IF_ERROR(ValidateScene(scene));
  CURB_RETURN_IF_ERROR(CheckRoad(road));
  const ReferencePath& ref = road.reference();
  const GridSpec spec;
  DrivableMask mask = MakeDrivableMask(scene, road, spec, 255);
  const FrenetAgentState ego = ToFrenet(scene.ego, road);
  const double half_length = 0.5 * scene.ego.length_m, half_width = 0.5 * scene.ego.width_m;
  const double required_gap = config_.standstill_distance_m + config_.time_gap_s * std::max(0.0, ego.vs_mps);
  OthersCache others_at(scene, road, config_);

  const int rows = spec.rows, cols = spec.cols;
  const double res = spec.resolution_m;
  // Frenet coordinates of the first and last row of every column; rows in between are
  // interpolated linearly (each column is a straight segment across the road).
  std::vector<double> s_top(cols), d_top(cols), s_bottom(cols), d_bottom(cols), left_limit(cols), right_limit(cols);
  std::vector<double> d_step(cols), s_step(cols);
  for (MaskSlice& slice : mask.slices) {
    const Vec2 origin(slice.origin.x_m, slice.origin.y_m);
    const Vec2 along(std::cos(slice.origin.yaw_rad), std::sin(slice.origin.yaw_rad));
    const Vec2 left(-along.y(), along.x());
    const double s_center = ego.s_m + ego.vs_mps * slice.t_s;  // MaskSliceFrame's centre
    const double d_first = (rows / 2.0 - 0.5) * res, d_last = (rows / 2.0 - rows + 0.5) * res;
    for (int c = 0; c < cols; ++c) {
      const double s_rel = (c + 0.5 - cols / 2.0) * res;
      const FrenetPoint top = ref.ToFrenet(origin + s_rel * along + d_first * left, s_center + s_rel);
      const FrenetPoint bottom = ref.ToFrenet(origin + s_rel * along + d_last * left, s_center + s_rel);
      s_top[c] = top.s_m;
      d_top[c] = top.d_m;
      s_bottom[c] = bottom.s_m;
      d_bottom[c] = bottom.d_m;
      s_step[c] = rows > 1 ? (bottom.s_m - top.s_m) / (rows - 1) : 0.0;
      d_step[c] = rows > 1 ? (bottom.d_m - top.d_m) / (rows - 1) : 0.0;
      const double s_mid = 0.5 * (top.s_m + bottom.s_m);
      left_limit[c] = std::min(road.LeftEdgeD(s_mid - half_length), road.LeftEdgeD(s_mid + half_length)) -
                      half_width - config_.road_edge_margin_m;
      right_limit[c] = std::max(road.RightEdgeD(s_mid - half_length), road.RightEdgeD(s_mid + half_length)) +
                       half_width + config_.road_edge_margin_m;
    }
    std::uint8_t* cells = slice.free_probability.data();
    for (int c = 0; c < cols; ++c) {
      for (int r = 0; r < rows; ++r) {
        const double d = d_top[c] + d_step[c] * r;
        if (!(d <= left_limit[c] && d >= right_limit[c])) cells[r * cols + c] = 0;
      }
    }
    const bool gap_enforced = slice.t_s >= config_.time_gap_enforced_from_s;
    const double s_lo_all = std::min(s_top.front(), s_bottom.front()) - 1.0;
    const double s_hi_all = std::max(s_top.back(), s_bottom.back()) + 1.0;
    for (const Other& o : others_at.At(slice.t_s)) {
      // The ego centre positions this other can constrain: overlap, or closer than the gap behind it.
      const double s_hi = o.s_m + o.half.along_m + half_length;
      const double s_lo = o.s_m - o.half.along_m - half_length - (gap_enforced ? required_gap : 0.0);
      if (s_hi < s_lo_all || s_lo > s_hi_all) continue;
      const double d_reach = o.half.across_m + half_width;
      const double ch = std::cos(o.heading_rad), sh = std::sin(o.heading_rad);
      const double ego_on_u = half_length * std::abs(ch) + half_width * std::abs(sh);
      const double ego_on_v = half_length * std::abs(sh) + half_width * std::abs(ch);
      const double o_half_length = 0.5 * o.box.length_m, o_half_width = 0.5 * o.box.width_m;
      for (int c = 0; c < cols; ++c) {
        if (std::max(s_top[c], s_bottom[c]) < s_lo || std::min(s_top[c], s_bottom[c]) > s_hi) continue;
        for (int r = 0; r < rows; ++r) {
          const double d = d_top[c] + d_step[c] * r;
          const double dd = d - o.d_m;
          if (std::abs(dd) >= d_reach) continue;
          const double s = s_top[c] + s_step[c] * r;
          const double ds = s - o.s_m;
          const bool overlap = std::abs(ds) < half_length + o.half.along_m &&
                               std::abs(ds * ch + dd * sh) < o_half_length + ego_on_u &&
                               std::abs(-ds * sh + dd * ch) < o_half_width + ego_on_v;
          const bool too_close =
              gap_enforced && o.s_m > s && (o.s_m - o.half.along_m) - (s + half_length) < required_gap;
          if (overlap || too_close) cells[r * cols + c] = 0;
        }
      }
    }
  }
  return mask;
}

}  // namespace curb
