// curbd service benchmark on loopback (config/fastdds_loopback.xml: UDPv4 on 127.0.0.1).
// Starts curbd once per backend and measures, in one run:
//  1. a raw Fast DDS ping-pong with exactly the service's bytes, topics, types, QoS and
//     transports: the real check request (91 candidates x 11 poses) written on
//     rq/curb/check_trajectoriesRequest, answered from the reader's listener of an echo process
//     with a 91-verdict response on rr/curb/check_trajectoriesReply (no curbd, no conversion, no
//     queue): the transport's floor;
//  2. per backend (rule_based always; learned and learned_dense when --model DIR holds a model,
//     learned_distilled when it also holds distilled.pt):
//     the check round trip as the planner sees it (Client::Check, conversion included) and the
//     service overhead, what the service adds to its backend's computation:
//       service_overhead_i = round_trip_i - compute_time_s_i  (the reply's backend time, measured
//       by curbd around the oracle call alone: transport, conversions and dispatch remain);
//     its ratio (p50 / p50 and p99 / p99) to the raw ping-pong through an echo that runs the
//     same backend on the same scene before replying (minus the echo's compute time), the
//     target's measure; the curbd and echo requests alternate one by one in the same loop. As a
//     cross-check, each request is paired with the same oracle computation in this process (same
//     scene and candidates, the backend built by curb::serving::MakeBackend as curbd builds it, one
//     thread, road model prebuilt; all requests in-process first, then through curbd): the paired difference
//     round_trip_i - in_process_i, which also counts the backend running slower or faster in curbd
//     (another process, cold caches, the bench sharing the 2 cores);
//  3. scene -> drivable area: idle (one scene at a time) and under load (scenes published at
//     twice the in-process mask rate, at most 1 kHz; latest wins): the latency of every mask
//     produced, from the publish time of the scene it answers (matched by stamp), and the
//     sustained mask rate.
// Prints a table and a PASS/FAIL line per target (check p99 <= 15 ms and mask p99 <= 25 ms with
// learned_dense and learned_distilled, overhead <= 1.5x raw ping-pong); --json FILE writes the numbers. Exits non-zero
// only on errors (curbd failing, a request failing, verdicts differing from in-process), never
// on a missed target.
//
//   curb_bench_service [--model models/default] [--requests 1000] [--json out.json] [--domain 140]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/rtps/common/WriteParams.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "curb/client/client.hpp"
#include "curb/serving/backends.hpp"
#include "curb/serving/curbd_config.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curbd_process.hpp"

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;
using CheckRequest = curb_msgs::srv::dds_::CheckTrajectories_Request_;
using CheckResponse = curb_msgs::srv::dds_::CheckTrajectories_Response_;
using namespace std::chrono_literals;

namespace {

constexpr int kCandidates = 91;
constexpr double kCheckP99TargetMs = 15.0;
constexpr double kMaskP99TargetMs = 25.0;
constexpr double kOverheadRatioTarget = 1.5;
constexpr int kSceneCases = 60;  // real NGSIM scenes the requests are built from
// The backends the latency targets are checked for (issue 17: the distilled student too).
constexpr const char* kTargetBackends[] = {"learned_dense", "learned_distilled"};

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

struct Stats {
  double p50_ms = 0, p99_ms = 0, mean_ms = 0, max_ms = 0;
  int n = 0;
};

// p50 = element n/2 of the sorted values, p99 = element floor(0.99 n) (the largest for n < 100).
Stats Summarise(std::vector<double> ms) {
  Stats s;
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  s.n = static_cast<int>(ms.size());
  s.p50_ms = ms[ms.size() / 2];
  s.p99_ms = ms[std::min(ms.size() - 1, static_cast<size_t>(0.99 * ms.size()))];
  double sum = 0;
  for (double v : ms) sum += v;
  s.mean_ms = sum / ms.size();
  s.max_ms = ms.back();
  return s;
}

std::string LoadAverage() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  f >> a >> b >> c;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2f %.2f %.2f", a, b, c);
  return buf;
}

// The candidates at the grid slice times: every 5th point of the 0.1 s trajectories.
std::vector<curb::Trajectory> AtSlices(const std::vector<curb::Trajectory>& in) {
  std::vector<curb::Trajectory> out;
  for (const auto& t : in) {
    curb::Trajectory s;
    for (size_t i = 0; i < t.points.size(); i += 5) s.points.push_back(t.points[i]);
    out.push_back(s);
  }
  return out;
}

// A check request as Client::Check builds it (request id of the client's length, a deadline).
CheckRequest MakeRequest(const curb::Scene& scene, const std::vector<curb::Trajectory>& candidates) {
  CheckRequest req;
  req.request_id("curb_client-1234567.1-123");
  curb::msgs::ToWire(scene, &req.scene());
  curb::msgs::ToWire(candidates, &req.candidates());
  req.deadline(curb::msgs::TimeToWire(1.7e9));
  return req;
}

// A reply of `n` verdicts as curbd sends it.
CheckResponse MakeResponse(int n) {
  CheckResponse resp;
  resp.request_id("curb_client-1234567.1-123");
  curb::msgs::ToWire(curb::Status::Ok(), &resp.status());
  std::vector<curb::TrajectoryVerdict> verdicts(static_cast<size_t>(n));
  curb::msgs::ToWire(verdicts, &resp.verdicts());
  return resp;
}

template <typename PubSubType, typename T>
size_t SerializedBytes(const T& msg) {
  PubSubType type;
  return type.getSerializedSizeProvider(const_cast<T*>(&msg))();
}

// ---- raw ping-pong -----------------------------------------------------------------------

class ListenerFn : public fdds::DataReaderListener {
 public:
  explicit ListenerFn(std::function<void(fdds::DataReader*)> fn) : fn_(std::move(fn)) {}
  void on_data_available(fdds::DataReader* r) override { fn_(r); }

