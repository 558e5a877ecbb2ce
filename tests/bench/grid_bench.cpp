// curb_bench_grid: how many 7 x 32 x 128 grids one thread encodes per second from the
// demonstrations of the bundled real NGSIM windows, against a baseline measured in the same
// run (memset of the same bytes into the same buffers).
//
// usage: curb_bench_grid [--seconds S] [FILE...]   (default: data/ngsim/us101_crwin_*.csv)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <ctime>
#include <string>
#include <vector>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/grid/grid_encoder.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

// CPU time of the calling thread: on a shared machine the wall clock also counts the time
// other processes hold the core.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// A timed phase: runs `pass` (which processes `items` items) until `min_seconds` of wall time
// have passed; returns items per wall second and per CPU second of this thread.
struct Rate {
  double per_wall_s = 0.0;
  double per_cpu_s = 0.0;
};
template <typename Pass>
Rate Measure(double min_seconds, std::size_t items, Pass&& pass) {
  std::size_t done = 0;
  const auto w0 = Clock::now();
  const double c0 = ThreadCpuSeconds();
  double wall = 0.0;
  do {
    if (!pass()) return {};
    done += items;
    wall = Seconds(w0, Clock::now());
  } while (wall < min_seconds);
  const double cpu = ThreadCpuSeconds() - c0;
  return {done / wall, done / cpu};
}

// The inputs of one demonstration's grids, prepared once (Frenet conversion and OthersAt).
struct Prepared {
  const curb::RoadModel* road = nullptr;
  std::vector<curb::FrenetAgentState> ego;                  // per slice
  std::vector<std::vector<curb::FrenetAgentState>> others;  // per slice
};

}  // namespace

