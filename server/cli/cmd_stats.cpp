// `curb stats`: per-window counts of the recordings given with --data.
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "args.hpp"
#include "commands.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"

namespace curb::cli {
namespace {

constexpr const char* kUsage =
    "usage: curb stats --data FILE...\n"
    "  --data  NGSIM trajectory files and/or CommonRoad 2020a XML scenarios\n";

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
  const DemonstrationConfig demo_config;
  std::printf("%-28s %9s %7s %15s\n", "window", "vehicles", "frames", "demonstrations");
  std::size_t total_vehicles = 0, total_frames = 0, total_demos = 0;
  for (const std::string& file : files) {
    const auto recording = LoadRecording(file);
    if (!recording.ok()) {
      std::fprintf(stderr, "curb stats: %s\n", recording.status().ToString().c_str());
      return 1;
    }
    const std::size_t demos = BuildDemonstrations(*recording, demo_config).size();
    std::printf("%-28s %9zu %7d %15zu\n", recording->window_name.c_str(), recording->tracks.size(),
                recording->num_frames, demos);
    total_vehicles += recording->tracks.size();
    total_frames += static_cast<std::size_t>(recording->num_frames);
    total_demos += demos;
  }
  std::printf("%-28s %9zu %7zu %15zu\n", "total", total_vehicles, total_frames, total_demos);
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
