#include "curb/road/road_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace curb {
namespace {

constexpr double kDensifyStep = 1.0;
constexpr double kResampleStep = 1.0;

Status CheckFinite(const Polyline& line, const std::string& what) {
  double length_m = 0.0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (!std::isfinite(line[i].x()) || !std::isfinite(line[i].y())) {
      return InvalidArgumentError("RoadModel: " + what + " point " + std::to_string(i) + " is not finite");
    }
    if (i > 0) length_m += (line[i] - line[i - 1]).norm();
  }
  // ToFrenetPolyline cuts every segment into kDensifyStep pieces: a scene from the wire with a
  // 1e146 m segment asked for more pieces than an int holds, one of 1e9 m for a billion.
  if (!(length_m <= kMaxPolylineLengthM)) {
    return InvalidArgumentError("RoadModel: " + what + " is longer than " +
                                std::to_string(static_cast<int>(kMaxPolylineLengthM)) + " m");
  }
  return Status::Ok();
}

bool Covers(const FrenetPolyline& line, double s_m) {
  return !line.empty() && s_m >= line.front().s_m && s_m <= line.back().s_m;
}

}  // namespace

std::optional<double> InterpolateD(const FrenetPolyline& line, double s_m) {
  if (line.empty()) return std::nullopt;
  if (s_m <= line.front().s_m) return line.front().d_m;
  if (s_m >= line.back().s_m) return line.back().d_m;
  const auto it = std::upper_bound(line.begin(), line.end(), s_m,
                                   [](double s, const FrenetPoint& p) { return s < p.s_m; });
  const FrenetPoint& b = *it;
  const FrenetPoint& a = *(it - 1);
  const double ds = b.s_m - a.s_m;
  if (ds <= 0.0) return a.d_m;
  return a.d_m + (b.d_m - a.d_m) * (s_m - a.s_m) / ds;
}

FrenetPolyline ToFrenetPolyline(const ReferencePath& path, const Polyline& line, double step_m) {
  FrenetPolyline dense;
  if (line.empty()) return dense;
  dense.reserve(line.size() * 4);
  double hint = std::numeric_limits<double>::quiet_NaN();
  const auto add = [&](const Vec2& p) {
    const FrenetPoint f = std::isfinite(hint) ? path.ToFrenet(p, hint) : path.ToFrenet(p);
    hint = f.s_m;
    if (dense.empty() || f.s_m > dense.back().s_m + 1e-9) dense.push_back(f);
  };
  add(line.front());
  for (std::size_t i = 1; i < line.size(); ++i) {
    const Vec2 a = line[i - 1];
    const Vec2 b = line[i];
    const int pieces = std::max(1, static_cast<int>(std::ceil((b - a).norm() / kDensifyStep)));
    for (int k = 1; k <= pieces; ++k) add(a + (b - a) * (static_cast<double>(k) / pieces));
  }
  if (dense.size() < 2 || !(step_m > 0.0)) return dense;
  FrenetPolyline out;
  const double s0 = dense.front().s_m;
  const double s1 = dense.back().s_m;
  out.reserve(static_cast<std::size_t>((s1 - s0) / step_m) + 3);
  out.push_back(dense.front());
  std::size_t j = 0;
  for (double s = std::floor(s0 / step_m + 1.0) * step_m; s < s1 - 1e-6; s += step_m) {
    while (j + 2 < dense.size() && dense[j + 1].s_m < s) ++j;
    const FrenetPoint& a = dense[j];
    const FrenetPoint& b = dense[j + 1];
    const double t = (s - a.s_m) / (b.s_m - a.s_m);
    out.push_back({s, a.d_m + t * (b.d_m - a.d_m)});
  }
  out.push_back(dense.back());
  return out;
}

Polyline ToCartesianPolyline(const ReferencePath& path, const FrenetPolyline& line) {
  Polyline out;
  out.reserve(line.size());
  for (const FrenetPoint& f : line) out.push_back(path.ToCartesian(f));
  return out;
}

