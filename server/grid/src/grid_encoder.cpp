#include "curb/grid/grid_encoder.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <string>

#include "curb/core/load_config.hpp"

namespace curb::grid {
namespace {

// Fixed-point fraction bits of the marking polylines handed to OpenCV.
constexpr int kShiftBits = 8;
constexpr double kShiftScale = 1 << kShiftBits;
// Polyline points farther than this from the grid (in cells) are clamped before the
// fixed-point conversion so that no coordinate can overflow an int.
constexpr double kMaxPixelCoordinate = 1.0e6;
// Points of a marking closer than this to the straight line through their neighbours are
// dropped before drawing, in cells (vertically; the fixed-point resolution is 1/256 cell).
constexpr double kSimplifyTolerancePx = 1.0 / 32.0;

std::string AgentName(const char* role, std::ptrdiff_t index, const FrenetAgentState& a) {
  std::string name = role;
  if (index >= 0) {
    name.append(1, '[').append(std::to_string(index)).append(1, ']');
  }
  name.append(" (id ").append(std::to_string(a.id)).append(1, ')');
  return name;
}

Status ValidateAgent(const FrenetAgentState& a, const char* role, std::ptrdiff_t index) {
  const struct {
    const char* field;
    double value;
  } fields[] = {{"s_m", a.s_m},           {"d_m", a.d_m},         {"heading_rad", a.heading_rad},
                {"vs_mps", a.vs_mps},     {"vd_mps", a.vd_mps},   {"length_m", a.length_m},
                {"width_m", a.width_m}};
  for (const auto& f : fields) {
    if (!std::isfinite(f.value)) {
      return InvalidArgumentError("grid: " + AgentName(role, index, a) + ": " + f.field + " is not finite (" +
                                  std::to_string(f.value) + ")");
    }
  }
  if (a.length_m <= 0.0 || a.width_m <= 0.0) {
    return InvalidArgumentError("grid: " + AgentName(role, index, a) + ": footprint " + std::to_string(a.length_m) +
                                " x " + std::to_string(a.width_m) + " m must have positive length and width");
  }
  return Status::Ok();
}

// Maps Frenet offsets relative to the ego to continuous pixel coordinates, where integer
// values are cell centres (OpenCV's convention): x along the columns, y along the rows.
struct PixelFrame {
  double inv_res = 2.0;
  double x_centre = 63.5;  // x of s_rel = 0
  double y_centre = 15.5;  // y of d_rel = 0
  double X(double s_rel_m) const { return s_rel_m * inv_res + x_centre; }
  double Y(double d_rel_m) const { return y_centre - d_rel_m * inv_res; }
};

PixelFrame MakeFrame(const GridSpec& spec) {
  return {1.0 / spec.resolution_m, spec.cols * 0.5 - 0.5, spec.rows * 0.5 - 0.5};
}

// Interval [lo, hi) of t with lo_bound <= a * t + b < hi_bound; empty (lo >= hi) when none.
// `a` near zero: the whole line or nothing.
void SlabInterval(double a, double b, double half, double& lo, double& hi) {
  constexpr double kTiny = 1e-12;
  if (std::abs(a) < kTiny) {
    if (b >= -half && b < half) {
      lo = -1e300;
      hi = 1e300;
    } else {
      lo = 1.0;
      hi = 0.0;
    }
    return;
  }
  const double t1 = (-half - b) / a;
  const double t2 = (half - b) / a;
  lo = std::min(t1, t2);
  hi = std::max(t1, t2);
}

// Writes `values[i]` into planes[i] over every cell whose centre lies inside the oriented box
// (centre (cx, cy) in pixels, half-length hl along (ux, uy), half-width hw along (vx, vy)).
// planes are rows x cols, row-major.
void FillBox(double cx, double cy, double ux, double uy, double hl, double hw, int rows, int cols,
             float* const* planes, const float* values, int num_planes) {
  const double vx = -uy;
  const double vy = ux;
  const double ext_x = hl * std::abs(ux) + hw * std::abs(vx);
  const double ext_y = hl * std::abs(uy) + hw * std::abs(vy);
  if (cx + ext_x < -0.5 || cx - ext_x > cols - 0.5 || cy + ext_y < -0.5 || cy - ext_y > rows - 0.5) return;
  const int r0 = static_cast<int>(std::max(0.0, std::ceil(cy - ext_y)));
  const int r1 = static_cast<int>(std::min(rows - 1.0, std::ceil(cy + ext_y) - 1.0));
  for (int r = r0; r <= r1; ++r) {
    const double dy = r - cy;
    // Cell centre (cx + dx, r): |u.(dx, dy)| < hl and |v.(dx, dy)| < hw.
    double lo_u, hi_u, lo_v, hi_v;
    SlabInterval(ux, uy * dy, hl, lo_u, hi_u);
    SlabInterval(vx, vy * dy, hw, lo_v, hi_v);
    const double lo = std::max(lo_u, lo_v) + cx;
    const double hi = std::min(hi_u, hi_v) + cx;
    if (!(lo < hi)) continue;
    const double c0d = std::ceil(std::max(lo, -1.0));
    const double c1d = std::ceil(std::min(hi, static_cast<double>(cols))) - 1.0;
    const int c0 = std::max(0, static_cast<int>(c0d));
    const int c1 = std::min(cols - 1, static_cast<int>(c1d));
    if (c0 > c1) continue;
    const std::size_t offset = static_cast<std::size_t>(r) * cols + c0;
    const int n = c1 - c0 + 1;
    for (int p = 0; p < num_planes; ++p) std::fill_n(planes[p] + offset, n, values[p]);
  }
}

// The footprint of `a` relative to the grid centre (ego_s, ego_d) into the given planes.
void FillAgent(const FrenetAgentState& a, double ego_s_m, double ego_d_m, const PixelFrame& frame,
               const GridSpec& spec, float* const* planes, const float* values, int num_planes) {
  const double cx = frame.X(a.s_m - ego_s_m);
  const double cy = frame.Y(a.d_m - ego_d_m);
  // Heading h relative to the road: direction (cos h, sin h) in (s, d) is (cos h, -sin h) in
  // pixels because rows grow to the right (decreasing d).
  const double ux = std::cos(a.heading_rad);
  const double uy = -std::sin(a.heading_rad);
  FillBox(cx, cy, ux, uy, 0.5 * a.length_m * frame.inv_res, 0.5 * a.width_m * frame.inv_res, spec.rows,
          spec.cols, planes, values, num_planes);
}

}  // namespace

Status GridConfig::Validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    return InvalidArgumentError("grid config: " + field + " " + why);
  };
  if (spec.rows < 2 || spec.rows > 4096 || spec.rows % 2 != 0) return bad("rows", "must be even and in [2, 4096]");
  if (spec.cols < 2 || spec.cols > 4096 || spec.cols % 2 != 0) return bad("cols", "must be even and in [2, 4096]");
  if (!std::isfinite(spec.resolution_m) || spec.resolution_m < 0.01 || spec.resolution_m > 100.0) {
    return bad("resolution_m", "must be in [0.01, 100] m");
  }
  if (!std::isfinite(vs_scale_mps) || vs_scale_mps <= 0.0) return bad("vs_scale_mps", "must be > 0");
  if (!std::isfinite(vd_scale_mps) || vd_scale_mps <= 0.0) return bad("vd_scale_mps", "must be > 0");
  if (!std::isfinite(road_edge_value)) return bad("road_edge_value", "must be finite");
  if (!std::isfinite(divider_value)) return bad("divider_value", "must be finite");
  if (num_slices < 1 || num_slices > 1000) return bad("num_slices", "must be in [1, 1000]");
  if (!std::isfinite(slice_dt_s) || slice_dt_s <= 0.0) return bad("slice_dt_s", "must be > 0");
  if (!std::isfinite(max_extrapolation_s) || max_extrapolation_s < 0.0) {
    return bad("max_extrapolation_s", "must be >= 0");
  }
  return Status::Ok();
}

