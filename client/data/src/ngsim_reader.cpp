// NGSIM trajectory text reader (see the contract in curb/data/recording.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <unordered_map>

#include "curb/core/geometry.hpp"
#include "readers.hpp"
#include "text_util.hpp"

namespace curb::data_internal {
namespace {

constexpr int kColumns = 18;
constexpr double kFrameDt = 0.1;          // NGSIM records at 10 Hz
constexpr double kGlobalTimeTolMs = 5.0;  // Global_Time jitter allowed per frame step
constexpr double kMinHeadingDist = 3.0;   // m of smoothed motion for a valid heading
constexpr int kMaxHeadingSpan = 30;       // frames each side searched for that motion
constexpr double kRoadMargin = 10.0;      // road extends this far beyond the observed vehicles

enum class Kind { kInteger, kReal };
struct Column {
  const char* name;
  Kind kind;
  double min;
  double max;
  bool min_exclusive;
};

constexpr double kInf = std::numeric_limits<double>::infinity();
// The 18 NGSIM columns with their validity ranges (NGSIM units).
constexpr std::array<Column, kColumns> kSchema = {{
    {"Vehicle_ID", Kind::kInteger, 0, 1e15, false},
    {"Frame_ID", Kind::kInteger, 0, 1e9, false},
    {"Total_Frames", Kind::kInteger, 1, 1e9, false},
    {"Global_Time", Kind::kInteger, 0, 1e16, false},
    {"Local_X", Kind::kReal, -kInf, kInf, false},
    {"Local_Y", Kind::kReal, -kInf, kInf, false},
    {"Global_X", Kind::kReal, -kInf, kInf, false},
    {"Global_Y", Kind::kReal, -kInf, kInf, false},
    {"v_Length", Kind::kReal, 0, 300, true},
    {"v_Width", Kind::kReal, 0, 50, true},
    {"v_Class", Kind::kInteger, 1, 3, false},
    {"v_Vel", Kind::kReal, 0, 300, false},
    {"v_Acc", Kind::kReal, -kInf, kInf, false},
    {"Lane_ID", Kind::kInteger, 0, 20, false},
    {"Preceding", Kind::kInteger, 0, 1e15, false},
    {"Following", Kind::kInteger, 0, 1e15, false},
    {"Space_Headway", Kind::kReal, 0, kInf, false},
    {"Time_Headway", Kind::kReal, 0, kInf, false},
}};

struct Row {
  std::int64_t vehicle_id = 0;
  std::int64_t frame_id = 0;
  std::int64_t total_frames = 0;
  std::int64_t global_time_ms = 0;
  double local_x_ft = 0.0;
  double local_y_ft = 0.0;
  double length_ft = 0.0;
  double width_ft = 0.0;
  int v_class = 0;
  double vel_ftps = 0.0;
  int lane_id = 0;
  int line = 0;
};

std::string Where(const std::string& path, int line) { return path + ":" + std::to_string(line); }

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

ObjectClass ClassOf(int v_class) {
  switch (v_class) {
    case 1: return ObjectClass::kMotorcycle;
    case 2: return ObjectClass::kCar;
    case 3: return ObjectClass::kTruck;
    default: return ObjectClass::kUnknown;
  }
}

// Parses and validates one data row.
Status ParseRow(const std::vector<std::string_view>& f, const std::string& path, int line, Row& row) {
  std::array<double, kColumns> v{};
  for (int c = 0; c < kColumns; ++c) {
    const Column& col = kSchema[c];
    const std::string where = Where(path, line) + ": field " + col.name + " (column " + std::to_string(c + 1) + ")";
    if (f[c].empty()) return InvalidArgumentError(where + ": empty");
    if (col.kind == Kind::kInteger) {
      const auto i = ParseInteger(f[c]);
      if (!i) return InvalidArgumentError(where + ": '" + std::string(f[c]) + "' is not an integer");
      v[c] = static_cast<double>(*i);
    } else {
      const auto d = ParseDouble(f[c]);
      if (!d) return InvalidArgumentError(where + ": '" + std::string(f[c]) + "' is not a number");
      if (!std::isfinite(*d)) return InvalidArgumentError(where + ": '" + std::string(f[c]) + "' is not finite");
      v[c] = *d;
    }
    const bool below = col.min_exclusive ? v[c] <= col.min : v[c] < col.min;
    if (below || v[c] > col.max) {
      std::string range = (col.min_exclusive ? "(" : "[") + std::to_string(col.min) + ", " +
                          (std::isinf(col.max) ? std::string("inf") : std::to_string(col.max)) + "]";
      return InvalidArgumentError(where + ": " + std::string(f[c]) + " is outside " + range);
    }
  }
  row.vehicle_id = static_cast<std::int64_t>(v[0]);
  row.frame_id = static_cast<std::int64_t>(v[1]);
  row.total_frames = static_cast<std::int64_t>(v[2]);
  row.global_time_ms = static_cast<std::int64_t>(v[3]);
  row.local_x_ft = v[4];
  row.local_y_ft = v[5];
  row.length_ft = v[8];
  row.width_ft = v[9];
  row.v_class = static_cast<int>(v[10]);
  row.vel_ftps = v[11];
  row.lane_id = static_cast<int>(v[13]);
  row.line = line;
  return Status::Ok();
}

// Builds one track from consecutive rows of one vehicle: unit conversion, smoothing,
// heading, front -> centre.
Track MakeTrack(const std::vector<Row>& rows, const std::vector<int>& idx, std::int64_t id,
                std::int64_t first_frame_id, int half_window) {
  const int n = static_cast<int>(idx.size());
  Track track;
  track.vehicle_id = id;
  track.source_vehicle_id = rows[idx[0]].vehicle_id;
  track.length_m = rows[idx[0]].length_ft * kMetresPerFoot;
  track.width_m = rows[idx[0]].width_ft * kMetresPerFoot;
  track.object_class = ClassOf(rows[idx[0]].v_class);
  std::vector<Vec2> front(n);
  std::vector<double> speed(n);
  for (int i = 0; i < n; ++i) {
    const Row& r = rows[idx[i]];
    front[i] = Vec2(r.local_y_ft * kMetresPerFoot, -r.local_x_ft * kMetresPerFoot);
    speed[i] = r.vel_ftps * kMetresPerFoot;
  }
  const std::vector<Vec2> smooth = CentredMovingAverage(front, half_window);
  const std::vector<double> smooth_speed = CentredMovingAverage(speed, half_window);
  // Heading from the smoothed motion over the smallest centred window of at least
  // +-max(1, half_window) frames in which the vehicle moves kMinHeadingDist (so that slow
  // vehicles do not get the direction of their position noise).
  const int span = std::max(1, half_window);
  std::vector<double> yaw(n, 0.0);
  std::vector<bool> valid(n, false);
  for (int i = 0; i < n; ++i) {
    for (int k = span; k <= kMaxHeadingSpan; ++k) {
      const int a = std::max(0, i - k);
      const int b = std::min(n - 1, i + k);
      const Vec2 delta = smooth[b] - smooth[a];
      if (delta.norm() >= kMinHeadingDist) {
        yaw[i] = std::atan2(delta.y(), delta.x());
        valid[i] = true;
        break;
      }
      if (a == 0 && b == n - 1) break;
    }
  }
  const auto first_valid = std::find(valid.begin(), valid.end(), true);
  if (first_valid != valid.end()) {
    double last = yaw[first_valid - valid.begin()];
    for (int i = 0; i < n; ++i) {
      if (valid[i]) last = yaw[i]; else yaw[i] = last;
    }
  }
  track.samples.resize(n);
  for (int i = 0; i < n; ++i) {
    const Row& r = rows[idx[i]];
    TrackSample& s = track.samples[i];
    s.frame = static_cast<int>(r.frame_id - first_frame_id);
    const Vec2 dir(std::cos(yaw[i]), std::sin(yaw[i]));
    s.center_m = front[i] - 0.5 * track.length_m * dir;
    s.yaw_rad = yaw[i];
    s.speed_mps = smooth_speed[i];
    s.velocity_mps = smooth_speed[i] * dir;
    if (n > 1) {
      const int a = std::max(0, i - 1);
      const int b = std::min(n - 1, i + 1);
      s.accel_mps2 = (smooth_speed[b] - smooth_speed[a]) / ((b - a) * kFrameDt);
    }
    s.lane_id = r.lane_id;
  }
  return track;
}

double Median(std::vector<double> v) {
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + mid));
  return m;
}

