#include "curb/data/recording.hpp"

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>

#include "readers.hpp"
#include "text_util.hpp"

namespace curb {

using data_internal::ParseDouble;
using data_internal::ParseInteger;

const TrackSample* Track::At(int frame) const {
  if (samples.empty()) return nullptr;
  const long idx = static_cast<long>(frame) - samples.front().frame;
  if (idx < 0 || idx >= static_cast<long>(samples.size())) return nullptr;
  return &samples[idx];
}

const Track* Recording::FindTrack(std::int64_t vehicle_id) const {
  const auto it = std::lower_bound(tracks.begin(), tracks.end(), vehicle_id,
                                   [](const Track& t, std::int64_t id) { return t.vehicle_id < id; });
  return it != tracks.end() && it->vehicle_id == vehicle_id ? &*it : nullptr;
}

AgentState Recording::StateAt(const Track& track, const TrackSample& sample) const {
  AgentState a;
  a.id = track.vehicle_id;
  a.center_m = sample.center_m;
  a.yaw_rad = sample.yaw_rad;
  a.velocity_mps = sample.velocity_mps;
  a.length_m = track.length_m;
  a.width_m = track.width_m;
  a.object_class = track.object_class;
  return a;
}

namespace data_internal {

void ComputeFrenet(Recording& recording) {
  const ReferencePath& path = recording.road.reference();
  for (Track& t : recording.tracks) {
    bool have_hint = false;
    double hint = 0.0;
    for (TrackSample& s : t.samples) {
      const FrenetPoint f = have_hint ? path.ToFrenet(s.center_m, hint) : path.ToFrenet(s.center_m);
      s.s_m = f.s_m;
      s.d_m = f.d_m;
      hint = f.s_m;
      have_hint = true;
    }
  }
}

}  // namespace data_internal

Result<Recording> LoadRecordingFromString(const std::string& content, const std::string& path,
                                          const LoadOptions& options) {
  if (!std::isfinite(options.speed_limit_mps) || options.speed_limit_mps < 0.0) {
    return InvalidArgumentError(path + ": LoadOptions.speed_limit_mps must be finite and >= 0");
  }
  std::size_t i = 0;
  if (content.size() >= 3 && content.compare(0, 3, "\xEF\xBB\xBF") == 0) i = 3;  // UTF-8 BOM
  while (i < content.size() && std::isspace(static_cast<unsigned char>(content[i]))) ++i;
  if (i == content.size()) return InvalidArgumentError(path + ": empty file");
  if (content[i] == '<') return data_internal::ParseCommonRoadXml(content, path, options);
  return data_internal::ParseNgsimText(content, path, options);
}

Result<Recording> LoadRecording(const std::string& path, const LoadOptions& options) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return NotFoundError(path + ": cannot open file");
  const std::streamoff size = in.tellg();
  if (size < 0) return DataLossError(path + ": cannot determine the file size");
  std::string content(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(content.data(), size)) return DataLossError(path + ": read error");
  return LoadRecordingFromString(content, path, options);
}

std::optional<AgentState> MissingEgoAt(const Recording& recording, int frame) {
  if (!recording.missing_ego) return std::nullopt;
  const MissingVehicle& ego = *recording.missing_ego;
  const ReferencePath& path = recording.road.reference();
  const FrenetPoint f0 = path.ToFrenet(ego.center_m);
  const double rel_yaw = WrapAngle(ego.yaw_rad - path.HeadingAt(f0.s_m));
  const double t = frame * recording.dt_s;
  const FrenetPoint f{f0.s_m + ego.speed_mps * std::cos(rel_yaw) * t, f0.d_m};
  AgentState a;
  a.id = -1;
  a.center_m = path.ToCartesian(f);
  a.yaw_rad = WrapAngle(path.HeadingAt(f.s_m) + rel_yaw);
  a.velocity_mps = ego.speed_mps * Vec2(std::cos(a.yaw_rad), std::sin(a.yaw_rad));
  a.length_m = ego.length_m;
  a.width_m = ego.width_m;
  a.object_class = ObjectClass::kCar;
  return a;
}

Result<std::vector<WindowInfo>> LoadWindowsIndex(const std::string& path) {
  static constexpr std::array<const char*, 17> kHeader = {
      "file", "source_xml", "source_blob", "rows", "vehicles", "vehicle_id_min", "vehicle_id_max", "frame_min",
      "frame_max", "duration_s", "veh_per_frame_mean", "veh_at_frame1", "veh_at_last_frame",
      "missing_ego_Lane_ID", "missing_ego_Local_X_ft", "missing_ego_Local_Y_ft", "missing_ego_v_Vel_ftps"};
  std::ifstream in(path);
  if (!in) return NotFoundError(path + ": cannot open file");
  std::vector<WindowInfo> out;
  std::string line;
  std::vector<std::string_view> f;
  int line_no = 0;
  bool header = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (data_internal::Trim(line).empty()) continue;
    data_internal::SplitFields(line, true, f);
    const std::string where = path + ":" + std::to_string(line_no);
    if (f.size() != kHeader.size()) {
      return InvalidArgumentError(where + ": expected " + std::to_string(kHeader.size()) + " columns, found " +
                                  std::to_string(f.size()));
    }
    if (header) {
      for (std::size_t c = 0; c < kHeader.size(); ++c) {
        if (f[c] != kHeader[c]) {
          return InvalidArgumentError(where + ": header column " + std::to_string(c + 1) + " is '" +
                                      std::string(f[c]) + "', expected '" + kHeader[c] + "'");
        }
      }
      header = false;
      continue;
    }
    Status error;
    const auto integer = [&](int c, auto& dst) {
      const auto v = ParseInteger(f[c]);
      if (!v && error.ok()) {
        error = InvalidArgumentError(where + ": field " + kHeader[c] + ": '" + std::string(f[c]) + "' is not an integer");
      }
      if (v) dst = static_cast<std::remove_reference_t<decltype(dst)>>(*v);
    };
    const auto real = [&](int c, double& dst) {
      const auto v = ParseDouble(f[c]);
      if ((!v || !std::isfinite(*v)) && error.ok()) {
        error = InvalidArgumentError(where + ": field " + kHeader[c] + ": '" + std::string(f[c]) + "' is not a finite number");
      }
      if (v) dst = *v;
    };
    WindowInfo w;
    w.file = std::string(f[0]);
    w.source_xml = std::string(f[1]);
    w.source_blob = std::string(f[2]);
    integer(3, w.rows);
    integer(4, w.vehicles);
    integer(5, w.vehicle_id_min);
    integer(6, w.vehicle_id_max);
    integer(7, w.frame_min);
    integer(8, w.frame_max);
    real(9, w.duration_s);
    real(10, w.veh_per_frame_mean);
    integer(11, w.veh_at_frame1);
    integer(12, w.veh_at_last_frame);
    integer(13, w.missing_ego_lane_id);
    real(14, w.missing_ego_local_x_ft);
    real(15, w.missing_ego_local_y_ft);
    real(16, w.missing_ego_speed_ftps);
    if (!error.ok()) return error;
    if (w.file.empty()) return InvalidArgumentError(where + ": field file: empty");
    out.push_back(std::move(w));
  }
  if (header) return InvalidArgumentError(path + ": empty file (no header)");
  return out;
}

}  // namespace curb