 private:
  std::function<void(fdds::DataReader*)> fn_;
};

curb::msgs::ParticipantOptions RawParticipantOptions(int domain, const char* name) {
  curb::msgs::ParticipantOptions po;
  po.domain_id = domain;
  po.profile_file = curb::testing::LoopbackProfile();
  po.name = name;
  return po;
}

// What the in-process checks of the scene cases need, built once: each case's road model and
// its candidates at the slice times.
struct PreparedCases {
  std::vector<curb::RoadModel> roads;
  std::vector<std::vector<curb::Trajectory>> sliced;
};

curb::Result<PreparedCases> Prepare(const std::vector<curb::testing::SceneCase>& cases) {
  PreparedCases p;
  for (const auto& c : cases) {
    CURB_ASSIGN_OR_RETURN(curb::RoadModel road, curb::RoadModel::Create(c.scene.road));
    p.roads.push_back(std::move(road));
    p.sliced.push_back(AtSlices(c.candidates));
  }
  return p;
}

// The index of the scene case a raw request was built from: the last 3 characters of its id
// (see main), -1 when they are not digits.
int CaseIndexOf(const std::string& request_id) {
  if (request_id.size() < 3) return -1;
  int k = 0;
  for (size_t i = request_id.size() - 3; i < request_id.size(); ++i) {
    if (request_id[i] < '0' || request_id[i] > '9') return -1;
    k = k * 10 + (request_id[i] - '0');
  }
  return k;
}

curb::Result<std::unique_ptr<curb::ConstraintOracle>> InProcessBackend(const std::string& backend,
                                                                       const std::string& model_dir);

// The echo (a separate process, as curbd is): replies to every request from its reader's
// listener, correlated like curbd's. With no backend it replies at once with 91 blank verdicts:
// the transport alone. With a backend it first runs that backend's Check on the scene case the
// request was built from (the domain scene, road model and candidates prepared in advance: no
// conversion, no queue, no hand-off) and replies with those verdicts and the call's time in
// compute_time_s: what any service running this backend must at least cost, including what
// the computation does to the caches and cores the transport then uses. Runs until SIGTERM.
[[noreturn]] void RunEcho(int domain, const std::string& backend, const std::string& model_dir) {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &s, nullptr);
  std::unique_ptr<curb::ConstraintOracle> oracle;
  std::vector<curb::testing::SceneCase> cases;
  PreparedCases prepared;
  if (!backend.empty()) {
    curb::serving::ConfigureServingProcess();
    auto o = InProcessBackend(backend, model_dir);
    auto c = curb::testing::LoadSceneCases(kSceneCases);
    auto p = c.ok() ? Prepare(*c) : curb::Result<PreparedCases>(c.status());
    if (!o.ok() || !p.ok()) {
      std::fprintf(stderr, "bench echo: %s\n", (!o.ok() ? o.status() : p.status()).ToString().c_str());
      _exit(1);
    }
    oracle = std::move(o).value();
    cases = std::move(c).value();
    prepared = std::move(p).value();
  }
  const std::vector<curb::RoadModel>& roads = prepared.roads;
  const std::vector<std::vector<curb::Trajectory>>& sliced = prepared.sliced;
  auto participant = curb::msgs::Participant::Create(RawParticipantOptions(domain, "bench_echo"));
  if (!participant.ok()) _exit(1);
  auto writer = (*participant)->CreateWriter(curb::msgs::Endpoint::kCheckReply);
  if (!writer.ok()) _exit(1);
  fdds::DataWriter* w = *writer;
  CheckResponse reply = MakeResponse(kCandidates);
  CheckRequest req;
  const std::string backend_copy = backend, model_copy = model_dir;
  ListenerFn echo([&](fdds::DataReader* r) {
    fdds::SampleInfo info;
    while (r->take_next_sample(&req, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (oracle) {
        thread_local bool prepared = false;
        if (!prepared) {
          // The listener thread runs the backend: prepare it as curbd prepares its threads.
          curb::serving::CurbdConfig config;
          config.backend = backend_copy;
          config.model_dir = model_copy;
          curb::serving::PrepareBackendThread(config);
          prepared = true;
        }
        const int k = CaseIndexOf(req.request_id());
        if (k < 0 || k >= static_cast<int>(cases.size())) _exit(3);
        const auto t0 = Clock::now();
        auto verdicts = oracle->Check(cases[static_cast<size_t>(k)].scene, roads[static_cast<size_t>(k)],
                                      sliced[static_cast<size_t>(k)], curb::CheckOptions{});
        reply.compute_time_s(std::chrono::duration<double>(Clock::now() - t0).count());
        if (!verdicts.ok()) _exit(4);
        curb::msgs::ToWire(*verdicts, &reply.verdicts());
      }
      rtps::WriteParams wp;
      wp.related_sample_identity(info.sample_identity);
      reply.request_id(req.request_id());
      w->write(&reply, wp);
    }
  });
  auto reader = (*participant)->CreateReader(curb::msgs::Endpoint::kCheckRequest, &echo);
  if (!reader.ok()) _exit(1);
  int sig = 0;
  sigwait(&s, &sig);
  (*participant)->Delete(*reader);
  participant->reset();
  _exit(0);
}

struct RawResult {
  Stats rtt;
  std::string error;
};

// Starts the echo process: this executable again, with --echo DOMAIN [BACKEND MODEL_DIR].
pid_t StartEcho(const char* self, int domain, const std::string& backend = "", const std::string& model_dir = "") {
  const pid_t echo = fork();
  if (echo == 0) {
    const std::string d = std::to_string(domain);
    if (backend.empty()) {
      execl("/proc/self/exe", self, "--echo", d.c_str(), static_cast<char*>(nullptr));
    } else {
      execl("/proc/self/exe", self, "--echo", d.c_str(), backend.c_str(), model_dir.c_str(), static_cast<char*>(nullptr));
    }
    _exit(127);
  }
  return echo;
}

