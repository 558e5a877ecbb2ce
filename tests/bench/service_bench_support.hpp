// Parts of curb_bench_service (service_bench.cpp): statistics, requests, the raw ping-pong, the steps, a backend's run.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/WriteParams.h>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "curb/client/client.hpp"
#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/planner/constraint_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curbd_process.hpp"
#include "latency_stats.hpp"

namespace curb::service_bench {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;
using CheckRequest = curb_msgs::srv::dds_::CheckTrajectories_Request_;
using CheckResponse = curb_msgs::srv::dds_::CheckTrajectories_Response_;
using namespace std::chrono_literals;

constexpr int kCandidates = 91;
constexpr int kSceneCases = 60;  // real NGSIM scenes the requests are built from

double Ms(Clock::duration d);

using curb::bench::Stats;
using curb::bench::Summarise;

// The candidates at the grid slice times: every 5th point of the 0.1 s trajectories.
std::vector<curb::Trajectory> AtSlices(const std::vector<curb::Trajectory>& in);

// A check request as Client::Check builds it (request id of the client's length, a deadline).
CheckRequest MakeRequest(const curb::Scene& scene, const std::vector<curb::Trajectory>& candidates);

// A reply of `n` verdicts as curbd sends it.
CheckResponse MakeResponse(int n);

// What the in-process checks of the scene cases need, built once: each case's road model and
// its candidates at the slice times.
struct PreparedCases {
  std::vector<curb::RoadModel> roads;
  std::vector<std::vector<curb::Trajectory>> sliced;
};

curb::Result<PreparedCases> Prepare(const std::vector<curb::testing::SceneCase>& cases);

// Builds the backend as curbd does (config/curbd.yaml with --backend / --model-dir).
curb::Result<std::unique_ptr<curb::ConstraintOracle>> InProcessBackend(const std::string& backend,
                                                                       const std::string& model_dir);

// ---- raw ping-pong -----------------------------------------------------------------------

class ListenerFn : public fdds::DataReaderListener {
 public:
  explicit ListenerFn(std::function<void(fdds::DataReader*)> fn) : fn_(std::move(fn)) {}
  void on_data_available(fdds::DataReader* r) override { fn_(r); }

 private:
  std::function<void(fdds::DataReader*)> fn_;
};

// The echo (a separate process, as curbd is): replies to every request from its reader's
// listener, correlated like curbd's. With no backend it replies at once with 91 blank verdicts:
// the transport alone. With a backend it first runs that backend's Check on the scene case the
// request was built from (the domain scene, road model and candidates prepared in advance: no
// conversion, no queue, no hand-off) and replies with those verdicts and the call's time in
// compute_time_s: what any service running this backend must at least cost, including what
// the computation does to the caches and cores the transport then uses. Runs until SIGTERM.
[[noreturn]] void RunEcho(int domain, const std::string& backend, const std::string& model_dir);

struct RawResult {
  Stats rtt;
  std::string error;
};

// Starts the echo process: this executable again, with --echo DOMAIN [BACKEND MODEL_DIR].
pid_t StartEcho(const char* self, int domain, const std::string& backend = "", const std::string& model_dir = "");

// A ping-pong client of one echo process: its own participant, the request writer and the
// reply reader, on the echo's domain.
class RawPinger {
 public:
  // Connects and sends round trips until the first reply comes back (both directions
  // discovered, at most 400 tries of 200 ms), then `warm_up` more.
  static curb::Result<std::unique_ptr<RawPinger>> Connect(int domain, const std::vector<CheckRequest>& requests,
                                                          int warm_up);

  ~RawPinger();

  // One round trip of `req`: its wall time minus the reply's compute_time_s (0 from the instant
  // echo), the transport's share. DEADLINE_EXCEEDED when no reply comes within `timeout` (a
  // late reply then does not count for the next round trip).
  curb::Result<double> RoundTripMs(const CheckRequest& req, Clock::duration timeout = 2s);

 private:
  RawPinger() = default;