void ReadGridConfig(ConfigReader& reader, GridConfig& config) {
  reader.Get("rows", config.spec.rows, 2, 4096);
  reader.Get("cols", config.spec.cols, 2, 4096);
  reader.Get("resolution_m", config.spec.resolution_m, 0.01, 100.0);
  reader.Get("vs_scale_mps", config.vs_scale_mps, 1e-3, 1e4);
  reader.Get("vd_scale_mps", config.vd_scale_mps, 1e-3, 1e4);
  reader.Get("road_edge_value", config.road_edge_value, -1e6, 1e6);
  reader.Get("divider_value", config.divider_value, -1e6, 1e6);
  reader.Get("num_slices", config.num_slices, 1, 1000);
  reader.Get("slice_dt_s", config.slice_dt_s, 1e-3, 100.0);
  reader.Get("max_extrapolation_s", config.max_extrapolation_s, 0.0, 100.0);
}

namespace {
// A GridConfig from YAML text holding its keys at the root, read strictly and validated.
Result<GridConfig> ParseGridConfig(const std::string& yaml_text, const std::string& origin) {
  CURB_ASSIGN_OR_RETURN(GridConfig config, ParseConfig(yaml_text, origin, &ReadGridConfig));
  CURB_RETURN_IF_ERROR_CTX(config.Validate(), origin);
  return config;
}
}  // namespace