Result<RoadModel> RoadModel::Create(RoadGeometry geometry, std::vector<Lane> lanes) {
  CURB_RETURN_IF_ERROR(CheckFinite(geometry.reference_line_m, "reference line"));
  CURB_ASSIGN_OR_RETURN_CTX(ReferencePath ref, ReferencePath::Create(geometry.reference_line_m),
                            "RoadModel: reference line");
  if (!std::isfinite(geometry.speed_limit_mps) || geometry.speed_limit_mps < 0.0) {
    return InvalidArgumentError("RoadModel: speed limit must be finite and >= 0");
  }
  RoadModel model;
  model.reference_ = std::move(ref);
  const ReferencePath& path = model.reference_;
  for (std::size_t i = 0; i < geometry.markings.size(); ++i) {
    CURB_RETURN_IF_ERROR(CheckFinite(geometry.markings[i].points_m, "marking " + std::to_string(i)));
    model.markings_frenet_.push_back(ToFrenetPolyline(path, geometry.markings[i].points_m, kResampleStep));
  }
  CURB_RETURN_IF_ERROR(CheckFinite(geometry.left_edge_m, "left edge"));
  CURB_RETURN_IF_ERROR(CheckFinite(geometry.right_edge_m, "right edge"));
  model.left_edge_frenet_ = ToFrenetPolyline(path, geometry.left_edge_m, kResampleStep);
  model.right_edge_frenet_ = ToFrenetPolyline(path, geometry.right_edge_m, kResampleStep);

  model.s_min_m_ = std::numeric_limits<double>::infinity();
  model.s_max_m_ = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const Lane& lane = lanes[i];
    const std::string what = "lane " + std::to_string(i) + " (id " + std::to_string(lane.lane_id) + ")";
    if (lane.left_bound_m.size() < 2 || lane.right_bound_m.size() < 2) {
      return InvalidArgumentError("RoadModel: " + what + " needs a left and a right bound of >= 2 points");
    }
    CURB_RETURN_IF_ERROR(CheckFinite(lane.left_bound_m, what + " left bound"));
    CURB_RETURN_IF_ERROR(CheckFinite(lane.right_bound_m, what + " right bound"));
    CURB_RETURN_IF_ERROR(CheckFinite(lane.center_m, what + " centre"));
    FrenetLane fl;
    fl.lane_id = lane.lane_id;
    fl.left_bound = ToFrenetPolyline(path, lane.left_bound_m, kResampleStep);
    fl.right_bound = ToFrenetPolyline(path, lane.right_bound_m, kResampleStep);
    if (fl.left_bound.size() < 2 || fl.right_bound.size() < 2) {
      return InvalidArgumentError("RoadModel: " + what + " has a bound that does not advance along the reference line");
    }
    fl.s_begin_m = std::max(fl.left_bound.front().s_m, fl.right_bound.front().s_m);
    fl.s_end_m = std::min(fl.left_bound.back().s_m, fl.right_bound.back().s_m);
    if (!(fl.s_end_m > fl.s_begin_m)) {
      return InvalidArgumentError("RoadModel: " + what + " bounds do not overlap along the reference line");
    }
    if (!lane.center_m.empty()) {
      fl.center = ToFrenetPolyline(path, lane.center_m, kResampleStep);
    } else {
      for (const FrenetPoint& l : fl.left_bound) {
        if (l.s_m < fl.s_begin_m || l.s_m > fl.s_end_m) continue;
        fl.center.push_back({l.s_m, 0.5 * (l.d_m + *InterpolateD(fl.right_bound, l.s_m))});
      }
      if (fl.center.empty() || fl.center.front().s_m > fl.s_begin_m) {
        fl.center.insert(fl.center.begin(),
                         {fl.s_begin_m, 0.5 * (*InterpolateD(fl.left_bound, fl.s_begin_m) +
                                               *InterpolateD(fl.right_bound, fl.s_begin_m))});
      }
      if (fl.center.back().s_m < fl.s_end_m) {
        fl.center.push_back({fl.s_end_m, 0.5 * (*InterpolateD(fl.left_bound, fl.s_end_m) +
                                                *InterpolateD(fl.right_bound, fl.s_end_m))});
      }
    }
    model.s_min_m_ = std::min(model.s_min_m_, fl.s_begin_m);
    model.s_max_m_ = std::max(model.s_max_m_, fl.s_end_m);
    model.lanes_frenet_.push_back(std::move(fl));
  }
  if (lanes.empty()) {
    model.s_min_m_ = 0.0;
    model.s_max_m_ = path.length_m();
  }
  model.geometry_ = std::move(geometry);
  model.lanes_ = std::move(lanes);
  return model;
}

