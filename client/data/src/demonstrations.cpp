#include "curb/data/demonstrations.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace curb {
namespace {

constexpr double kEps = 1e-9;

// Frames of logged future needed for the horizon.
int FutureFrames(const Recording& rec, const DemonstrationConfig& config) {
  return static_cast<int>(std::ceil(config.horizon_s / rec.dt_s - kEps));
}

TrajectoryPoint PointOf(const TrackSample& s, double t_s) {
  return {t_s, s.center_m.x(), s.center_m.y(), s.yaw_rad, s.speed_mps};
}

// The track's pose at fractional frame `f` (linear interpolation, shortest-arc yaw).
TrajectoryPoint Interpolate(const Track& track, double f, double t_s) {
  const int lo = static_cast<int>(std::floor(f + kEps));
  const TrackSample* a = track.At(lo);
  const double w = f - lo;
  if (w < kEps) return PointOf(*a, t_s);
  const TrackSample* b = track.At(lo + 1);
  TrajectoryPoint p;
  p.t_s = t_s;
  p.x_m = a->center_m.x() + w * (b->center_m.x() - a->center_m.x());
  p.y_m = a->center_m.y() + w * (b->center_m.y() - a->center_m.y());
  p.yaw_rad = WrapAngle(a->yaw_rad + w * WrapAngle(b->yaw_rad - a->yaw_rad));
  p.speed_mps = a->speed_mps + w * (b->speed_mps - a->speed_mps);
  return p;
}

Scene MakeScene(const Recording& rec, const Track& ego, const TrackSample& ego_sample, int frame,
                const DemonstrationConfig& config, int future_frames) {
  Scene scene;
  scene.stamp_s = frame * rec.dt_s;
  scene.frame_id = "map";
  scene.ego = rec.StateAt(ego, ego_sample);
  scene.road = rec.road.geometry();
  const double r2 = config.neighbour_radius_m * config.neighbour_radius_m;
  for (const Track& other : rec.tracks) {
    if (&other == &ego) continue;
    const TrackSample* s = other.At(frame);
    if (!s || (s->center_m - ego_sample.center_m).squaredNorm() > r2) continue;
    AgentState a = rec.StateAt(other, *s);
    const int last = std::min(other.last_frame(), frame + future_frames);
    a.future.points.reserve(last - frame + 1);
    for (int f = frame; f <= last; ++f) a.future.points.push_back(PointOf(*other.At(f), (f - frame) * rec.dt_s));
    scene.objects.push_back(std::move(a));
  }
  return scene;
}

}  // namespace

Status ValidateDemonstrationConfig(const DemonstrationConfig& config) {
  if (!std::isfinite(config.horizon_s) || !(config.horizon_s > 0.0)) {
    return InvalidArgumentError("DemonstrationConfig.horizon_s must be > 0, got " + std::to_string(config.horizon_s));
  }
  if (!std::isfinite(config.dt_s) || !(config.dt_s > 0.0) || config.dt_s > config.horizon_s + kEps) {
    return InvalidArgumentError("DemonstrationConfig.dt_s must be in (0, horizon_s], got " + std::to_string(config.dt_s));
  }
  if (!std::isfinite(config.neighbour_radius_m) || config.neighbour_radius_m < 0.0) {
    return InvalidArgumentError("DemonstrationConfig.neighbour_radius_m must be >= 0, got " +
                                std::to_string(config.neighbour_radius_m));
  }
  if (config.frame_stride < 1) {
    return InvalidArgumentError("DemonstrationConfig.frame_stride must be >= 1, got " + std::to_string(config.frame_stride));
  }
  return Status::Ok();
}

Result<Scene> SceneAt(const Recording& recording, std::int64_t vehicle_id, int frame,
                      const DemonstrationConfig& config) {
  CURB_RETURN_IF_ERROR(ValidateDemonstrationConfig(config));
  const Track* track = recording.FindTrack(vehicle_id);
  if (!track) {
    return NotFoundError(recording.window_name + ": no vehicle " + std::to_string(vehicle_id));
  }
  const TrackSample* sample = track->At(frame);
  if (!sample) {
    return NotFoundError(recording.window_name + ": vehicle " + std::to_string(vehicle_id) + " has no sample at frame " +
                         std::to_string(frame) + " (it has frames " + std::to_string(track->first_frame()) + ".." +
                         std::to_string(track->last_frame()) + ")");
  }
  return MakeScene(recording, *track, *sample, frame, config, FutureFrames(recording, config));
}

std::size_t CountDemonstrations(const Recording& recording, const DemonstrationConfig& config) {
  if (!ValidateDemonstrationConfig(config).ok()) return 0;
  const int need = FutureFrames(recording, config);
  std::size_t n = 0;
  for (const Track& t : recording.tracks) {
    for (int f = t.first_frame(); f + need <= t.last_frame(); ++f) n += f % config.frame_stride == 0;
  }
  return n;
}

std::vector<Demonstration> BuildDemonstrations(const Recording& recording, const DemonstrationConfig& config) {
  std::vector<Demonstration> out;
  if (!ValidateDemonstrationConfig(config).ok()) return out;
  const int need = FutureFrames(recording, config);
  const int points = static_cast<int>(std::floor(config.horizon_s / config.dt_s + kEps)) + 1;
  out.reserve(CountDemonstrations(recording, config));
  for (const Track& t : recording.tracks) {
    for (int f = t.first_frame(); f + need <= t.last_frame(); ++f) {
      if (f % config.frame_stride != 0) continue;
      Demonstration d;
      d.window_name = recording.window_name;
      d.ego_id = t.vehicle_id;
      d.frame = f;
      d.scene = MakeScene(recording, t, *t.At(f), f, config, need);
      d.expert.points.reserve(points);
      for (int k = 0; k < points; ++k) {
        const double t_s = k * config.dt_s;
        d.expert.points.push_back(Interpolate(t, f + t_s / recording.dt_s, t_s));
      }
      out.push_back(std::move(d));
    }
  }
  return out;
}

std::pair<std::vector<std::string>, std::vector<std::string>> SplitWindows(std::vector<std::string> window_names,
                                                                           double validation_fraction,
                                                                           std::uint64_t seed) {
  std::sort(window_names.begin(), window_names.end());
  window_names.erase(std::unique(window_names.begin(), window_names.end()), window_names.end());
  const std::size_t n = window_names.size();
  std::mt19937_64 rng(seed);
  // Unbiased draw in [0, bound) by rejection (std::uniform_int_distribution is not portable).
  const auto draw = [&rng](std::uint64_t bound) {
    const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % bound;
    std::uint64_t r = rng();
    while (r >= limit) r = rng();
    return r % bound;
  };
  for (std::size_t i = n; i > 1; --i) std::swap(window_names[i - 1], window_names[draw(i)]);
  std::size_t n_val = 0;
  if (n >= 2 && validation_fraction > 0.0) {
    const double f = std::min(validation_fraction, 1.0);
    n_val = std::clamp<std::size_t>(static_cast<std::size_t>(std::llround(f * static_cast<double>(n))), 1, n - 1);
  }
  std::vector<std::string> validation(window_names.begin(), window_names.begin() + n_val);
  std::vector<std::string> train(window_names.begin() + n_val, window_names.end());
  std::sort(train.begin(), train.end());
  std::sort(validation.begin(), validation.end());
  return {std::move(train), std::move(validation)};
}

}  // namespace curb