int main(int argc, char** argv) {
  double min_seconds = 3.0;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seconds" && i + 1 < argc) {
      min_seconds = std::atof(argv[++i]);
      if (!(min_seconds > 0.0)) {
        std::fprintf(stderr, "curb_bench_grid: --seconds needs a positive number\n");
        return 2;
      }
    } else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "usage: curb_bench_grid [--seconds S] [FILE...]\n");
      return 2;
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) {
    const std::filesystem::path dir = std::filesystem::path(CURB_SOURCE_DIR) / "data" / "ngsim";
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("us101_crwin_", 0) == 0 && entry.path().extension() == ".csv") files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) {
      std::fprintf(stderr, "curb_bench_grid: no data/ngsim/us101_crwin_*.csv under %s\n", CURB_SOURCE_DIR);
      return 1;
    }
  }

  // Load the windows and cut their demonstrations (not timed as encoding).
  const auto t_load = Clock::now();
  std::vector<curb::Recording> recordings;
  std::vector<std::vector<curb::Demonstration>> demos;
  std::size_t num_demos = 0;
  for (const std::string& f : files) {
    auto rec = curb::LoadRecording(f);
    if (!rec.ok()) {
      std::fprintf(stderr, "curb_bench_grid: %s\n", rec.status().ToString().c_str());
      return 1;
    }
    recordings.push_back(std::move(*rec));
  }
  for (const curb::Recording& rec : recordings) {
    demos.push_back(curb::BuildDemonstrations(rec, curb::DemonstrationConfig{}));
    num_demos += demos.back().size();
  }
  const double load_s = Seconds(t_load, Clock::now());

  const curb::grid::GridEncoder encoder;
  const curb::grid::GridConfig& config = encoder.config();
  const std::size_t grid_floats = encoder.floats_per_grid();
  const int slices = config.num_slices;
  const std::size_t num_grids = num_demos * static_cast<std::size_t>(slices);
  std::printf("curb_bench_grid: %zu windows, %zu demonstrations, %zu grids of %zu bytes (loaded in %.2f s)\n",
              files.size(), num_demos, num_grids, grid_floats * sizeof(float), load_s);
  if (num_demos == 0) {
    std::fprintf(stderr, "curb_bench_grid: no demonstrations\n");
    return 1;
  }

  // Scene preparation: the expert's and the others' Frenet states at every slice.
  const auto t_prep = Clock::now();
  std::vector<Prepared> prepared;
  prepared.reserve(num_demos);
  for (std::size_t w = 0; w < recordings.size(); ++w) {
    for (const curb::Demonstration& d : demos[w]) {
      Prepared p;
      p.road = &recordings[w].road;
      auto ego = curb::grid::EgoAtSlices(d.scene.ego, d.expert, *p.road, config);
      if (!ego.ok()) {
        std::fprintf(stderr, "curb_bench_grid: %s\n", ego.status().ToString().c_str());
        return 1;
      }
      p.ego = std::move(*ego);
      p.others = curb::grid::OthersAtSlices(d.scene, *p.road, config);
      prepared.push_back(std::move(p));
    }
  }
  const double prep_s = Seconds(t_prep, Clock::now());
  std::size_t others_total = 0;
  for (const Prepared& p : prepared)
    for (const auto& o : p.others) others_total += o.size();

  // Output buffers: a batch of 64 grids, reused (as a training loop fills its batches).
  constexpr std::size_t kBatch = 64;
  std::vector<float> batch(kBatch * grid_floats);
  double checksum = 0.0;

  // Encoding from prepared Frenet states: Encode() per slice, and its two parts.
  bool failed = false;
  const auto report_error = [&](const curb::Status& st) {
    std::fprintf(stderr, "curb_bench_grid: %s\n", st.ToString().c_str());
    failed = true;
    return false;
  };
  const auto encode_pass = [&](int part) {
    std::size_t slot = 0;
    for (const Prepared& p : prepared) {
      for (int k = 0; k < slices; ++k) {
        float* out = batch.data() + slot * grid_floats;
        const curb::Status st = part == 0   ? encoder.Encode(p.ego[k], p.others[k], *p.road, out)
                                : part == 1 ? encoder.EncodeState(p.ego[k], p.others[k], *p.road, out)
                                : part == 2 ? encoder.EncodeState(p.ego[k], {}, *p.road, out)
                                            : encoder.EncodeAction(p.ego[k], out);
        if (!st.ok()) return report_error(st);
        if (++slot == kBatch) {
          checksum += batch[5 * 4096 + 15 * 128 + 63];
          slot = 0;
        }
      }
    }
    return true;
  };
  const Rate enc = Measure(min_seconds, num_grids, [&] { return encode_pass(0); });
  const Rate state = Measure(min_seconds / 3, num_grids, [&] { return encode_pass(1); });
  const Rate markings = Measure(min_seconds / 3, num_grids, [&] { return encode_pass(2); });
  const Rate action = Measure(min_seconds / 3, num_grids, [&] { return encode_pass(3); });

  // Baseline: memset of the same bytes into the same buffers.
  const Rate mem = Measure(min_seconds, num_grids, [&] {
    std::size_t slot = 0;
    for (std::size_t g = 0; g < num_grids; ++g) {
      float* out = batch.data() + slot * grid_floats;
      std::memset(out, 0, grid_floats * sizeof(float));
      out[slot] = 1.0f;  // keeps the compiler from dropping the memsets
      if (++slot == kBatch) {
        checksum += batch[63];
        slot = 0;
      }
    }
    return true;
  });

  // End to end: EncodeDemonstration (Frenet conversion + OthersAt + 11 grids) per demonstration.
  std::vector<float> sequence(encoder.floats_per_sequence());
  const Rate e2e = Measure(min_seconds, num_grids, [&] {
    for (std::size_t w = 0; w < recordings.size(); ++w) {
      for (const curb::Demonstration& d : demos[w]) {
        const curb::Status st = encoder.EncodeDemonstration(d, recordings[w].road, sequence.data());
        if (!st.ok()) return report_error(st);
        checksum += sequence[4 * 4096 + 15 * 128 + 63];
      }
    }
    return true;
  });
  if (failed) return 1;

  const auto line = [](const char* what, const Rate& r) {
    std::printf("%-44s %9.0f grids/s wall  %9.0f grids/s CPU  (%.2f us/grid CPU)\n", what, r.per_wall_s, r.per_cpu_s,
                1e6 / r.per_cpu_s);
  };
  std::printf("others per grid (mean): %.1f\n", static_cast<double>(others_total) / num_grids);
  std::printf("scene preparation (EgoAtSlices + OthersAtSlices): %.0f demonstrations/s (%.3f s once)\n",
              num_demos / prep_s, prep_s);
  line("Encode, prepared inputs, 1 thread", enc);
  line("  EncodeState (channels 0-3)", state);
  line("  EncodeState without others (markings)", markings);
  line("  EncodeAction (channels 4-6)", action);
  line("baseline: memset of the same bytes", mem);
  std::printf("%-44s %9.2f (wall)  %9.2f (CPU)\n", "Encode time / memset time", mem.per_wall_s / enc.per_wall_s,
              mem.per_cpu_s / enc.per_cpu_s);
  line("EncodeDemonstration end to end (+OthersAt)", e2e);
  std::printf("target >= 20000 grids/s on one core (Encode): %s\n", enc.per_cpu_s >= 20000.0 ? "met" : "NOT met");
  std::printf("(checksum %.3f)\n", checksum);
  return 0;
}