// A ping-pong client of one echo process: its own participant, the request writer and the
// reply reader, on the echo's domain.
class RawPinger {
 public:
  // Connects and sends round trips until the first reply comes back (both directions
  // discovered, at most 400 tries of 200 ms), then `warm_up` more.
  static curb::Result<std::unique_ptr<RawPinger>> Connect(int domain, const std::vector<CheckRequest>& requests,
                                                          int warm_up) {
    std::unique_ptr<RawPinger> p(new RawPinger());
    CURB_ASSIGN_OR_RETURN(p->participant_, curb::msgs::Participant::Create(RawParticipantOptions(domain, "bench_ping")));
    auto writer = p->participant_->CreateWriter(curb::msgs::Endpoint::kCheckRequest);
    auto reader = p->participant_->CreateReader(curb::msgs::Endpoint::kCheckReply, &p->pong_);
    if (!writer.ok() || !reader.ok()) return curb::InternalError("raw ping-pong: cannot create the endpoints");
    p->writer_ = *writer;
    p->reader_ = *reader;
    bool discovered = false;
    for (int i = 0; i < 400 && !discovered; ++i) discovered = p->RoundTripMs(requests[0], 200ms).ok();
    if (!discovered) return curb::UnavailableError("raw ping-pong: no reply from the echo on domain " +
                                                   std::to_string(domain));
    for (int i = 0; i < warm_up; ++i) {
      CURB_RETURN_IF_ERROR(p->RoundTripMs(requests[static_cast<size_t>(i) % requests.size()]).status());
    }
    return p;
  }

  ~RawPinger() {
    if (reader_) participant_->Delete(reader_);
  }

  // One round trip of `req`: its wall time minus the reply's compute_time_s (0 from the instant
  // echo), the transport's share. DEADLINE_EXCEEDED when no reply comes within `timeout` (a
  // late reply then does not count for the next round trip).
  curb::Result<double> RoundTripMs(const CheckRequest& req, Clock::duration timeout = 2s) {
    int target;
    {
      std::lock_guard<std::mutex> lock(mu_);
      target = received_ + 1;
    }
    const auto t0 = Clock::now();
    rtps::WriteParams wp;
    writer_->write(const_cast<CheckRequest*>(&req), wp);
    std::unique_lock<std::mutex> lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] { return received_ >= target; })) {
      received_ = target;
      return curb::DeadlineExceededError("raw ping-pong: no reply");
    }
    return Ms(Clock::now() - t0) - last_compute_ms_;
  }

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
void StopEcho(pid_t echo) {
  kill(echo, SIGTERM);
  int status = 0;
  waitpid(echo, &status, 0);
}

// n round trips (after 20 warm-up ones) through `echo` (RawPinger::RoundTripMs). Stops the echo.
RawResult RawPingPong(pid_t echo, int domain, const std::vector<CheckRequest>& requests, int n) {
  RawResult result;
  {
    auto pinger = RawPinger::Connect(domain, requests, 20);
    std::vector<double> ms;
    if (!pinger.ok()) {
      result.error = pinger.status().ToString();
    } else {
      for (int i = 0; i < n && result.error.empty(); ++i) {
        auto rtt = (*pinger)->RoundTripMs(requests[static_cast<size_t>(i) % requests.size()]);
        if (rtt.ok()) {
          ms.push_back(*rtt);
        } else {
          result.error = rtt.status().ToString();
        }
      }
    }
    result.rtt = Summarise(ms);
  }
  StopEcho(echo);
  return result;
}

// ---- where the service's time goes (one thread, no DDS) --------------------------------------

struct Step {
  const char* name;
  Stats stats;
};

// Times, per request over the scenes, every step a check request takes besides the oracle and
// the transport: the client's conversion and serialization, curbd's deserialization, conversion
// + validation and road model, the reply's conversion and serialization, the client's decoding.
std::vector<Step> ServiceSteps(const std::vector<curb::testing::SceneCase>& cases, int n) {
  std::vector<std::vector<double>> ms(9);
  curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType req_type;
  curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType resp_type;
  std::vector<std::vector<curb::Trajectory>> sliced;
  for (const auto& c : cases) sliced.push_back(AtSlices(c.candidates));
  const std::vector<curb::TrajectoryVerdict> verdicts(kCandidates);
  const curb::msgs::WireLimits limits;
  for (int i = 0; i < n; ++i) {
    const size_t k = static_cast<size_t>(i) % cases.size();
    auto t = Clock::now();
    auto lap = [&](int step) {
      const auto now = Clock::now();
      ms[static_cast<size_t>(step)].push_back(Ms(now - t));
      t = now;
    };
    CheckRequest req;
    req.request_id("curb_client-1234567.1-123");
    curb::msgs::ToWire(cases[k].scene, &req.scene());
    curb::msgs::ToWire(sliced[k], &req.candidates());
    lap(0);
    rtps::SerializedPayload_t payload(req_type.getSerializedSizeProvider(&req)());
    req_type.serialize(&req, &payload);
    lap(1);
    CheckRequest received;
    req_type.deserialize(&payload, &received);
    lap(2);
    curb::Scene scene;
    std::vector<curb::Trajectory> candidates;
    const bool converted = curb::msgs::FromWire(received.scene(), limits, "scene", &scene).ok() &&
                           curb::ValidateScene(scene).ok() &&
                           curb::msgs::FromWire(received.candidates(), limits, "candidates", &candidates).ok();
    lap(3);
    auto road = curb::RoadModel::Create(scene.road);
    lap(4);
    if (!converted || !road.ok()) continue;
    CheckResponse resp;
    resp.request_id(received.request_id());
    curb::msgs::ToWire(verdicts, &resp.verdicts());
    curb::msgs::ToWire(curb::Status::Ok(), &resp.status());
    lap(5);
    rtps::SerializedPayload_t reply_payload(resp_type.getSerializedSizeProvider(&resp)());
    resp_type.serialize(&resp, &reply_payload);
    lap(6);
    CheckResponse back;
    resp_type.deserialize(&reply_payload, &back);
    lap(7);
    std::vector<curb::TrajectoryVerdict> decoded;
    (void)curb::msgs::FromWire(back.verdicts(), "verdicts", &decoded);
    lap(8);
  }
  const char* names[9] = {"client: domain -> wire (scene + candidates)",
                          "client: serialize request (CDR)",
                          "curbd: deserialize request (CDR)",
                          "curbd: wire -> domain + validation",
                          "curbd: road model (RoadModel::Create)",
                          "curbd: verdicts -> wire",
                          "curbd: serialize reply (CDR)",
                          "client: deserialize reply (CDR)",
                          "client: wire -> verdicts"};
  std::vector<Step> steps;
  for (size_t i = 0; i < ms.size(); ++i) steps.push_back({names[i], Summarise(ms[i])});
  return steps;
}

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
  std::string error;
};

