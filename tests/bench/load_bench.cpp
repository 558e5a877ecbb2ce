// curbd under load, over time, and the cost of DDS Security (GitHub issue 15). Every participant is
// on this machine (config/fastdds_loopback.xml: UDPv4 127.0.0.1 only; the secure runs use
// config/fastdds_secure_loopback.xml with the PKI in build/pki), DDS domains 180-189. Parts:
//  load      per backend and per curbd config (the shipped config/curbd.yaml, which sheds by expected
//            wait (shed_wait_factor), and the same with a
//            smaller queue_capacity to make curbd shed: 32 clients with one call each in flight
//            never fill the shipped queue of 64): one curbd; an unloaded baseline (1 client,
//            sequential Check of 91 candidates on real NGSIM scenes); then --clients Client
//            objects of this process, each in its own thread, calling Check back to back with a
//            deadline for a bounded time. Admitted (OK) latency and its ratio to the unloaded
//            p99, RESOURCE_EXHAUSTED count, share and answer time, DEADLINE_EXCEEDED (by curbd /
//            no reply) and UNAVAILABLE counts, calls returning later than deadline + the client's
//            50 ms grace, throughput, curbd's RSS (before, peak = VmHWM after a reset of it, after)
//            and its health counters against the clients' own counts;
//  soak      (--soak-minutes N) scenes at 20 Hz with a subscriber counting masks, and checks at
//            10 Hz from each of --soak-clients clients, for N minutes: curbd's RSS every 10 s,
//            errors other than shed load, health counters against the clients' counts;
//  security  the check round trip (91 candidates at the slice times and at full resolution) and
//            scene -> mask latency with DDS Security on and off, in the same run, alternating.
// Every OK reply is compared with the in-process verdicts of its scene (the backend built as
// curbd builds it) and must carry the id of the call just made. Prints tables, --json FILE writes
// the numbers. Asserts no timing: exits non-zero only on real errors (curbd dying or exiting with
// an error, a wrong verdict, a reply to another request, an unexpected status, a call that never
// returns, curbd's counters disagreeing with the clients').
//
//   curb_bench_load [--backends rule_based,learned_dense,learned] [--model models/default]
//                   [--parts load,security,soak] [--clients 32] [--load-seconds 10] [--deadline-ms 200]
//                   [--queues shipped,2] [--baseline-requests 300] [--soak-minutes N]
//                   [--soak-backends rule_based] [--soak-clients 4] [--security-rounds 10]
//                   [--domain 180] [--json FILE] [--udp-buffer-bytes N]
// --udp-buffer-bytes N: the load and soak parts' curbd and clients use a copy of the loopback
// profile whose UDP sockets ask for N-byte buffers (a diagnostic: the shipped profiles keep the
// kernel default, 208 KiB here, and curbd's and the clients' sockets overflow under load).
// Parts 2 and 3 are in load_bench_parts.cpp, the helpers in load_bench_support.{hpp,cpp}.
// --set key=value[,key=value]: curbd config keys changed in every load run (e.g. inline_max_compute_s=0).
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "curb/model/learned_variant.hpp"
#include "load_bench_support.hpp"

using namespace curb;
using namespace curb::bench;
using namespace std::chrono_literals;