// Straight lanes from per-Lane_ID statistics (see recording.hpp).
Result<RoadModel> EstimateRoad(const std::vector<Track>& tracks, const std::string& path, double speed_limit_mps) {
  std::array<std::vector<double>, 7> lateral;  // index = lane id 1..6, positive to the right
  double x_lo = kInf;
  double x_hi = -kInf;
  double aux_lo = kInf;
  double aux_hi = -kInf;
  for (const Track& t : tracks) {
    for (const TrackSample& s : t.samples) {
      x_lo = std::min(x_lo, s.center_m.x() - 0.5 * t.length_m);
      x_hi = std::max(x_hi, s.center_m.x() + 0.5 * t.length_m);
      if (s.lane_id >= 1 && s.lane_id <= 6) lateral[s.lane_id].push_back(-s.center_m.y());
      if (s.lane_id == 6) {
        aux_lo = std::min(aux_lo, s.center_m.x() - 0.5 * t.length_m);
        aux_hi = std::max(aux_hi, s.center_m.x() + 0.5 * t.length_m);
      }
    }
  }
  int last_main = 0;
  for (int k = 1; k <= 5; ++k) {
    if (!lateral[k].empty()) last_main = k;
  }
  const bool has_aux = !lateral[6].empty();
  if (last_main == 0 && !has_aux) {
    return InvalidArgumentError(path + ": no samples in lanes 1..6 (Lane_ID): cannot estimate the lanes");
  }
  const int n_lanes = has_aux ? 6 : last_main;
  std::array<double, 7> center{};
  std::array<bool, 7> known{};
  for (int k = 1; k <= n_lanes; ++k) {
    known[k] = !lateral[k].empty();
    if (known[k]) center[k] = Median(lateral[k]);
  }
  int first_known = 1;
  while (!known[first_known]) ++first_known;
  for (int k = 1; k < first_known; ++k) center[k] = center[first_known] * (k - 0.5) / (first_known - 0.5);
  for (int k = first_known + 1; k <= n_lanes; ++k) {
    if (known[k]) continue;
    int next = k + 1;
    while (!known[next]) ++next;  // n_lanes is known, so this stops
    int prev = k - 1;
    while (!known[prev]) --prev;
    center[k] = center[prev] + (center[next] - center[prev]) * (k - prev) / static_cast<double>(next - prev);
  }
  if (!(center[1] > 0.0)) {
    return InvalidArgumentError(path + ": lane 1 centre lies at Local_X " + std::to_string(center[1] / kMetresPerFoot) +
                                " ft, left of the road's left edge (Local_X = 0)");
  }
  for (int k = 2; k <= n_lanes; ++k) {
    if (!(center[k] > center[k - 1] + 1.0)) {
      return InvalidArgumentError(path + ": lane " + std::to_string(k) + " centre (Local_X median " +
                                  std::to_string(center[k] / kMetresPerFoot) + " ft) is not right of lane " +
                                  std::to_string(k - 1) + " (" + std::to_string(center[k - 1] / kMetresPerFoot) +
                                  " ft): Lane_ID does not number lanes left to right");
    }
  }
  std::array<double, 7> bound{};  // bound[k] = right boundary of lane k, bound[0] = left edge
  for (int k = 1; k < n_lanes; ++k) bound[k] = 0.5 * (center[k] + center[k + 1]);
  bound[n_lanes] = 2.0 * center[n_lanes] - bound[n_lanes - 1];

  x_lo = std::floor(x_lo - kRoadMargin);
  x_hi = std::ceil(x_hi + kRoadMargin);
  aux_lo = std::max(aux_lo, x_lo);
  aux_hi = std::min(aux_hi, x_hi);
  const int n_main = has_aux ? 5 : n_lanes;
  const auto line = [](double a, double b, double right) { return Polyline{Vec2(a, -right), Vec2(b, -right)}; };

  RoadGeometry g;
  // The reference line starts at Local_Y = 0, so s equals Local_Y in metres (also for the
  // margin upstream of it: Frenet s continues below 0 along the straight extension).
  g.reference_line_m = line(x_hi > 1.0 ? 0.0 : x_lo, x_hi, 0.0);
  g.left_edge_m = line(x_lo, x_hi, 0.0);
  g.speed_limit_mps = speed_limit_mps;
  for (int k = 1; k < n_main; ++k) g.markings.push_back({line(x_lo, x_hi, bound[k]), MarkingType::kDashed});
  std::vector<Lane> lanes;
  for (int k = 1; k <= n_main; ++k) {
    Lane lane;
    lane.lane_id = k;
    lane.left_bound_m = line(x_lo, x_hi, bound[k - 1]);
    lane.right_bound_m = line(x_lo, x_hi, bound[k]);
    lane.left_marking = k == 1 ? MarkingType::kRoadEdge : MarkingType::kDashed;
    lane.right_marking = k == n_main && !has_aux ? MarkingType::kRoadEdge : MarkingType::kDashed;
    lanes.push_back(lane);
  }
  if (has_aux && aux_hi - aux_lo > 1.0) {
    g.markings.push_back({line(aux_lo, aux_hi, bound[5]), MarkingType::kDashed});
    Lane lane;
    lane.lane_id = 6;
    lane.left_bound_m = line(aux_lo, aux_hi, bound[5]);
    lane.right_bound_m = line(aux_lo, aux_hi, bound[6]);
    lane.left_marking = MarkingType::kDashed;
    lane.right_marking = MarkingType::kRoadEdge;
    lanes.push_back(lane);
    Polyline edge;
    const auto add = [&edge](double x, double right) {
      const Vec2 p(x, -right);
      if (edge.empty() || (edge.back() - p).norm() > 1e-9) edge.push_back(p);
    };
    add(x_lo, aux_lo > x_lo ? bound[5] : bound[6]);
    add(aux_lo, bound[5]);
    add(aux_lo, bound[6]);
    add(aux_hi, bound[6]);
    add(aux_hi, bound[5]);
    add(x_hi, aux_hi < x_hi ? bound[5] : bound[6]);
    g.right_edge_m = edge;
  } else {
    g.right_edge_m = line(x_lo, x_hi, bound[n_main]);
  }
  CURB_ASSIGN_OR_RETURN_CTX(RoadModel road, RoadModel::Create(std::move(g), std::move(lanes)), path);
  return road;
}

}  // namespace