Result<GridConfig> LoadGridConfig(const std::string& path) { return LoadConfig(path, &ParseGridConfig); }

GridEncoder::GridEncoder() : GridEncoder(GridConfig{}) {}

GridEncoder::GridEncoder(const GridConfig& config)
    : config_(config), plane_(static_cast<std::size_t>(config.spec.rows) * config.spec.cols) {}

Result<GridEncoder> GridEncoder::Create(const GridConfig& config) {
  CURB_RETURN_IF_ERROR(config.Validate());
  return GridEncoder(config);
}

void GridEncoder::DrawMarkings(double ego_s_m, double ego_d_m, const RoadModel& road, float* channel) const {
  const GridSpec& spec = config_.spec;
  const PixelFrame frame = MakeFrame(spec);
  // The window along s, one cell of margin so that lines reach the border cells.
  const double half_s = 0.5 * spec.cols * spec.resolution_m + spec.resolution_m;
  const double s_lo = ego_s_m - half_s;
  const double s_hi = ego_s_m + half_s;
  cv::Mat image(spec.rows, spec.cols, CV_32F, channel);

  // Polylines of one value are collected in a stack buffer and drawn by one cv::polylines
  // call (no allocation per grid; OpenCV's per-call overhead is paid once per batch).
  constexpr int kMaxPoints = 1024;
  constexpr int kMaxLines = 64;
  cv::Point points[kMaxPoints];
  const cv::Point* starts[kMaxLines];
  int counts[kMaxLines];
  int num_points = 0;
  int num_lines = 0;
  double batch_value = 0.0;
  const auto flush = [&] {
    if (num_lines > 0) {
      cv::polylines(image, starts, counts, num_lines, false, cv::Scalar(batch_value), 1, cv::LINE_8, kShiftBits);
    }
    num_points = 0;
    num_lines = 0;
  };
  const auto to_fixed = [](double px) {
    const double v = std::clamp(px, -kMaxPixelCoordinate, kMaxPixelCoordinate) * kShiftScale;
    return static_cast<int>(v >= 0.0 ? v + 0.5 : v - 0.5);
  };

  const auto add = [&](const FrenetPolyline& line, double value) {
    if (line.size() < 2) return;
    if (value != batch_value) flush();
    batch_value = value;
    const auto by_s = [](const FrenetPoint& p, double s) { return p.s_m < s; };
    auto first = std::lower_bound(line.begin(), line.end(), s_lo, by_s);
    auto last = std::lower_bound(first, line.end(), s_hi, by_s);
    // One point beyond each end of the window so the line crosses the border.
    if (first != line.begin()) --first;
    if (last != line.end()) ++last;
    if (last - first < 2) return;
    // Consecutive points that lie on one straight line (within kSimplifyTolerancePx) are
    // merged, so OpenCV draws a few long segments instead of one per metre of road. x grows
    // strictly along the polyline (it is sorted by s).
    const auto emit = [&](double x, double y) {
      if (num_points == kMaxPoints) {
        // Buffer full: draw what there is and continue in a new piece from the last point.
        const cv::Point previous = points[num_points - 1];
        flush();
        starts[0] = points;
        counts[0] = 1;
        points[0] = previous;
        num_points = 1;
        num_lines = 1;
      }
      points[num_points++] = cv::Point(to_fixed(x), to_fixed(y));
      ++counts[num_lines - 1];
    };
    if (num_lines == kMaxLines || kMaxPoints - num_points < 2) flush();
    const int saved_points = num_points;
    const int saved_lines = num_lines;
    starts[num_lines] = points + num_points;
    counts[num_lines] = 0;
    ++num_lines;
    const double top = -0.5;
    const double bottom = spec.rows - 0.5;
    double ax = frame.X(first->s_m - ego_s_m);
    double ay = frame.Y(first->d_m - ego_d_m);
    bool any_above = ay < top, any_below = ay > bottom, any_inside = ay >= top && ay <= bottom;
    bool flushed = false;
    emit(ax, ay);
    double lx = ax, ly = ay;  // last point accepted into the current run
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    for (auto it = first + 1; it != last; ++it) {
      const double x = frame.X(it->s_m - ego_s_m);
      const double y = frame.Y(it->d_m - ego_d_m);
      any_above |= y < top;
      any_below |= y > bottom;
      any_inside |= y >= top && y <= bottom;
      double inv_dx = 1.0 / (x - ax);
      const double slope = (y - ay) * inv_dx;
      if (!(slope >= lo && slope <= hi)) {
        // The run anchor..last cannot reach this point: close it at the last point.
        flushed |= num_points == kMaxPoints;
        emit(lx, ly);
        ax = lx;
        ay = ly;
        lo = -std::numeric_limits<double>::infinity();
        hi = std::numeric_limits<double>::infinity();
        inv_dx = 1.0 / (x - ax);
      }
      lo = std::max(lo, (y - kSimplifyTolerancePx - ay) * inv_dx);
      hi = std::min(hi, (y + kSimplifyTolerancePx - ay) * inv_dx);
      lx = x;
      ly = y;
    }
    emit(lx, ly);
    // Wholly above or below the window: nothing to draw (unless part of it was drawn already
    // because the buffer filled up, which does no harm: OpenCV clips it).
    if (!any_inside && !(any_above && any_below) && !flushed) {
      num_points = saved_points;
      num_lines = saved_lines;
    }
  };

  for (const FrenetPolyline& divider : road.markings_frenet()) add(divider, config_.divider_value);
  flush();
  add(road.left_edge_frenet(), config_.road_edge_value);
  add(road.right_edge_frenet(), config_.road_edge_value);
  flush();
}

