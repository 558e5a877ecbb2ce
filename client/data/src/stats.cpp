#include "curb/data/stats.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <numeric>

namespace curb {
namespace {

double Quantile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

struct Raw {
  std::vector<double> speeds;
  std::vector<double> gaps;
};

void Collect(const Recording& rec, Raw& raw) {
  struct Entry {
    double s;
    double half_length;
  };
  // Group samples by (frame, lane).
  std::map<std::pair<int, int>, std::vector<Entry>> by_frame_lane;
  for (const Track& t : rec.tracks) {
    for (const TrackSample& s : t.samples) {
      raw.speeds.push_back(s.speed_mps);
      if (s.lane_id != 0) by_frame_lane[{s.frame, s.lane_id}].push_back({s.s_m, 0.5 * t.length_m});
    }
  }
  for (auto& [key, entries] : by_frame_lane) {
    std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.s < b.s; });
    for (std::size_t i = 0; i + 1 < entries.size(); ++i) {
      raw.gaps.push_back((entries[i + 1].s - entries[i + 1].half_length) - (entries[i].s + entries[i].half_length));
    }
  }
}

WindowStats Finish(const std::string& name, std::size_t vehicles, int frames, double duration_s,
                   std::size_t demonstrations, Raw& raw) {
  WindowStats w;
  w.window_name = name;
  w.vehicles = vehicles;
  w.frames = frames;
  w.duration_s = duration_s;
  w.samples = raw.speeds.size();
  w.vehicles_per_frame = frames > 0 ? static_cast<double>(w.samples) / frames : 0.0;
  w.demonstrations = demonstrations;
  w.speed_mps = Summarize(std::move(raw.speeds));
  w.gap_m = Summarize(std::move(raw.gaps));
  return w;
}

}  // namespace

Distribution Summarize(std::vector<double> values) {
  Distribution d;
  if (values.empty()) return d;
  std::sort(values.begin(), values.end());
  d.count = values.size();
  d.min = values.front();
  d.max = values.back();
  d.p5 = Quantile(values, 0.05);
  d.p50 = Quantile(values, 0.50);
  d.p95 = Quantile(values, 0.95);
  d.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(values.size());
  return d;
}

WindowStats ComputeWindowStats(const Recording& recording, const DemonstrationConfig& config) {
  Raw raw;
  Collect(recording, raw);
  return Finish(recording.window_name, recording.tracks.size(), recording.num_frames,
                recording.num_frames * recording.dt_s, CountDemonstrations(recording, config), raw);
}

StatsTable ComputeStatsTable(const std::vector<Recording>& recordings, const DemonstrationConfig& config) {
  StatsTable table;
  Raw all;
  std::size_t vehicles = 0;
  int frames = 0;
  double duration = 0.0;
  std::size_t demos = 0;
  for (const Recording& rec : recordings) {
    Raw raw;
    Collect(rec, raw);
    all.speeds.insert(all.speeds.end(), raw.speeds.begin(), raw.speeds.end());
    all.gaps.insert(all.gaps.end(), raw.gaps.begin(), raw.gaps.end());
    table.windows.push_back(Finish(rec.window_name, rec.tracks.size(), rec.num_frames, rec.num_frames * rec.dt_s,
                                   CountDemonstrations(rec, config), raw));
    vehicles += rec.tracks.size();
    frames += rec.num_frames;
    duration += rec.num_frames * rec.dt_s;
    demos += table.windows.back().demonstrations;
  }
  table.total = Finish("total", vehicles, frames, duration, demos, all);
  return table;
}

std::string FormatStatsTable(const StatsTable& table) {
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-24s %5s %6s %6s %7s %6s %6s | %-41s | %-48s\n", "", "", "", "", "", "veh/", "",
                "speed m/s", "gap to vehicle ahead, same lane, m");
  out += buf;
  std::snprintf(buf, sizeof buf,
                "%-24s %5s %6s %6s %7s %6s %6s | %5s %5s %5s %5s %5s %5s | %6s %6s %5s %5s %6s %6s %5s\n", "window",
                "veh", "frames", "dur_s", "samples", "frame", "demos", "min", "p5", "p50", "p95", "max", "mean", "n",
                "min", "p5", "p50", "p95", "max", "mean");
  out += buf;
  const auto line = [&](const WindowStats& w) {
    const Distribution& v = w.speed_mps;
    const Distribution& g = w.gap_m;
    std::snprintf(buf, sizeof buf,
                  "%-24s %5zu %6d %6.1f %7zu %6.1f %6zu | %5.1f %5.1f %5.1f %5.1f %5.1f %5.1f | %6zu %6.1f %5.1f %5.1f "
                  "%6.1f %6.1f %5.1f\n",
                  w.window_name.c_str(), w.vehicles, w.frames, w.duration_s, w.samples, w.vehicles_per_frame,
                  w.demonstrations, v.min, v.p5, v.p50, v.p95, v.max, v.mean, g.count, g.min, g.p5, g.p50, g.p95, g.max,
                  g.mean);
    out += buf;
  };
  for (const WindowStats& w : table.windows) line(w);
  line(table.total);
  return out;
}

}  // namespace curb
