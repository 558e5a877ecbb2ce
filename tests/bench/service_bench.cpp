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
//  2b. the reference planner's Plan (config/planner.yaml, relaxed fallback) on 200 scenes of the
//     held-out windows (60 for g) through curbd (client::RemoteOracle) and in-process, alternating;
//     the choices must agree; then 100 Plans through curbd at 10 Hz, as a planner calls it;
//  3. scene -> drivable area: idle (one scene at a time) and under load (scenes published at
//     twice the in-process mask rate, at most 1 kHz; latest wins): the latency of every mask
//     produced, from the publish time of the scene it answers (matched by stamp), and the
//     sustained mask rate.
// Prints a table and a PASS/FAIL line per target (check p99 <= 15 ms, mask p99 <= 25 ms, Plan p99
// <= 12 ms through curbd and <= 10 ms in-process with learned_dense and learned_distilled, overhead <= 1.5x raw ping-pong); --json FILE writes the numbers. Exits non-zero
// only on errors (curbd failing, a request failing, verdicts differing from in-process), never
// on a missed target.
//
//   curb_bench_service [--model models/default] [--requests 1000] [--json out.json] [--domain 140]
//                      [--backends LIST] [--echo-interleaved 1|0]
// --echo-interleaved 0: step 2's curbd requests all run first, back to back, and the echo's round
// trips after them (no pairing; for the question whether the echo running the same network
// between two of curbd's calls slows curbd's backend).
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "curb/serving/backends.hpp"
#include "service_bench_support.hpp"

using namespace curb::service_bench;

namespace {

constexpr double kCheckP99TargetMs = 15.0;
constexpr double kMaskP99TargetMs = 25.0;
constexpr double kOverheadRatioTarget = 1.5;
// The reference planner's Plan (issue 17), on the held-out windows' scenes.
constexpr double kPlanRemoteP99TargetMs = 12.0;
constexpr double kPlanInProcessP99TargetMs = 10.0;
// The backends the latency targets are checked for (issue 17: the distilled student too).
constexpr const char* kTargetBackends[] = {"learned_dense", "learned_distilled"};

std::string LoadAverage() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  f >> a >> b >> c;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2f %.2f %.2f", a, b, c);
  return buf;
}

template <typename PubSubType, typename T>
size_t SerializedBytes(const T& msg) {
  PubSubType type;
  return type.getSerializedSizeProvider(const_cast<T*>(&msg))();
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
  bool interleave_echo = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model" && i + 1 < argc) model_dir = argv[++i];
    else if (a == "--json" && i + 1 < argc) json = argv[++i];
    else if (a == "--requests" && i + 1 < argc) requests = std::max(10, std::atoi(argv[++i]));
    else if (a == "--domain" && i + 1 < argc) domain = std::atoi(argv[++i]);
    else if (a == "--backends" && i + 1 < argc) only = argv[++i];
    else if (a == "--echo-interleaved" && i + 1 < argc) interleave_echo = std::atoi(argv[++i]) != 0;
    else if (a == "--echo" && i + 1 < argc) {  // the ping-pong's echo process
      RunEcho(std::atoi(argv[i + 1]), i + 3 < argc ? argv[i + 2] : "", i + 3 < argc ? argv[i + 3] : "");
    }
    else {
      std::fprintf(stderr, "usage: curb_bench_service [--model DIR] [--requests N] [--json FILE] [--domain N]\n"
                           "                          [--backends rule_based,learned,learned_dense,learned_distilled]\n"
                           "                          [--echo-interleaved 1|0]\n");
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
                                 domain + 10 + static_cast<int>(i), *cases, wire_requests, requests, interleave_echo));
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
    PrintStats("reference planner's Plan through curbd (RemoteOracle)", r.plan.remote);
    PrintStats("  same Plan in-process", r.plan.in_process);
    PrintStats("  Plan through curbd at 10 Hz (curbd idle between)", r.plan.remote_paced);
    std::printf("  %-52s %d of %d needed the relaxed check; %d chose differently through curbd\n",
                "  held-out scenes (windows 05 13 20 27)", r.plan.relaxed, r.plan.in_process.n,
                r.plan.choice_mismatches);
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
    p99_verdict("Plan p99 <= 12 ms through curbd", backend, target ? &target->plan.remote : nullptr,
                kPlanRemoteP99TargetMs);
    p99_verdict("Plan p99 <= 12 ms through curbd, 10 Hz", backend, target ? &target->plan.remote_paced : nullptr,
                kPlanRemoteP99TargetMs);
    p99_verdict("Plan p99 <= 10 ms in-process", backend, target ? &target->plan.in_process : nullptr,
                kPlanInProcessP99TargetMs);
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
        << ", \"plan_remote\": " << JsonStats(r.plan.remote) << ", \"plan_inproc\": " << JsonStats(r.plan.in_process)
        << ", \"plan_remote_10hz\": " << JsonStats(r.plan.remote_paced)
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