namespace {

constexpr int kSceneCases = 60;
unsigned long long U(std::uint64_t v) { return v; }  // for %llu
constexpr long kMaxCallsPerClient = 1000000;

struct Options {
  std::string model_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  std::vector<std::string> backends;
  std::set<std::string> parts = {"load", "security"};
  int clients = 32;
  double load_s = 10.0;
  int deadline_ms = 200;
  std::vector<int> queues = {0, 2};  // 0: the shipped config as it is
  int baseline_requests = 300;
  double soak_minutes = 0.0;
  std::vector<std::string> soak_backends = {"rule_based"};
  int soak_clients = 4;
  int security_rounds = 10;
  int domain = 180;
  std::string json;
  int udp_buffer_bytes = 0;                // > 0: the load part uses BufferedLoopbackProfile(this)
  std::string buffered_profile;            // its file
  std::map<std::string, std::string> set;  // --set: curbd config keys changed in every load run
};

// ---- part 1: load ------------------------------------------------------------------------------

struct LoadRun {
  std::string backend, config, load_start, load_end;
  int clients = 0, deadline_ms = 0;
  std::uint32_t queue_capacity = 0;
  Stats baseline, baseline_compute, ok, ok_queue, ok_compute, ok_transport, shed, server_deadline, client_timeout,
      unavailable;
  CallLog load;
  Tally all;  // baseline + load: everything curbd was sent
  double seconds = 0, ok_per_s = 0, answered_per_s = 0, shed_share = 0, p99_ratio = 0;
  Memory at_start, before, connected, peak, after, after_disconnect;
  double peak_sampled_mb = 0;
  double cpu_curbd_s = 0, cpu_bench_s = 0;       // CPU time used during the load
  long long udp_in = 0, udp_dropped = 0;         // this host's UDP datagrams received / dropped during it
  long long drops_curbd = 0, drops_clients = 0;  // of them, on curbd's sockets / this process's
  bool peak_reset = false;
  std::optional<ServiceHealth> health;
  std::string counters;  // "" = agree
  std::uint64_t unmatched_replies = 0, client_samples_rejected = 0;
  long log_lines = 0;
  int exit_code = 0;
  std::vector<std::string> errors;
};

LoadRun RunLoad(const Options& o, const std::string& backend, int queue, int domain, const Workload& w,
                const Expected& e) {
  LoadRun r;
  r.backend = backend;
  r.clients = o.clients;
  r.deadline_ms = o.deadline_ms;
  CurbdSpec spec;
  spec.backend = backend;
  spec.model_dir = o.model_dir;
  spec.overrides = o.set;
  if (queue > 0) spec.overrides["queue_capacity"] = std::to_string(queue);
  spec.buffered_profile = o.buffered_profile;
  r.config = spec.Describe();
  r.load_start = LoadAverage();
  auto server = StartCurbd(domain, spec);
  if (!server.ok()) {
    r.errors.push_back(server.status().ToString());
    return r;
  }
  const pid_t pid = server->pid();
  const auto fail = [&](const std::string& what) {
    r.errors.push_back(what);
    return r;
  };
  {  // the unloaded baseline: one client, sequential calls
    auto base = CreateClient(domain, "curb_load_base", false, o.buffered_profile);
    if (!base.ok()) return fail(base.status().ToString());
    if (Status st = WaitForCurbd(**base, *server, 60s); !st.ok()) return fail(st.ToString());
    r.at_start = ReadMemory(pid);
    ReplyIdCheck ids("curb_load_base");
    CallLog log;
    for (int i = 0; i < o.baseline_requests + 3 && log.errors.empty(); ++i) {
      if (!Call(**base, ids, w, e, static_cast<size_t>(i) % w.cases.size(), 2000ms, &log)) break;
    }
    std::vector<double> ok = log.ms[0], compute = log.ok_compute_ms;
    if (ok.size() > 3) ok.erase(ok.begin(), ok.begin() + 3);
    if (compute.size() > 3) compute.erase(compute.begin(), compute.begin() + 3);
    r.baseline = Summarise(ok);
    r.baseline_compute = Summarise(compute);
    r.all.Add(log.tally);
    if (log.tally[Outcome::kOk] != log.tally.calls()) {
      log.Error("unloaded baseline: " + std::to_string(log.tally.calls() - log.tally[Outcome::kOk]) +
                " calls not OK (" + (log.first_message.empty() ? "" : log.first_message.begin()->second) + ")");
    }
    for (const auto& err : log.errors) r.errors.push_back("baseline: " + err);
    r.before = ReadMemory(pid);
  }
  std::vector<std::unique_ptr<client::Client>> clients;
  std::vector<ReplyIdCheck> ids;
  for (int i = 0; i < o.clients; ++i) {
    const std::string name = "curb_load_" + std::to_string(i);
    auto c = CreateClient(domain, name, false, o.buffered_profile);
    if (!c.ok()) return fail(c.status().ToString());
    clients.push_back(std::move(c).value());
    ids.emplace_back(name);
  }
  for (auto& c : clients) {
    if (Status st = WaitForCurbd(*c, *server, 60s); !st.ok()) return fail("load client: " + st.ToString());
  }
  r.connected = ReadMemory(pid);
  r.peak_reset = ResetPeakMemory(pid);
  std::atomic<bool> sampling{true};
  std::atomic<double> sampled{r.connected.rss_mb};
  std::thread sampler([&] {
    const auto until = Clock::now() + std::chrono::duration<double>(o.load_s + 60.0);
    while (sampling && Clock::now() < until) {
      const double rss = ReadMemory(pid).rss_mb;
      if (rss > sampled) sampled = rss;
      std::this_thread::sleep_for(100ms);
    }
  });
  std::vector<CallLog> logs(clients.size());
  const double cpu_curbd0 = CpuSeconds(pid), cpu_bench0 = CpuSeconds(0);
  const UdpCounters udp0 = ReadUdpCounters();
  const long long drops_curbd0 = UdpSocketDrops(pid), drops_clients0 = UdpSocketDrops(0);
  const auto start = Clock::now() + 200ms;
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.load_s));
  std::vector<std::thread> threads;
  for (size_t i = 0; i < clients.size(); ++i) {
    threads.emplace_back([&, i] {
      std::this_thread::sleep_until(start);
      for (long n = 0; n < kMaxCallsPerClient && Clock::now() < end; ++n) {
        const size_t k = (i * 7 + static_cast<size_t>(n)) % w.cases.size();
        if (!Call(*clients[i], ids[i], w, e, k, std::chrono::milliseconds(o.deadline_ms), &logs[i])) return;
      }
    });
  }
  for (auto& t : threads) t.join();
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  r.cpu_curbd_s = CpuSeconds(pid) - cpu_curbd0;
  r.cpu_bench_s = CpuSeconds(0) - cpu_bench0;
  const UdpCounters udp1 = ReadUdpCounters();
  r.udp_in = udp1.in_datagrams - udp0.in_datagrams;
  r.udp_dropped = udp1.rcvbuf_errors - udp0.rcvbuf_errors;
  r.drops_curbd = UdpSocketDrops(pid) - drops_curbd0;
  r.drops_clients = UdpSocketDrops(0) - drops_clients0;
  sampling = false;
  sampler.join();
  r.peak = ReadMemory(pid);
  r.peak_sampled_mb = sampled;
  r.load_end = LoadAverage();
  for (const auto& l : logs) r.load.Merge(l);
  r.all.Add(r.load.tally);
  const Tally& t = r.load.tally;
  r.ok = Summarise(r.load.ms[0]);
  r.ok_queue = Summarise(r.load.ok_queue_ms);
  r.ok_compute = Summarise(r.load.ok_compute_ms);
  r.ok_transport = Summarise(r.load.ok_transport_ms);
  r.shed = Summarise(r.load.ms[static_cast<size_t>(Outcome::kShed)]);
  r.server_deadline = Summarise(r.load.ms[static_cast<size_t>(Outcome::kServerDeadline)]);
  r.client_timeout = Summarise(r.load.ms[static_cast<size_t>(Outcome::kClientTimeout)]);
  std::vector<double> unav = r.load.ms[static_cast<size_t>(Outcome::kUnavailable)];
  unav.insert(unav.end(), r.load.ms[static_cast<size_t>(Outcome::kUnsent)].begin(),
              r.load.ms[static_cast<size_t>(Outcome::kUnsent)].end());
  r.unavailable = Summarise(unav);
  r.ok_per_s = static_cast<double>(t[Outcome::kOk]) / r.seconds;
  r.answered_per_s = static_cast<double>(t.calls()) / r.seconds;
  r.shed_share = t.calls() > 0 ? static_cast<double>(t[Outcome::kShed]) / static_cast<double>(t.calls()) : 0.0;
  r.p99_ratio = r.baseline.p99_ms > 0 ? r.ok.p99_ms / r.baseline.p99_ms : 0.0;
  for (const auto& err : r.load.errors) r.errors.push_back("load: " + err);
  if (!server->Running()) return fail("curbd died under load: " + server->Log());
  for (const auto& c : clients) {
    r.unmatched_replies += c->unmatched_replies();
    r.client_samples_rejected += c->samples_rejected();
  }
  r.after = ReadMemory(pid);
  auto h = SettledHealth(*clients.front(), WallNowS() + 0.3, 15s);
  if (h.ok()) {
    r.health = *h;
    r.queue_capacity = h->queue_capacity;
    r.counters = CompareCounters(*h, r.all);
    if (!r.counters.empty()) r.errors.push_back("curbd's counters disagree with the clients': " + r.counters);
  } else {
    r.errors.push_back("health: " + h.status().ToString());
  }
  clients.clear();
  std::this_thread::sleep_for(2s);
  r.after_disconnect = ReadMemory(pid);
  r.log_lines = Lines(server->Log());
  r.exit_code = server->Stop(SIGTERM);
  if (r.exit_code != 0) r.errors.push_back("curbd exited with " + std::to_string(r.exit_code));
  return r;
}

