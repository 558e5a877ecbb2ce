// `curb stats`: per-window counts (vehicles, frames, demonstrations) and the speed and gap
// distributions of the recordings given with --data, as computed by curb/data/stats.hpp.
#include <cstdio>
#include <exception>
#include <string>
#include <utility>
#include <vector>

#include "args.hpp"
#include "commands.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/data/stats.hpp"

namespace curb::cli {
namespace {

constexpr const char* kUsage =
    "usage: curb stats --data FILE...\n"
    "  --data  NGSIM trajectory files and/or CommonRoad 2020a XML scenarios (one window each)\n";

int Stats(const std::vector<std::string>& argv) {
  const auto args = Args::Parse(argv, {"data"});
  if (!args.ok()) {
    std::fprintf(stderr, "curb stats: %s\n%s", args.status().message().c_str(), kUsage);
    return 2;
  }
  const std::vector<std::string> files = args->List("data");
  if (files.empty()) {
    std::fprintf(stderr, "curb stats: missing required flag --data\n%s", kUsage);
    return 2;
  }
  std::vector<Recording> recordings;
  recordings.reserve(files.size());
  for (const std::string& file : files) {
    auto recording = LoadRecording(file);
    if (!recording.ok()) {
      std::fprintf(stderr, "curb stats: %s\n", recording.status().ToString().c_str());
      return 1;
    }
    recordings.push_back(std::move(*recording));
  }
  const DemonstrationConfig demo_config;
  const StatsTable table = ComputeStatsTable(recordings, demo_config);
  std::printf("demonstrations: ego with >= %.1f s of logged future, grids every %.1f s, neighbours within %.0f m\n",
              demo_config.horizon_s, demo_config.dt_s, demo_config.neighbour_radius_m);
  std::fputs(FormatStatsTable(table).c_str(), stdout);
  return 0;
}

}  // namespace

int RunStats(const std::vector<std::string>& args) {
  try {
    return Stats(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "curb stats: unexpected error: %s\n", e.what());
    return 1;
  }
}

}  // namespace curb::cli