// Builds the backend as curbd does (config/curbd.yaml with --backend / --model-dir).
curb::Result<std::unique_ptr<curb::ConstraintOracle>> InProcessBackend(const std::string& backend,
                                                                       const std::string& model_dir) {
  const std::string src = CURB_SOURCE_DIR;
  CURB_ASSIGN_OR_RETURN(curb::serving::CurbdConfig config, curb::serving::LoadCurbdConfig(src + "/config/curbd.yaml"));
  config.backend = backend;
  config.model_dir = model_dir;
  if (std::filesystem::path(config.rule_based_config).is_relative()) {
    config.rule_based_config = src + "/" + config.rule_based_config;
  }
  curb::serving::ConfigureBackendProcess(config);  // as curbd does
  CURB_ASSIGN_OR_RETURN(auto oracle, curb::serving::MakeBackend(config));
  curb::serving::PrepareBackendThread(config);  // as curbd's threads do (this thread runs the oracle)
  return oracle;
}

BackendResult RunBackend(const char* self, const std::string& backend, const std::string& model_dir, int domain,
                         int echo_domain, const std::vector<curb::testing::SceneCase>& cases,
                         const std::vector<CheckRequest>& wire_requests, int requests) {
  BackendResult r;
  r.backend = backend;
  auto oracle = InProcessBackend(backend, model_dir);
  if (!oracle.ok()) {
    r.error = "in-process backend: " + oracle.status().ToString();
    return r;
  }
  auto prepared = Prepare(cases);
  if (!prepared.ok()) {
    r.error = prepared.status().ToString();
    return r;
  }
  const std::vector<curb::RoadModel>& roads = prepared->roads;
  const std::vector<std::vector<curb::Trajectory>>& sliced = prepared->sliced;
  std::vector<std::string> extra = {"--backend", backend};
  if (backend != "rule_based") extra.insert(extra.end(), {"--model-dir", model_dir});
  auto server = curb::testing::CurbdProcess::Start(domain, "config/curbd.yaml", extra);
  if (!server.ok()) {
    r.error = server.status().ToString();
    return r;
  }
  curb::client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = curb::testing::LoopbackProfile();
  auto client = curb::client::Client::Create(o);
  if (!client.ok()) {
    r.error = client.status().ToString();
    return r;
  }
  bool up = false;
  for (int i = 0; i < 60 && !up && server->Running(); ++i) up = (*client)->WaitForServer(1s).ok();
  if (!up) {
    r.error = "curbd did not come up: " + server->Log();
    return r;
  }

  // 1. check round trip, paired with the in-process computation of the same request: all
  // requests in-process first (in-process computations between the requests would let the
  // cores fall asleep before each request, which the ping-pongs never see), then the same
  // requests through curbd and through the backend echo, interleaved one by one (which of the
  // two goes first alternates): both see the same host, so that drift of the host's speed
  // during the run does not enter the ratio. `requests` pairs after 3 warm-up requests.
  const int total = requests + 3;
  std::vector<double> rtt, inproc, overhead, model, queue, service;
  std::vector<double> local_ms;
  std::vector<std::vector<curb::TrajectoryVerdict>> local_verdicts;
  for (int i = 0; i < total; ++i) {
    const size_t k = static_cast<size_t>(i) % cases.size();
    const auto t0 = Clock::now();
    auto local = (*oracle)->Check(cases[k].scene, roads[k], sliced[k], curb::CheckOptions{});
    local_ms.push_back(Ms(Clock::now() - t0));
    if (!local.ok()) {
      r.error = "in-process check: " + local.status().ToString();
      return r;
    }
    local_verdicts.push_back(std::move(local).value());
  }
  // The baseline: an echo process running this backend, up at the same time as curbd.
  const pid_t echo = StartEcho(self, echo_domain, backend, model_dir);
  auto pinger = RawPinger::Connect(echo_domain, wire_requests, 20);
  if (!pinger.ok()) {
    StopEcho(echo);
    r.error = "backend echo: " + pinger.status().ToString();
    return r;
  }

  std::vector<double> raw_ms;
  for (int i = 0; i < total; ++i) {
    const size_t k = static_cast<size_t>(i) % cases.size();
    curb::Result<double> raw = 0.0;
    if (i % 2 == 1) raw = (*pinger)->RoundTripMs(wire_requests[k]);
    const auto t1 = Clock::now();
    auto reply = (*client)->Check(cases[k].scene, sliced[k], 5s);
    const double ms = Ms(Clock::now() - t1);
    if (i % 2 == 0) raw = (*pinger)->RoundTripMs(wire_requests[k]);
    if (!reply.ok()) {
      r.error = "check: " + reply.status().ToString();
      break;
    }
    if (!raw.ok()) {
      r.raw_matched.error = raw.status().ToString();
      break;
    }
    const auto& local = local_verdicts[static_cast<size_t>(i)];
    for (size_t j = 0; j < local.size() && j < reply->verdicts.size(); ++j) {
      if (local[j].is_valid != reply->verdicts[j].is_valid ||
          local[j].first_violation_index != reply->verdicts[j].first_violation_index) {
        ++r.verdict_mismatches;
        break;
      }
    }
    if (i < 3) continue;  // warm-up
    raw_ms.push_back(*raw);
    rtt.push_back(ms);
    inproc.push_back(local_ms[static_cast<size_t>(i)]);
    overhead.push_back(ms - inproc.back());
    model.push_back(reply->compute_time_s * 1e3);
    queue.push_back(reply->queue_time_s * 1e3);
    service.push_back(ms - model.back());
  }
  r.check = Summarise(rtt);
  r.check_inproc = Summarise(inproc);
  r.check_overhead = Summarise(overhead);
  r.check_model = Summarise(model);
  r.check_queue = Summarise(queue);
  r.service_overhead = Summarise(service);
  r.raw_matched.rtt = Summarise(raw_ms);
  pinger->reset();
  StopEcho(echo);
  if (r.verdict_mismatches > 0 && r.error.empty()) {
    r.error = std::to_string(r.verdict_mismatches) + " requests with verdicts different from in-process";
  }

  // 2. scene -> mask. Every published scene gets a unique stamp (the oracles copy it into the
  // mask and use only relative times), so each mask names the scene it answers.
  constexpr double kStampBase = 1.0e6;
  std::mutex mu;
  std::condition_variable cv;
  std::vector<Clock::time_point> published_at;  // by scene index
  std::vector<std::pair<long, Clock::time_point>> received;  // (scene index, receive time)
  auto sub = (*client)->SubscribeDrivableArea([&](const curb::DrivableMask& m) {
    const auto now = Clock::now();
    const long index = std::lround(m.stamp_s - kStampBase);
    std::lock_guard<std::mutex> lock(mu);
    if (index >= 0) received.emplace_back(index, now);
    cv.notify_all();
  });
  if (!sub.ok()) {
    r.error = sub.status().ToString();
    return r;
  }
  auto publish = [&](size_t case_index) -> curb::Status {
    curb::Scene scene = cases[case_index].scene;
    std::lock_guard<std::mutex> lock(mu);
    scene.stamp_s = kStampBase + static_cast<double>(published_at.size());
    published_at.push_back(Clock::now());
    return (*client)->PublishScene(scene);
  };
  // 2a. idle: one scene at a time, paired with the in-process DrivableArea of the same scene.
  std::vector<double> idle, mask_inproc;
  const auto mask_budget_end = Clock::now() + 15s;
  for (int i = 0; i < std::min(100, requests) && Clock::now() < mask_budget_end; ++i) {
    const size_t k = static_cast<size_t>(i) % cases.size();
    const auto t0 = Clock::now();
    auto local = (*oracle)->DrivableArea(cases[k].scene, roads[k]);
    mask_inproc.push_back(Ms(Clock::now() - t0));
    if (!local.ok()) {
      r.error = "drivable area: " + local.status().ToString();
      break;
    }
    long index;
    {
      std::lock_guard<std::mutex> lock(mu);
      index = static_cast<long>(published_at.size());
    }
    if (auto st = publish(k); !st.ok()) {
      r.error = st.ToString();
      break;
    }
    std::unique_lock<std::mutex> lock(mu);
    if (!cv.wait_for(lock, 5s, [&] { return !received.empty() && received.back().first == index; })) {
      r.error = "no drivable area within 5 s for a published scene";
      break;
    }
    idle.push_back(Ms(received.back().second - published_at[static_cast<size_t>(index)]));
  }
  r.mask_idle = Summarise(idle);
  r.mask_inproc = Summarise(mask_inproc);

  // 2b. under load: publish at twice the in-process mask rate (at most 1 kHz) for 5 s.
  const double compute_ms = std::max(r.mask_inproc.p50_ms, 0.5);
  r.publish_hz = std::min(1000.0, 2.0 * 1000.0 / compute_ms);
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / r.publish_hz));
  size_t first_loaded, received_before;
  {
    std::lock_guard<std::mutex> lock(mu);
    first_loaded = published_at.size();
    received_before = received.size();
  }
  const auto load_start = Clock::now();
  auto next = load_start;
  int published = 0;
  while (Clock::now() - load_start < 5s && r.error.empty()) {
    if (auto st = publish(static_cast<size_t>(published) % cases.size()); !st.ok()) {
      r.error = st.ToString();
      break;
    }
    ++published;
    next += period;
    std::this_thread::sleep_until(next);
  }
  const double load_s = std::chrono::duration<double>(Clock::now() - load_start).count();
  // The last scene is answered within a few compute times.
  {
    std::unique_lock<std::mutex> lock(mu);
    const long last = static_cast<long>(published_at.size()) - 1;
    cv.wait_for(lock, 5s, [&] { return !received.empty() && received.back().first == last; });
  }
  std::vector<double> loaded;
  int produced_in_window = 0;
  {
    std::lock_guard<std::mutex> lock(mu);
    for (size_t i = received_before; i < received.size(); ++i) {
      const auto [index, at] = received[i];
      if (index < static_cast<long>(first_loaded) || index >= static_cast<long>(published_at.size())) continue;
      loaded.push_back(Ms(at - published_at[static_cast<size_t>(index)]));
      if (at - load_start <= std::chrono::duration<double>(load_s)) ++produced_in_window;
    }
  }
  r.mask_loaded = Summarise(loaded);
  r.scenes_published = published;
  r.masks_produced = static_cast<int>(loaded.size());
  r.published_per_s = published / load_s;
  r.masks_per_s = produced_in_window / load_s;
  (*client)->Unsubscribe(*sub);
  client->reset();
  const int code = server->Stop(SIGTERM);
  if (code != 0 && r.error.empty()) r.error = "curbd exited with " + std::to_string(code) + ": " + server->Log();
  return r;
}