double RoadModel::LeftEdgeD(double s_m) const {
  const auto d = InterpolateD(left_edge_frenet_, s_m);
  return d ? *d : std::numeric_limits<double>::infinity();
}

double RoadModel::RightEdgeD(double s_m) const {
  const auto d = InterpolateD(right_edge_frenet_, s_m);
  return d ? *d : -std::numeric_limits<double>::infinity();
}

std::vector<double> RoadModel::LaneCentersD(double s_m) const {
  std::vector<double> centers;
  if (!lanes_frenet_.empty()) {
    const double s = std::clamp(s_m, s_min_m_, s_max_m_);
    for (const FrenetLane& lane : lanes_frenet_) {
      if (s >= lane.s_begin_m && s <= lane.s_end_m) centers.push_back(*InterpolateD(lane.center, s));
    }
  } else {
    std::vector<double> bounds;
    if (!left_edge_frenet_.empty()) bounds.push_back(LeftEdgeD(s_m));
    if (!right_edge_frenet_.empty()) bounds.push_back(RightEdgeD(s_m));
    for (const FrenetPolyline& m : markings_frenet_) {
      if (Covers(m, s_m)) bounds.push_back(*InterpolateD(m, s_m));
    }
    std::sort(bounds.begin(), bounds.end(), std::greater<>());
    for (std::size_t i = 0; i + 1 < bounds.size(); ++i) {
      if (bounds[i] - bounds[i + 1] > 0.5) centers.push_back(0.5 * (bounds[i] + bounds[i + 1]));
    }
  }
  std::sort(centers.begin(), centers.end(), std::greater<>());
  return centers;
}

int RoadModel::LaneIndexAt(double s_m, double d_m) const {
  const std::vector<double> centers = LaneCentersD(s_m);
  int best = -1;
  double best_dist = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < centers.size(); ++i) {
    const double dist = std::abs(centers[i] - d_m);
    if (dist < best_dist) {
      best_dist = dist;
      best = static_cast<int>(i);
    }
  }
  return best;
}

int RoadModel::LaneIdAt(double s_m, double d_m) const {
  if (lanes_frenet_.empty()) return 0;
  const double s = std::clamp(s_m, s_min_m_, s_max_m_);
  int inside = 0;
  double inside_dist = std::numeric_limits<double>::infinity();
  int nearest = 0;
  double nearest_dist = std::numeric_limits<double>::infinity();
  for (const FrenetLane& lane : lanes_frenet_) {
    if (s < lane.s_begin_m || s > lane.s_end_m) continue;
    const double c = *InterpolateD(lane.center, s);
    const double dist = std::abs(c - d_m);
    const double left = *InterpolateD(lane.left_bound, s);
    const double right = *InterpolateD(lane.right_bound, s);
    if (d_m <= left && d_m >= right && dist < inside_dist) {
      inside = lane.lane_id;
      inside_dist = dist;
    }
    if (dist < nearest_dist) {
      nearest = lane.lane_id;
      nearest_dist = dist;
    }
  }
  return inside != 0 ? inside : nearest;
}

}  // namespace curb
