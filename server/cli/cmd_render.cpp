// `curb render`: a picture of the occupancy grid of one demonstration at one time slice.
// The ego is the given vehicle at the given frame; its logged future is the action, so the
// grid at --t is centred on where the vehicle really was t seconds later, with the others
// of the scene at that time.
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "args.hpp"
#include "commands.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/grid/grid_encoder.hpp"
#include "curb/grid/grid_image.hpp"
#include "curb/road/frenet_scene.hpp"

namespace curb::cli {
namespace {

constexpr const char* kUsage =
    "usage: curb render --data FILE --vehicle ID --frame N --out FILE.png [--t SECONDS] [--scale K]\n"
    "  --data     NGSIM trajectory file or CommonRoad 2020a XML scenario\n"
    "  --vehicle  vehicle id (NGSIM Vehicle_ID / CommonRoad obstacle id) used as the ego\n"
    "  --frame    start frame, 0-based within the recording (NGSIM Frame_ID 1 = frame 0)\n"
    "  --t        time slice after the start frame, a multiple of 0.5 s in [0, 5] (default 0)\n"
    "  --scale    pixels per grid cell in the picture, 1..64 (default 4)\n"
    "  --out      PNG file to write\n";

int UsageError(const Status& status) {
  std::fprintf(stderr, "curb render: %s\n%s", status.message().c_str(), kUsage);
  return 2;
}

int Failure(const std::string& message) {
  std::fprintf(stderr, "curb render: %s\n", message.c_str());
  return 1;
}

int Render(const std::vector<std::string>& argv) {
  const auto args = Args::Parse(argv, {"data", "vehicle", "frame", "out", "t", "scale"});
  if (!args.ok()) return UsageError(args.status());
  const auto data = args->Required("data");
  if (!data.ok()) return UsageError(data.status());
  const auto vehicle = args->RequiredInteger("vehicle", std::numeric_limits<long long>::min(),
                                             std::numeric_limits<long long>::max());
  if (!vehicle.ok()) return UsageError(vehicle.status());
  const auto frame = args->RequiredInteger("frame", 0, std::numeric_limits<int>::max());
  if (!frame.ok()) return UsageError(frame.status());
  const auto out = args->Required("out");
  if (!out.ok()) return UsageError(out.status());
  if (out->size() < 5 || out->compare(out->size() - 4, 4, ".png") != 0) {
    return UsageError(InvalidArgumentError("flag --out: '" + *out + "' must name a .png file"));
  }
  const auto scale = args->Integer("scale", 4, 1, grid::kMaxImageScale);
  if (!scale.ok()) return UsageError(scale.status());

  const grid::GridEncoder encoder;
  const grid::GridConfig& config = encoder.config();
  const double horizon_s = (config.num_slices - 1) * config.slice_dt_s;
  const auto t = args->Number("t", 0.0, 0.0, horizon_s);
  if (!t.ok()) return UsageError(t.status());
  const double slices = *t / config.slice_dt_s;
  if (std::abs(slices - std::round(slices)) > 1e-6) {
    char message[128];
    std::snprintf(message, sizeof(message), "flag --t: %g s is not a multiple of %g s", *t, config.slice_dt_s);
    return UsageError(InvalidArgumentError(message));
  }
  const double t_s = std::round(slices) * config.slice_dt_s;

  auto recording = LoadRecording(*data);
  if (!recording.ok()) return Failure(recording.status().ToString());
  const Track* track = recording->FindTrack(*vehicle);
  if (track == nullptr) {
    return Failure("vehicle " + std::to_string(*vehicle) + " is not in " + *data + " (" +
                   std::to_string(recording->tracks.size()) + " vehicles)");
  }
  const int start = static_cast<int>(*frame);
  if (track->At(start) == nullptr) {
    return Failure("frame " + std::to_string(start) + " is outside the track of vehicle " +
                   std::to_string(*vehicle) + " (frames " + std::to_string(track->first_frame()) + ".." +
                   std::to_string(track->last_frame()) + ")");
  }
  const double frames_ahead = t_s / recording->dt_s;
  if (std::abs(frames_ahead - std::round(frames_ahead)) > 1e-6) {
    return Failure("t = " + std::to_string(t_s) + " s is not a whole number of frames of " +
                   std::to_string(recording->dt_s) + " s in " + *data);
  }
  const int target = start + static_cast<int>(std::lround(frames_ahead));
  const TrackSample* sample = track->At(target);
  if (sample == nullptr) {
    return Failure("vehicle " + std::to_string(*vehicle) + " has no logged pose at t = " + std::to_string(t_s) +
                   " s (frame " + std::to_string(target) + "); its track ends at frame " +
                   std::to_string(track->last_frame()));
  }

  DemonstrationConfig demo_config;
  demo_config.horizon_s = horizon_s;
  demo_config.dt_s = config.slice_dt_s;
  const auto scene = SceneAt(*recording, *vehicle, start, demo_config);
  if (!scene.ok()) return Failure(scene.status().ToString());

  const RoadModel& road = recording->road;
  const FrenetAgentState ego = ToFrenet(recording->StateAt(*track, *sample), road);
  const std::vector<FrenetAgentState> others = OthersAt(*scene, road, t_s, config.max_extrapolation_s);
  std::vector<float> grid(encoder.floats_per_grid());
  const Status encoded = encoder.Encode(ego, others, road, grid.data());
  if (!encoded.ok()) return Failure(encoded.ToString());
  const Status written =
      grid::WriteGridPng(grid.data(), config.spec, static_cast<int>(*scale), *out, config.road_edge_value);
  if (!written.ok()) return Failure(written.ToString());

  const std::size_t plane = encoder.floats_per_channel();
  std::size_t occupied = 0;
  std::size_t marked = 0;
  for (std::size_t i = 0; i < plane; ++i) {
    occupied += grid[grid::kOthersOccupancy * plane + i] > 0.5f;
    marked += grid[grid::kLaneMarkings * plane + i] > 0.0f;
  }
  std::printf(
      "wrote %s (%d x %d px): %s vehicle %lld frame %d t = %.1f s; ego s = %.2f m, d = %.2f m, vs = %.2f m/s; "
      "%zu others in the scene, %zu cells occupied by others, %zu marking cells\n",
      out->c_str(), config.spec.cols * static_cast<int>(*scale), config.spec.rows * static_cast<int>(*scale),
      recording->window_name.c_str(), *vehicle, start, t_s, ego.s_m, ego.d_m, ego.vs_mps, others.size(), occupied,
      marked);
  return 0;
}

}  // namespace

int RunRender(const std::vector<std::string>& args) {
  try {
    return Render(args);
  } catch (const std::exception& e) {
    return Failure(std::string("unexpected error: ") + e.what());
  }
}

}  // namespace curb::cli