void PrintStats(const char* name, const Stats& s) {
  std::printf("  %-52s p50 %8.3f ms  p99 %8.3f ms  mean %8.3f ms  max %8.3f ms  (n = %d)\n", name, s.p50_ms,
              s.p99_ms, s.mean_ms, s.max_ms, s.n);
}

std::string JsonStats(const Stats& s) {
  std::ostringstream j;
  j << "{\"p50_ms\": " << s.p50_ms << ", \"p99_ms\": " << s.p99_ms << ", \"mean_ms\": " << s.mean_ms
    << ", \"max_ms\": " << s.max_ms << ", \"n\": " << s.n << "}";
  return j.str();
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

struct Verdict {
  std::string target, backend, measured;
  bool measured_ok = false;  // the number exists
  bool pass = false;
};

}  // namespace

int main(int argc, char** argv) {
  std::string model_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  std::string json;
  // 1000: the p99 is then the 11th largest of the samples, not the 4th (the VM's sporadic
  // multi-millisecond stalls decided the p99s of 300)
  int requests = 1000;
  int domain = 140;
  std::string only;  // comma-separated backends; "" = all available
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model" && i + 1 < argc) model_dir = argv[++i];
    else if (a == "--json" && i + 1 < argc) json = argv[++i];
    else if (a == "--requests" && i + 1 < argc) requests = std::max(10, std::atoi(argv[++i]));
    else if (a == "--domain" && i + 1 < argc) domain = std::atoi(argv[++i]);
    else if (a == "--backends" && i + 1 < argc) only = argv[++i];
    else if (a == "--echo" && i + 1 < argc) {  // the ping-pong's echo process
      RunEcho(std::atoi(argv[i + 1]), i + 3 < argc ? argv[i + 2] : "", i + 3 < argc ? argv[i + 3] : "");
    }
    else {
      std::fprintf(stderr, "usage: curb_bench_service [--model DIR] [--requests N] [--json FILE] [--domain N]\n"
                           "                          [--backends rule_based,learned,learned_dense,learned_distilled]\n");
      return 2;
    }
  }
  if (std::filesystem::path(model_dir).is_relative()) model_dir = std::filesystem::absolute(model_dir).string();
  curb::serving::ConfigureServingProcess();  // the in-process oracles run with curbd's memory settings
  const std::string load_start = LoadAverage();
  const pid_t echo = StartEcho(argv[0], domain);
  auto cases = curb::testing::LoadSceneCases(kSceneCases);
  if (!cases.ok()) {
    std::fprintf(stderr, "curb_bench_service: %s\n", cases.status().ToString().c_str());
    kill(echo, SIGTERM);
    return 1;
  }
  std::vector<CheckRequest> wire_requests;
  for (size_t k = 0; k < cases->size(); ++k) {
    wire_requests.push_back(MakeRequest((*cases)[k].scene, AtSlices((*cases)[k].candidates)));
    char id[48];  // as long as a client's id; the last 3 digits name the case (the backend echo reads them)
    std::snprintf(id, sizeof(id), "curb_client-1234567.1-%03zu", k);
    wire_requests.back().request_id(id);
  }
  const size_t request_bytes =
      SerializedBytes<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(wire_requests.front());
  const size_t reply_bytes =
      SerializedBytes<curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType>(MakeResponse(kCandidates));
  const RawResult raw = RawPingPong(echo, domain, wire_requests, requests);
  const std::vector<Step> steps = ServiceSteps(*cases, std::max(requests, 200));

  std::vector<std::string> backends = {"rule_based"};
  const bool has_model = std::filesystem::exists(model_dir + "/model.yaml");
  if (has_model) {
    backends.push_back("learned");
    backends.push_back("learned_dense");
    if (std::filesystem::exists(model_dir + "/distilled.pt")) backends.push_back("learned_distilled");
  }
  if (!only.empty()) {
    std::vector<std::string> chosen;
    std::stringstream list(only);
    for (std::string b; std::getline(list, b, ',');) {
      if (std::find(backends.begin(), backends.end(), b) == backends.end()) {
        std::fprintf(stderr, "curb_bench_service: --backends: '%s' is not available (model in %s?)\n", b.c_str(),
                     model_dir.c_str());
        kill(echo, SIGTERM);
        return 2;
      }
      chosen.push_back(b);
    }
    backends = chosen;
  }
  std::vector<BackendResult> results;
  for (size_t i = 0; i < backends.size(); ++i) {
    results.push_back(RunBackend(argv[0], backends[i], model_dir, domain + 1 + static_cast<int>(i),
                                 domain + 10 + static_cast<int>(i), *cases, wire_requests, requests));
  }
  const std::string load_end = LoadAverage();

  std::printf("curbd service benchmark: loopback profile (UDPv4 127.0.0.1), %zu real NGSIM "
              "scenes, load average %s at start, %s at end\n",
              cases->size(), load_start.c_str(), load_end.c_str());
  std::printf("check request: %d candidates x %zu poses = %zu bytes serialized; reply %zu bytes\n"
              "service overhead_i = Client::Check wall time - the time curbd's backend computed (the reply's "
              "compute_time_s): transport, conversions, dispatch; the target's measure\n"
              "paired difference_i = Client::Check wall time - the same Check in-process (same backend, scene, "
              "candidates; all in-process first): also counts the backend running slower or faster inside curbd\n\n",
              kCandidates, wire_requests.front().candidates().front().points().size(), request_bytes, reply_bytes);
  PrintStats("raw Fast DDS ping-pong, service bytes+QoS, echo proc", raw.rtt);
  if (!raw.error.empty()) std::printf("  ERROR: %s\n", raw.error.c_str());
  for (const auto& r : results) {
    std::printf("backend %s%s\n", r.backend.c_str(), r.error.empty() ? "" : (" ERROR: " + r.error).c_str());
    PrintStats("check_trajectories round trip (Client::Check)", r.check);
    PrintStats("  same Check in-process", r.check_inproc);
    PrintStats("  curbd's backend time (reply compute_time_s)", r.check_model);
    PrintStats("  curbd's wait before processing (queue_time_s)", r.check_queue);
    PrintStats("  service overhead (round trip - backend time)", r.service_overhead);
    std::printf("  %-52s p50 %6.2fx      p99 %6.2fx\n", "  service overhead / raw ping-pong (instant echo)",
                raw.rtt.p50_ms > 0 ? r.service_overhead.p50_ms / raw.rtt.p50_ms : 0.0,
                raw.rtt.p99_ms > 0 ? r.service_overhead.p99_ms / raw.rtt.p99_ms : 0.0);
    PrintStats("  raw ping-pong, echo runs the backend (minus its time)", r.raw_matched.rtt);
    if (!r.raw_matched.error.empty()) std::printf("  ERROR: %s\n", r.raw_matched.error.c_str());
    std::printf("  %-52s p50 %6.2fx      p99 %6.2fx\n", "  service overhead / raw ping-pong (busy echo)",
                r.raw_matched.rtt.p50_ms > 0 ? r.service_overhead.p50_ms / r.raw_matched.rtt.p50_ms : 0.0,
                r.raw_matched.rtt.p99_ms > 0 ? r.service_overhead.p99_ms / r.raw_matched.rtt.p99_ms : 0.0);
    PrintStats("  paired difference (round trip - in-process)", r.check_overhead);
    std::printf("  %-52s p50 %6.2fx      p99 %6.2fx\n", "  paired difference / raw ping-pong",
                raw.rtt.p50_ms > 0 ? r.check_overhead.p50_ms / raw.rtt.p50_ms : 0.0,
                raw.rtt.p99_ms > 0 ? r.check_overhead.p99_ms / raw.rtt.p99_ms : 0.0);
    PrintStats("scene -> drivable area, idle (one at a time)", r.mask_idle);
    PrintStats("  same DrivableArea in-process", r.mask_inproc);
    PrintStats("scene -> drivable area under load, per mask produced", r.mask_loaded);
    std::printf("  %-52s %7.1f masks/s while publishing %.0f scenes/s (%d published, %d answered)\n",
                "sustained mask rate (latest wins)", r.masks_per_s, r.published_per_s, r.scenes_published,
                r.masks_produced);
  }
  if (!has_model) std::printf("(no model in %s: learned backends not measured)\n", model_dir.c_str());
  std::printf("\nwhere a check request's time goes besides the oracle and the transport (one thread, no DDS):\n");
  double steps_p50 = 0;
  for (const auto& st : steps) {
    PrintStats(st.name, st.stats);
    steps_p50 += st.stats.p50_ms;
  }
  std::printf("  %-52s     %8.3f ms\n", "sum of the p50s", steps_p50);

  // Targets.
  std::vector<Verdict> verdicts;
  char buf[256];
  // A p99 latency target of a backend; `stats` is null when it was not measured.
  const auto p99_verdict = [&](const char* target, const char* backend, const Stats* stats, double limit_ms) {
    Verdict v{target, backend, "not measured (no model)"};
    if (stats && stats->n > 0) {
      v.measured_ok = true;
      v.pass = stats->p99_ms <= limit_ms;
      std::snprintf(buf, sizeof(buf), "%.2f ms (n = %d)", stats->p99_ms, stats->n);
      v.measured = buf;
    }
    verdicts.push_back(v);
  };
  for (const char* backend : kTargetBackends) {
    const BackendResult* target = nullptr;
    for (const auto& r : results) {
      if (r.backend == backend) target = &r;
    }
    p99_verdict("check p99 <= 15 ms", backend, target ? &target->check : nullptr, kCheckP99TargetMs);
    p99_verdict("mask p99 <= 25 ms (under load)", backend, target ? &target->mask_loaded : nullptr, kMaskP99TargetMs);
  }
  for (const auto& r : results) {
    for (int p = 0; p < 2; ++p) {
      const double over = p == 0 ? r.service_overhead.p50_ms : r.service_overhead.p99_ms;
      const double base = p == 0 ? r.raw_matched.rtt.p50_ms : r.raw_matched.rtt.p99_ms;
      Verdict v{std::string("overhead / raw (busy echo) <= 1.5x (") + (p == 0 ? "p50" : "p99") + ")", r.backend,
                "not measured"};
      if (r.check.n > 0 && base > 0) {
        v.measured_ok = true;
        v.pass = over / base <= kOverheadRatioTarget;
        std::snprintf(buf, sizeof(buf), "%.3f ms / %.3f ms = %.2fx", over, base, over / base);
        v.measured = buf;
      }
      verdicts.push_back(v);
    }
  }
  std::printf("\ntargets (2 cores, load average %s at end):\n", load_end.c_str());
  for (const auto& v : verdicts) {
    std::printf("  %-4s %-40s %-14s %s\n", !v.measured_ok ? "----" : (v.pass ? "PASS" : "FAIL"), v.target.c_str(),
                v.backend.c_str(), v.measured.c_str());
  }

  if (!json.empty()) {
    std::ofstream j(json);
    j << "{\n  \"profile\": \"config/fastdds_loopback.xml (UDPv4 127.0.0.1)\",\n"
      << "  \"load_average_start\": " << JsonString(load_start) << ",\n  \"load_average_end\": "
      << JsonString(load_end) << ",\n  \"scenes\": " << cases->size() << ",\n  \"request_bytes\": " << request_bytes
      << ",\n  \"reply_bytes\": " << reply_bytes << ",\n"
      << "  \"definitions\": {\"check\": \"Client::Check wall time\", \"check_inproc\": \"the same oracle Check in "
         "the bench process (backend from curb::serving::MakeBackend, road model prebuilt, one thread)\", "
         "\"check_overhead\": \"per request: check - check_inproc (all requests in-process, then the same through curbd); p50/p99 over requests\", "
         "\"check_model\": \"curbd's backend time per request (the reply's compute_time_s)\", \"check_queue\": \"the "
         "reply's queue_time_s\", \"service_overhead\": \"per request: check - check_model\", "
         "\"overhead_ratio\": \"service_overhead p50 / raw p50 and p99 / raw p99 (instant echo)\", "
         "\"busy_echo_ratio\": \"service_overhead / raw_busy_echo (p50, p99): the target's ratio\", "
         "\"raw_busy_echo\": \"the raw ping-pong with the echo running the same backend Check on the request's "
         "scene (prepared in advance) in its listener before each reply, minus that Check's time\", "
         "\"paired_ratio\": \"check_overhead "
         "p50 / raw p50 and p99 / raw p99\", \"raw_ping_pong\": \"the same "
         "request bytes on rq/curb/check_trajectoriesRequest, a 91-verdict reply on rr/curb/check_trajectoriesReply "
         "from an echo process's listener, same QoS and transports as curbd\", \"mask_loaded\": \"receive time - "
         "publish time of the scene each produced mask answers, scenes published at publish_hz (latest wins)\"},\n"
      << "  \"raw_ping_pong\": " << JsonStats(raw.rtt) << ",\n  \"raw_error\": " << JsonString(raw.error)
      << ",\n  \"steps\": [";
    for (size_t i = 0; i < steps.size(); ++i) {
      j << (i ? ", " : "") << "{\"step\": " << JsonString(steps[i].name) << ", \"stats\": " << JsonStats(steps[i].stats)
        << "}";
    }
    j << "],\n  \"backends\": [\n";
    for (size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      j << "    {\"backend\": \"" << r.backend << "\", \"check\": " << JsonStats(r.check)
        << ", \"check_inproc\": " << JsonStats(r.check_inproc) << ", \"check_overhead\": " << JsonStats(r.check_overhead)
        << ", \"check_model\": " << JsonStats(r.check_model) << ", \"check_queue\": " << JsonStats(r.check_queue)
        << ", \"service_overhead\": " << JsonStats(r.service_overhead)
        << ", \"overhead_ratio_p50\": " << (raw.rtt.p50_ms > 0 ? r.service_overhead.p50_ms / raw.rtt.p50_ms : 0.0)
        << ", \"overhead_ratio_p99\": " << (raw.rtt.p99_ms > 0 ? r.service_overhead.p99_ms / raw.rtt.p99_ms : 0.0)
        << ", \"paired_ratio_p50\": " << (raw.rtt.p50_ms > 0 ? r.check_overhead.p50_ms / raw.rtt.p50_ms : 0.0)
        << ", \"paired_ratio_p99\": " << (raw.rtt.p99_ms > 0 ? r.check_overhead.p99_ms / raw.rtt.p99_ms : 0.0)
        << ", \"raw_busy_echo\": " << JsonStats(r.raw_matched.rtt)
        << ", \"raw_busy_echo_error\": " << JsonString(r.raw_matched.error)
        << ", \"busy_echo_ratio_p50\": "
        << (r.raw_matched.rtt.p50_ms > 0 ? r.service_overhead.p50_ms / r.raw_matched.rtt.p50_ms : 0.0)
        << ", \"busy_echo_ratio_p99\": "
        << (r.raw_matched.rtt.p99_ms > 0 ? r.service_overhead.p99_ms / r.raw_matched.rtt.p99_ms : 0.0)
        << ", \"mask_idle\": " << JsonStats(r.mask_idle) << ", \"mask_inproc\": " << JsonStats(r.mask_inproc)
        << ", \"mask_loaded\": " << JsonStats(r.mask_loaded) << ", \"publish_hz\": " << r.publish_hz
        << ", \"published_per_s\": " << r.published_per_s << ", \"masks_per_s\": " << r.masks_per_s
        << ", \"scenes_published\": " << r.scenes_published << ", \"masks_produced\": " << r.masks_produced
        << ", \"error\": " << JsonString(r.error) << "}" << (i + 1 < results.size() ? "," : "") << "\n";
    }
    j << "  ],\n  \"targets\": [\n";
    for (size_t i = 0; i < verdicts.size(); ++i) {
      const auto& v = verdicts[i];
      j << "    {\"target\": " << JsonString(v.target) << ", \"backend\": " << JsonString(v.backend)
        << ", \"result\": \"" << (!v.measured_ok ? "not measured" : (v.pass ? "PASS" : "FAIL"))
        << "\", \"measured\": " << JsonString(v.measured) << "}" << (i + 1 < verdicts.size() ? "," : "") << "\n";
    }
    j << "  ]\n}\n";
    std::printf("wrote %s\n", json.c_str());
  }
  if (!raw.error.empty()) return 1;
  for (const auto& r : results) {
    if (!r.raw_matched.error.empty()) return 1;
  }
  for (const auto& r : results) {
    if (!r.error.empty()) return 1;
  }
  return 0;
}