void PrintLoad(const LoadRun& r) {
  const Tally& t = r.load.tally;
  std::printf("\n== load: backend %s, %s (queue_capacity %u, worker_threads 2)\n", r.backend.c_str(), r.config.c_str(),
              r.queue_capacity);
  std::printf(
      "   %d clients (one Client and thread each) x %.1f s, Check of 91 candidates back to back, deadline %d ms; "
      "load average %s at start, %s at end of the load\n",
      r.clients, r.seconds, r.deadline_ms, r.load_start.c_str(), r.load_end.c_str());
  Line("unloaded baseline (1 client, sequential)", r.baseline);
  Line("  curbd's backend time (compute_time_s)", r.baseline_compute);
  Line("under load: admitted (OK) round trip", r.ok);
  std::printf("  %-46s %.2fx  (target <= 2x)\n", "  OK p99 / unloaded p99", r.p99_ratio);
  Line("  OK: curbd queue_time_s", r.ok_queue);
  Line("  OK: curbd compute_time_s", r.ok_compute);
  Line("  OK: the rest (transport, conversions)", r.ok_transport);
  std::printf("  %-46s %llu of %llu calls = %.1f %%\n", "RESOURCE_EXHAUSTED (shed: busy or queue full)", U(t[Outcome::kShed]),
              U(t.calls()), 100.0 * r.shed_share);
  Line("  RESOURCE_EXHAUSTED answer time", r.shed);
  std::printf("  %-46s %llu\n", "DEADLINE_EXCEEDED by curbd (queued too long)", U(t[Outcome::kServerDeadline]));
  Line("  its answer time", r.server_deadline);
  std::printf("  %-46s %llu\n", "DEADLINE_EXCEEDED in the client (no reply)", U(t[Outcome::kClientTimeout]));
  std::printf("  %-46s %llu (not sent: %llu)\n", "UNAVAILABLE", U(t[Outcome::kUnavailable] + t[Outcome::kUnsent]),
              U(t[Outcome::kUnsent]));
  std::printf("  %-46s %ld; by more than 10 ms: %ld, 50 ms: %ld (longest call %.1f ms; limit %d ms)\n",
              "calls returning after deadline + 50 ms grace", r.load.late, r.load.late_10, r.load.late_50,
              r.load.max_ms, r.deadline_ms + 50);
  Line("  DEADLINE_EXCEEDED in the client: call time", r.client_timeout);
  std::printf("  %-46s %.1f ms\n", "  longest wait its reaper reported", r.load.max_no_reply_ms);
  std::printf("  %-46s %.1f OK/s, %.1f calls answered/s\n", "throughput", r.ok_per_s, r.answered_per_s);
  std::printf("  %-46s curbd %.2f cores, this process (the clients) %.2f cores (of 2)\n", "CPU used during the load",
              r.seconds > 0 ? r.cpu_curbd_s / r.seconds : 0.0, r.seconds > 0 ? r.cpu_bench_s / r.seconds : 0.0);
  std::printf(
      "  %-46s %lld received, %lld dropped: receive buffer full (RcvbufErrors; all processes); of "
      "them on curbd's sockets %lld, on the clients' %lld\n",
      "UDP datagrams on this host during the load", r.udp_in, r.udp_dropped, r.drops_curbd, r.drops_clients);
  std::printf(
      "  %-46s start %.1f, before load %.1f, clients connected %.1f, peak %.1f (VmHWM%s; sampled %.1f), "
      "after %.1f, clients gone %.1f MB; VmHWM since start %.1f MB\n",
      "curbd RSS", r.at_start.rss_mb, r.before.rss_mb, r.connected.rss_mb, r.peak.hwm_mb,
      r.peak_reset ? " reset at load start" : " since start: reset refused", r.peak_sampled_mb, r.after.rss_mb,
      r.after_disconnect.rss_mb, r.after_disconnect.hwm_mb);
  if (r.health) {
    const ServiceHealth& h = *r.health;
    std::printf(
        "  %-46s ok %llu, failed %llu, rejected %llu, inline %llu, replies_dropped %llu, samples_rejected %llu\n",
        "curbd health (whole run)", U(h.requests_ok), U(h.requests_failed), U(h.requests_rejected),
        U(h.requests_inline), U(h.replies_dropped), U(h.samples_rejected));
  }
  const Tally& a = r.all;
  std::printf("  %-46s ok %llu, failed %llu (shed %llu, deadline %llu, other %llu), no reply %llu -> %s\n",
              "clients' counts (baseline + load)", U(a[Outcome::kOk]),
              U(a[Outcome::kShed] + a[Outcome::kServerDeadline] + a[Outcome::kOther]), U(a[Outcome::kShed]),
              U(a[Outcome::kServerDeadline]), U(a[Outcome::kOther]),
              U(a[Outcome::kClientTimeout] + a[Outcome::kUnavailable]),
              !r.health ? "no health" : (r.counters.empty() ? "agree" : ("DIFFER: " + r.counters).c_str()));
  std::printf("  %-46s %ld OK replies compared with in-process, %ld differ; ids checked\n", "verdicts", r.load.verified,
              r.load.mismatched);
  std::printf("  %-46s %llu (replies to the other clients, delivered to every reply reader), samples rejected %llu\n",
              "replies received that were not the client's", U(r.unmatched_replies), U(r.client_samples_rejected));
  std::printf("  %-46s %ld lines; exit code %d\n", "curbd log", r.log_lines, r.exit_code);
  for (const auto& [k, v] : r.load.first_message) std::printf("  first %s: %s\n", k.c_str(), v.c_str());
  for (const auto& e : r.errors) std::printf("  ERROR: %s\n", e.c_str());
}