Result<Recording> ParseNgsimText(const std::string& content, const std::string& path, const LoadOptions& options) {
  if (options.smoothing_half_window < 0 || options.smoothing_half_window > 50) {
    return InvalidArgumentError(path + ": LoadOptions.smoothing_half_window must be in [0, 50], got " +
                                std::to_string(options.smoothing_half_window));
  }
  std::vector<Row> rows;
  rows.reserve(content.size() / 90);
  std::vector<std::string_view> fields;
  fields.reserve(kColumns + 2);
  bool first = true;
  bool comma = false;
  int line_no = 0;
  std::size_t pos = 0;
  const std::string_view text(content);
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (Trim(line).empty()) continue;
    if (line.find('\0') != std::string_view::npos) {
      return InvalidArgumentError(Where(path, line_no) + ": binary data (NUL byte) in a text file");
    }
    if (first) comma = line.find(',') != std::string_view::npos;
    SplitFields(line, comma, fields);
    if (static_cast<int>(fields.size()) != kColumns) {
      return InvalidArgumentError(Where(path, line_no) + ": expected " + std::to_string(kColumns) + " " +
                                  (comma ? "comma" : "whitespace") + "-separated columns, found " +
                                  std::to_string(fields.size()));
    }
    if (first) {
      first = false;
      if (!ParseDouble(fields[0])) {  // a header row
        for (int c = 0; c < kColumns; ++c) {
          if (Lower(fields[c]) != Lower(kSchema[c].name)) {
            return InvalidArgumentError(Where(path, line_no) + ": header column " + std::to_string(c + 1) + " is '" +
                                        std::string(fields[c]) + "', expected '" + kSchema[c].name + "'");
          }
        }
        continue;
      }
    }
    Row row;
    CURB_RETURN_IF_ERROR(ParseRow(fields, path, line_no, row));
    rows.push_back(row);
  }
  if (rows.empty()) return InvalidArgumentError(path + ": no data rows");

  // Group rows by Vehicle_ID in file order.
  std::unordered_map<std::int64_t, std::vector<int>> by_vehicle;
  std::vector<std::int64_t> order;
  std::int64_t max_id = 0;
  std::int64_t min_frame = rows[0].frame_id;
  std::int64_t max_frame = rows[0].frame_id;
  for (int i = 0; i < static_cast<int>(rows.size()); ++i) {
    auto [it, inserted] = by_vehicle.try_emplace(rows[i].vehicle_id);
    if (inserted) order.push_back(rows[i].vehicle_id);
    it->second.push_back(i);
    max_id = std::max(max_id, rows[i].vehicle_id);
    min_frame = std::min(min_frame, rows[i].frame_id);
    max_frame = std::max(max_frame, rows[i].frame_id);
  }
  if (max_frame - min_frame >= 100'000'000) {
    return InvalidArgumentError(path + ": Frame_ID spans " + std::to_string(max_frame - min_frame) + " frames");
  }
  std::int64_t stride = kReusedIdStride;
  while (stride <= max_id) stride *= 10;

  Recording rec;
  for (const std::int64_t vid : order) {
    const std::vector<int>& idx = by_vehicle[vid];
    std::vector<std::vector<int>> pieces(1);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const Row& r = rows[idx[k]];
      if (k > 0) {
        const Row& p = rows[idx[k - 1]];
        if (r.frame_id == p.frame_id) {
          return InvalidArgumentError(Where(path, r.line) + ": field Frame_ID: duplicate row for Vehicle_ID " +
                                      std::to_string(vid) + " at Frame_ID " + std::to_string(r.frame_id) +
                                      " (first at line " + std::to_string(p.line) + ")");
        }
        if (r.frame_id < p.frame_id) {
          return InvalidArgumentError(Where(path, r.line) + ": field Frame_ID: non-monotonic frames for Vehicle_ID " +
                                      std::to_string(vid) + ": " + std::to_string(r.frame_id) + " after " +
                                      std::to_string(p.frame_id) + " (line " + std::to_string(p.line) + ")");
        }
        const double dframes = static_cast<double>(r.frame_id - p.frame_id);
        const double dtime = static_cast<double>(r.global_time_ms - p.global_time_ms);
        if (std::abs(dtime - 100.0 * dframes) > kGlobalTimeTolMs) {
          return InvalidArgumentError(Where(path, r.line) + ": field Global_Time: advances by " +
                                      std::to_string(r.global_time_ms - p.global_time_ms) + " ms over " +
                                      std::to_string(r.frame_id - p.frame_id) + " frame(s) since line " +
                                      std::to_string(p.line) + "; NGSIM is 10 Hz (100 ms per frame)");
        }
        const bool split = r.frame_id != p.frame_id + 1 || r.length_ft != p.length_ft || r.width_ft != p.width_ft ||
                           r.total_frames != p.total_frames;
        if (split) pieces.emplace_back();
      }
      pieces.back().push_back(idx[k]);
    }
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      const std::int64_t id = vid + static_cast<std::int64_t>(k) * stride;
      rec.tracks.push_back(MakeTrack(rows, pieces[k], id, min_frame, options.smoothing_half_window));
    }
  }
  std::sort(rec.tracks.begin(), rec.tracks.end(),
            [](const Track& a, const Track& b) { return a.vehicle_id < b.vehicle_id; });
  rec.source_path = path;
  rec.window_name = FileStem(path);
  rec.format = RecordingFormat::kNgsimText;
  rec.dt_s = kFrameDt;
  rec.num_frames = static_cast<int>(max_frame - min_frame + 1);
  rec.first_file_frame = static_cast<int>(min_frame);
  rec.num_rows = rows.size();
  CURB_ASSIGN_OR_RETURN(rec.road, EstimateRoad(rec.tracks, path, options.speed_limit_mps));
  ComputeFrenet(rec);

  if (options.read_windows_index) {
    const std::string index_path = DirName(path) + "windows.csv";
    if (std::ifstream(index_path).good()) {
      CURB_ASSIGN_OR_RETURN(const std::vector<WindowInfo> windows, LoadWindowsIndex(index_path));
      const std::string name = FileName(path);
      for (const WindowInfo& w : windows) {
        if (w.file != name) continue;
        MissingVehicle ego;
        ego.source = "windows.csv";
        ego.yaw_rad = 0.0;  // the road direction of the NGSIM frame
        ego.center_m = Vec2(w.missing_ego_local_y_ft * kMetresPerFoot - 0.5 * ego.length_m,
                            -w.missing_ego_local_x_ft * kMetresPerFoot);
        ego.speed_mps = w.missing_ego_speed_ftps * kMetresPerFoot;
        ego.lane_id = w.missing_ego_lane_id;
        rec.missing_ego = ego;
      }
    }
  }
  return rec;
}

}  // namespace curb::data_internal