Status GridEncoder::EncodeState(const FrenetAgentState& ego, std::span<const FrenetAgentState> others,
                                const RoadModel& road, float* out) const {
  CURB_RETURN_IF_ERROR(ValidateAgent(ego, "ego", -1));
  for (std::size_t i = 0; i < others.size(); ++i) {
    CURB_RETURN_IF_ERROR(ValidateAgent(others[i], "others", static_cast<std::ptrdiff_t>(i)));
  }
  std::memset(out, 0, kNumStateChannels * plane_ * sizeof(float));
  const GridSpec& spec = config_.spec;
  const PixelFrame frame = MakeFrame(spec);
  float* const planes[3] = {out + kOthersOccupancy * plane_, out + kOthersVs * plane_, out + kOthersVd * plane_};
  const float inv_vs = static_cast<float>(1.0 / config_.vs_scale_mps);
  const float inv_vd = static_cast<float>(1.0 / config_.vd_scale_mps);
  for (const FrenetAgentState& a : others) {
    const float values[3] = {1.0f, static_cast<float>(a.vs_mps) * inv_vs, static_cast<float>(a.vd_mps) * inv_vd};
    FillAgent(a, ego.s_m, ego.d_m, frame, spec, planes, values, 3);
  }
  DrawMarkings(ego.s_m, ego.d_m, road, out + kLaneMarkings * plane_);
  return Status::Ok();
}

Status GridEncoder::EncodeAction(const FrenetAgentState& ego, float* out) const {
  CURB_RETURN_IF_ERROR(ValidateAgent(ego, "ego", -1));
  std::memset(out, 0, kNumActionChannels * plane_ * sizeof(float));
  const GridSpec& spec = config_.spec;
  const PixelFrame frame = MakeFrame(spec);
  float* const planes[3] = {out, out + plane_, out + 2 * plane_};
  const float values[3] = {1.0f, static_cast<float>(ego.vs_mps / config_.vs_scale_mps),
                           static_cast<float>(ego.vd_mps / config_.vd_scale_mps)};
  FillAgent(ego, ego.s_m, ego.d_m, frame, spec, planes, values, 3);
  return Status::Ok();
}

Status GridEncoder::Encode(const FrenetAgentState& ego, std::span<const FrenetAgentState> others,
                           const RoadModel& road, float* out) const {
  CURB_RETURN_IF_ERROR(EncodeState(ego, others, road, out));
  return EncodeAction(ego, out + kNumStateChannels * plane_);
}

Status GridEncoder::EncodeSequence(std::span<const FrenetAgentState> ego_per_slice,
                                   std::span<const std::vector<FrenetAgentState>> others_per_slice,
                                   const RoadModel& road, float* out) const {
  const auto n = static_cast<std::size_t>(config_.num_slices);
  if (ego_per_slice.size() != n || others_per_slice.size() != n) {
    return InvalidArgumentError("grid: a sequence needs " + std::to_string(n) + " slices, got " +
                                std::to_string(ego_per_slice.size()) + " ego states and " +
                                std::to_string(others_per_slice.size()) + " sets of others");
  }
  for (std::size_t k = 0; k < n; ++k) {
    CURB_RETURN_IF_ERROR_CTX(Encode(ego_per_slice[k], others_per_slice[k], road, out + k * floats_per_grid()),
                             "slice " + std::to_string(k));
  }
  return Status::Ok();
}