std::string JsonLoad(const LoadRun& r) {
  std::ostringstream j;
  j << "{\"backend\": " << JsonString(r.backend) << ", \"config\": " << JsonString(r.config)
    << ", \"queue_capacity\": " << r.queue_capacity << ", \"clients\": " << r.clients
    << ", \"deadline_ms\": " << r.deadline_ms << ", \"seconds\": " << r.seconds
    << ", \"load_average_start\": " << JsonString(r.load_start) << ", \"load_average_end\": " << JsonString(r.load_end)
    << ", \"baseline\": " << JsonStats(r.baseline) << ", \"baseline_compute\": " << JsonStats(r.baseline_compute)
    << ", \"ok\": " << JsonStats(r.ok) << ", \"ok_p99_over_baseline_p99\": " << r.p99_ratio
    << ", \"ok_queue\": " << JsonStats(r.ok_queue) << ", \"ok_compute\": " << JsonStats(r.ok_compute)
    << ", \"ok_transport\": " << JsonStats(r.ok_transport)
    << ", \"no_reply_longest_reaper_wait_ms\": " << r.load.max_no_reply_ms
    << ", \"resource_exhausted\": " << JsonStats(r.shed) << ", \"resource_exhausted_share\": " << r.shed_share
    << ", \"deadline_by_curbd\": " << JsonStats(r.server_deadline)
    << ", \"deadline_no_reply\": " << JsonStats(r.client_timeout) << ", \"unavailable\": " << JsonStats(r.unavailable)
    << ", \"load_calls\": " << r.load.tally.Json() << ", \"all_calls\": " << r.all.Json()
    << ", \"late_calls\": " << r.load.late << ", \"late_calls_10ms\": " << r.load.late_10
    << ", \"late_calls_50ms\": " << r.load.late_50 << ", \"longest_call_ms\": " << r.load.max_ms
    << ", \"cpu_cores_curbd\": " << (r.seconds > 0 ? r.cpu_curbd_s / r.seconds : 0.0)
    << ", \"cpu_cores_clients\": " << (r.seconds > 0 ? r.cpu_bench_s / r.seconds : 0.0)
    << ", \"udp_datagrams_received\": " << r.udp_in << ", \"udp_datagrams_dropped_rcvbuf\": " << r.udp_dropped
    << ", \"udp_drops_curbd_sockets\": " << r.drops_curbd << ", \"udp_drops_client_sockets\": " << r.drops_clients
    << ", \"ok_per_s\": " << r.ok_per_s << ", \"answered_per_s\": " << r.answered_per_s
    << ", \"rss\": {\"start\": " << JsonMemory(r.at_start) << ", \"before\": " << JsonMemory(r.before)
    << ", \"connected\": " << JsonMemory(r.connected) << ", \"peak\": " << JsonMemory(r.peak)
    << ", \"peak_reset\": " << (r.peak_reset ? "true" : "false") << ", \"peak_sampled_mb\": " << r.peak_sampled_mb
    << ", \"after\": " << JsonMemory(r.after) << ", \"after_disconnect\": " << JsonMemory(r.after_disconnect) << "}"
    << ", \"health\": " << (r.health ? JsonHealth(*r.health) : "null")
    << ", \"counters_agree\": " << (r.health && r.counters.empty() ? "true" : "false")
    << ", \"counters_difference\": " << JsonString(r.counters) << ", \"verified\": " << r.load.verified
    << ", \"mismatched\": " << r.load.mismatched << ", \"unmatched_replies\": " << r.unmatched_replies
    << ", \"curbd_log_lines\": " << r.log_lines << ", \"exit_code\": " << r.exit_code << ", \"errors\": [";
  for (size_t i = 0; i < r.errors.size(); ++i) j << (i ? ", " : "") << JsonString(r.errors[i]);
  j << "]}";
  return j.str();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::string backends_arg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool more = i + 1 < argc;
    // clang-format off
    if (a == "--model" && more) o.model_dir = argv[++i];
    else if (a == "--backends" && more) backends_arg = argv[++i];
    else if (a == "--parts" && more) {
      auto p = Split(argv[++i]);
      o.parts = std::set<std::string>(p.begin(), p.end());
    } else if (a == "--clients" && more) o.clients = std::clamp(std::atoi(argv[++i]), 1, 64);
    else if (a == "--load-seconds" && more) o.load_s = std::clamp(std::atof(argv[++i]), 1.0, 600.0);
    else if (a == "--deadline-ms" && more) o.deadline_ms = std::clamp(std::atoi(argv[++i]), 10, 10000);
    else if (a == "--queues" && more) {
      o.queues.clear();
      for (const auto& q : Split(argv[++i])) o.queues.push_back(q == "shipped" ? 0 : std::max(1, std::atoi(q.c_str())));
    } else if (a == "--baseline-requests" && more) o.baseline_requests = std::clamp(std::atoi(argv[++i]), 10, 100000);
    else if (a == "--soak-minutes" && more) o.soak_minutes = std::clamp(std::atof(argv[++i]), 0.0, 24 * 60.0);
    else if (a == "--soak-backends" && more) o.soak_backends = Split(argv[++i]);
    else if (a == "--soak-clients" && more) o.soak_clients = std::clamp(std::atoi(argv[++i]), 1, 32);
    else if (a == "--security-rounds" && more) o.security_rounds = std::clamp(std::atoi(argv[++i]), 1, 1000);
    else if (a == "--domain" && more) o.domain = std::atoi(argv[++i]);
    else if (a == "--json" && more) o.json = argv[++i];
    else if (a == "--udp-buffer-bytes" && more) o.udp_buffer_bytes = std::clamp(std::atoi(argv[++i]), 0, 1 << 30);
    else if (a == "--set" && more) {
      for (const auto& kv : Split(argv[++i])) {
        if (kv.find('=') != std::string::npos) o.set[kv.substr(0, kv.find('='))] = kv.substr(kv.find('=') + 1);
      }
    }
    else {
      std::fprintf(stderr, "usage: see the comment at the top of tests/bench/load_bench.cpp\n");
      return 2;
    }
    // clang-format on
  }
  if (o.soak_minutes > 0) o.parts.insert("soak");
  if (o.domain < 0 || o.domain > 222) {
    std::fprintf(stderr, "curb_bench_load: --domain must be in 0..222 (it uses 10 domains from there)\n");
    return 2;
  }
  // The secure profile names the PKI relative to the source directory: run there.
  if (std::filesystem::path(o.model_dir).is_relative()) o.model_dir = std::filesystem::absolute(o.model_dir).string();
  if (!o.json.empty()) o.json = std::filesystem::absolute(o.json).string();
  if (chdir(CURB_SOURCE_DIR) != 0) return 1;
  if (o.udp_buffer_bytes > 0 && (o.buffered_profile = BufferedLoopbackProfile(o.udp_buffer_bytes)).empty()) return 1;
  const bool has_model = std::filesystem::exists(o.model_dir + "/model.yaml");
  o.backends = backends_arg.empty() ? std::vector<std::string>{"rule_based"} : Split(backends_arg);
  if (backends_arg.empty() && has_model) o.backends = {"rule_based", "learned_dense", "learned"};
  for (const auto& b : o.backends) {
    if (b != "rule_based" && !model::ParseLearnedVariant(b)) {
      std::fprintf(stderr, "curb_bench_load: unknown backend %s\n", b.c_str());
      return 2;
    }
    if (b != "rule_based" && !has_model) {
      std::fprintf(stderr, "curb_bench_load: %s needs --model DIR with a model.yaml (%s)\n", b.c_str(),
                   o.model_dir.c_str());
      return 2;
    }
  }
  const std::string load_start = LoadAverage();
  auto workload = LoadWorkload(kSceneCases);
  if (!workload.ok()) {
    std::fprintf(stderr, "curb_bench_load: %s\n", workload.status().ToString().c_str());
    return 1;
  }
  std::printf(
      "curb_bench_load: %zu real NGSIM scenes, 91 candidates each (11 poses at the slice times), load average "
      "%s at start; %d cores\n",
      workload->cases.size(), load_start.c_str(), static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::string> errors;
  std::ostringstream json;
  json << "{\n  \"load_average_start\": " << JsonString(load_start) << ",\n  \"load\": [";
  std::vector<LoadRun> load_runs;
  std::map<std::string, Expected> expected;
  const auto expect = [&](const std::string& backend) -> const Expected* {
    if (expected.count(backend) == 0) {
      auto e = ComputeExpected(backend, o.model_dir, *workload, backend == "rule_based");
      if (!e.ok()) {
        errors.push_back(e.status().ToString());
        return nullptr;
      }
      expected.emplace(backend, std::move(e).value());
      std::printf(
          "in-process %s check for the expected verdicts (91 x 11, road model prebuilt; this process has "
          "not curbd's malloc settings): p50 %.3f ms, p99 %.3f ms\n",
          backend.c_str(), expected.at(backend).inproc.p50_ms, expected.at(backend).inproc.p99_ms);
    }
    return &expected.at(backend);
  };
  int slot = 0;
  if (o.parts.count("load")) {
    for (const auto& b : o.backends) {
      const Expected* e = expect(b);
      if (e == nullptr) continue;
      for (int q : o.queues) {
        load_runs.push_back(RunLoad(o, b, q, o.domain + slot++ % 6, *workload, *e));
        PrintLoad(load_runs.back());
        std::fflush(stdout);
        for (const auto& err : load_runs.back().errors) errors.push_back(b + " load: " + err);
        json << (load_runs.size() > 1 ? ",\n    " : "\n    ") << JsonLoad(load_runs.back());
      }
    }
  }
  json << "\n  ],\n  \"soak\": [";
  if (o.parts.count("soak") && o.soak_minutes > 0) {
    int n = 0;
    for (const auto& b : o.soak_backends) {
      const Expected* e = expect(b);
      if (e == nullptr) continue;
      json << (n ? ",\n    " : "\n    ");
      const SoakOptions so{o.soak_minutes, o.soak_clients, o.deadline_ms, o.model_dir, o.buffered_profile};
      for (const auto& err : Soak(so, b, o.domain + 6 + n++ % 2, *workload, *e, json))
        errors.push_back(b + " soak: " + err);
      std::fflush(stdout);
    }
  }
  json << "\n  ],\n  \"security\": ";
  if (o.parts.count("security")) {
    const Expected* e = expect("rule_based");
    if (e != nullptr) {
      for (const auto& err : SecurityCost(o.security_rounds, o.domain + 8, *workload, *e, json)) {
        errors.push_back("security: " + err);
      }
    } else {
      json << "null";
    }
  } else {
    json << "null";
  }
  if (!load_runs.empty()) {
    std::printf(
        "\n== load summary (deadline %d ms, %d clients)\n  %-14s %-6s %8s %8s %8s %7s %7s %8s %6s %6s %6s %5s "
        "%22s %s\n",
        o.deadline_ms, o.clients, "backend", "queue", "OK/s", "OK p50", "OK p99", "p99/base", "shed%", "RE p99", "DE",
        "nrply", "UNAV", "late", "RSS before/peak/after", "counters");
    for (const auto& r : load_runs) {
      const Tally& t = r.load.tally;
      std::printf(
          "  %-14s %-6u %8.1f %8.2f %8.2f %7.2fx %6.1f%% %8.3f %6llu %6llu %6llu %5ld %6.1f/%6.1f/%6.1f MB %s\n",
          r.backend.c_str(), r.queue_capacity, r.ok_per_s, r.ok.p50_ms, r.ok.p99_ms, r.p99_ratio, 100.0 * r.shed_share,
          r.shed.p99_ms, U(t[Outcome::kServerDeadline]), U(t[Outcome::kClientTimeout]),
          U(t[Outcome::kUnavailable] + t[Outcome::kUnsent]), r.load.late, r.before.rss_mb, r.peak.hwm_mb,
          r.after.rss_mb, !r.health ? "no health" : (r.counters.empty() ? "agree" : "DIFFER"));
    }
  }
  const std::string load_end = LoadAverage();
  std::printf("\nload average %s at start, %s at end; %zu errors\n", load_start.c_str(), load_end.c_str(),
              errors.size());
  for (const auto& e : errors) std::printf("ERROR: %s\n", e.c_str());
  json << ",\n  \"load_average_end\": " << JsonString(load_end) << ",\n  \"errors\": [";
  for (size_t i = 0; i < errors.size(); ++i) json << (i ? ", " : "") << JsonString(errors[i]);
  json << "]\n}\n";
  if (!o.json.empty()) {
    std::ofstream(o.json) << json.str();
    std::printf("wrote %s\n", o.json.c_str());
  }
  return errors.empty() ? 0 : 1;
}