  std::mutex mu_;
  std::condition_variable cv_;
  int received_ = 0;
  double last_compute_ms_ = 0.0;
  ListenerFn pong_{[this](fdds::DataReader* r) {
    CheckResponse resp;
    fdds::SampleInfo info;
    while (r->take_next_sample(&resp, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mu_);
      ++received_;
      last_compute_ms_ = resp.compute_time_s() * 1e3;
      cv_.notify_all();
    }
  }};
  std::unique_ptr<curb::msgs::Participant> participant_;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

// Stops an echo process.
void StopEcho(pid_t echo);

// n round trips (after 20 warm-up ones) through `echo` (RawPinger::RoundTripMs). Stops the echo.
RawResult RawPingPong(pid_t echo, int domain, const std::vector<CheckRequest>& requests, int n);

// ---- where the service's time goes (one thread, no DDS) --------------------------------------

struct Step {
  const char* name;
  Stats stats;
};

// Times, per request over the scenes, every step a check request takes besides the oracle and
// the transport: the client's conversion and serialization, curbd's deserialization, conversion
// + validation and road model, the reply's conversion and serialization, the client's decoding.
std::vector<Step> ServiceSteps(const std::vector<curb::testing::SceneCase>& cases, int n);

// ---- the reference planner through curbd (service_bench_plan.cpp) -------------------------------

// Scenes of the four held-out windows (05 13 20 27, every 10th frame, taken in turn from each
// window) and their road models.
struct HeldOutScenes {
  std::vector<curb::Scene> scenes;
  std::vector<curb::RoadModel> roads;
};
curb::Result<HeldOutScenes> LoadHeldOutScenes(std::size_t max_scenes);

// FrenetPlanner::Plan (config/planner.yaml: the relaxed fallback) per scene through curbd
// (client::RemoteOracle on `client`) and in-process (`in_process`), alternating which goes
// first; after 3 warm-up scenes. A different choice (candidate, solution or relaxed check) is
// counted, not timed away.
// Then kPacedPlans Plans through curbd at 10 Hz, as a planner calls it (curbd idle between them).
constexpr std::size_t kPacedPlans = 100;
struct PlanTiming {
  Stats remote;      // Plan with RemoteOracle: every Check a round trip to curbd
  Stats in_process;  // the same Plan with the in-process oracle
  Stats remote_paced;  // Plan with RemoteOracle, one every 100 ms
  int relaxed = 0;   // Plans that needed the relaxed check
  int paced_relaxed = 0;
  int choice_mismatches = 0;
  std::string error;
};
PlanTiming TimePlans(const std::shared_ptr<curb::client::Client>& client, curb::ConstraintOracle& in_process,
                     const HeldOutScenes& scenes, std::size_t n);

// ---- curbd ---------------------------------------------------------------------------------

struct BackendResult {
  std::string backend;
  Stats check;            // Client::Check wall time
  Stats check_inproc;     // oracle Check in this process
  Stats check_overhead;   // paired differences
  Stats check_model;      // curbd's backend time, from the reply (compute_time_s)
  Stats check_queue;      // curbd's wait before processing, from the reply (queue_time_s)
  Stats service_overhead; // round trip - curbd's backend time (the verdict's overhead)
  // The raw ping-pong again, its echo running this backend on each request before replying
  // (samples: round trip - the echo's compute time): the transport's share when the server
  // computes what this backend computes, the baseline of the overhead target.
  RawResult raw_matched;
  Stats mask_idle;        // publish -> mask, one scene at a time
  Stats mask_inproc;      // oracle DrivableArea in this process
  Stats mask_loaded;      // publish -> mask of every mask produced under load
  double publish_hz = 0, published_per_s = 0, masks_per_s = 0;
  int scenes_published = 0, masks_produced = 0;
  int verdict_mismatches = 0;
  PlanTiming plan;        // the reference planner through curbd and in-process
  std::string error;
};

// One backend: curbd with it (on `domain`), the in-process oracle and the backend echo (on
// `echo_domain`): the check round trips paired as described in service_bench.cpp, then scene ->
// mask idle and under load. `interleave_echo` false: all curbd requests first, then all echo
// round trips (no other process runs the backend between two of curbd's calls).
BackendResult RunBackend(const char* self, const std::string& backend, const std::string& model_dir, int domain,
                         int echo_domain, const std::vector<curb::testing::SceneCase>& cases,
                         const std::vector<CheckRequest>& wire_requests, int requests, bool interleave_echo);

}  // namespace curb::service_bench