Status GridEncoder::EncodeDemonstration(const Demonstration& demo, const RoadModel& road, float* out) const {
  const auto n = static_cast<std::size_t>(config_.num_slices);
  const std::string where = "demonstration " + demo.window_name + " vehicle " + std::to_string(demo.ego_id) +
                            " frame " + std::to_string(demo.frame);
  if (demo.expert.points.size() != n) {
    return InvalidArgumentError("grid: " + where + ": expert has " + std::to_string(demo.expert.points.size()) +
                                " points, the grid sequence needs " + std::to_string(n));
  }
  AgentState pose = demo.scene.ego;
  pose.future.points.clear();
  for (std::size_t k = 0; k < n; ++k) {
    const TrajectoryPoint& p = demo.expert.points[k];
    const double t_k = static_cast<double>(k) * config_.slice_dt_s;
    if (!(std::abs(p.t_s - t_k) <= 1e-3)) {
      return InvalidArgumentError("grid: " + where + ": expert point " + std::to_string(k) + " is at t = " +
                                  std::to_string(p.t_s) + " s, expected " + std::to_string(t_k) + " s");
    }
    pose.center_m = Vec2(p.x_m, p.y_m);
    pose.yaw_rad = p.yaw_rad;
    pose.velocity_mps = Vec2(std::cos(p.yaw_rad), std::sin(p.yaw_rad)) * p.speed_mps;
    const FrenetAgentState ego = ToFrenet(pose, road);
    const std::vector<FrenetAgentState> others = OthersAt(demo.scene, road, t_k, config_.max_extrapolation_s);
    CURB_RETURN_IF_ERROR_CTX(Encode(ego, others, road, out + k * floats_per_grid()),
                             where + ", slice " + std::to_string(k));
  }
  return Status::Ok();
}

Status GridEncoder::EncodeCandidate(const Scene& scene, const RoadModel& road,
                                    std::span<const FrenetAgentState> ego_per_slice, float* out) const {
  const std::vector<std::vector<FrenetAgentState>> others = OthersAtSlices(scene, road, config_);
  return EncodeSequence(ego_per_slice, others, road, out);
}

std::vector<std::vector<FrenetAgentState>> OthersAtSlices(const Scene& scene, const RoadModel& road,
                                                          const GridConfig& config) {
  std::vector<std::vector<FrenetAgentState>> out;
  out.reserve(static_cast<std::size_t>(std::max(config.num_slices, 0)));
  for (int k = 0; k < config.num_slices; ++k) {
    out.push_back(OthersAt(scene, road, k * config.slice_dt_s, config.max_extrapolation_s));
  }
  return out;
}

Result<std::vector<FrenetAgentState>> EgoAtSlices(const AgentState& ego, const Trajectory& trajectory,
                                                  const RoadModel& road, const GridConfig& config) {
  const auto& pts = trajectory.points;
  if (pts.empty()) return InvalidArgumentError("grid: ego trajectory is empty");
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const TrajectoryPoint& p = pts[i];
    if (!std::isfinite(p.t_s) || !std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad) ||
        !std::isfinite(p.speed_mps)) {
      return InvalidArgumentError("grid: ego trajectory point " + std::to_string(i) + " has a non-finite value");
    }
    if (i > 0 && !(p.t_s > pts[i - 1].t_s)) {
      return InvalidArgumentError("grid: ego trajectory times are not strictly increasing at point " +
                                  std::to_string(i));
    }
  }
  constexpr double kTimeTolerance_s = 1e-6;
  std::vector<FrenetAgentState> out;
  out.reserve(static_cast<std::size_t>(config.num_slices));
  AgentState moving = ego;
  moving.future = trajectory;
  for (int k = 0; k < config.num_slices; ++k) {
    const double t = k * config.slice_dt_s;
    if (t < pts.front().t_s - kTimeTolerance_s || t > pts.back().t_s + kTimeTolerance_s) {
      return OutOfRangeError("grid: ego trajectory covers t = " + std::to_string(pts.front().t_s) + " .. " +
                             std::to_string(pts.back().t_s) + " s, not slice " + std::to_string(k) + " at t = " +
                             std::to_string(t) + " s");
    }
    const std::optional<AgentState> pose = AgentAt(moving, std::max(t, pts.front().t_s), kTimeTolerance_s);
    if (!pose) {
      return InternalError("grid: no ego pose at slice " + std::to_string(k) + " although the trajectory covers it");
    }
    out.push_back(ToFrenet(*pose, road));
  }
  return out;
}

}  // namespace curb::grid
