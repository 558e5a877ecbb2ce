// Parts 2 (soak) and 3 (security cost) of curb_bench_load; see load_bench.cpp.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "load_bench_support.hpp"

namespace curb::bench {

using namespace std::chrono_literals;

namespace {
unsigned long long U(std::uint64_t v) { return v; }  // for %llu
}  // namespace

// ---- part 2: soak ------------------------------------------------------------------------------

namespace {

struct SoakRun {
  std::string backend, load_start, load_end;
  int clients = 0;
  double minutes = 0, seconds = 0;
  std::vector<std::pair<double, double>> rss;  // (s since start, MB)
  double first = 0, min = 0, max = 0, last = 0, warm = 0, growth = 0, growth_max = 0, hwm = 0;
  long published = 0, masks = 0;
  long long udp_in = 0, udp_dropped = 0, drops_curbd = 0, drops_clients = 0;
  std::string config;
  Stats mask_latency;
  CallLog checks;
  std::optional<ServiceHealth> health;
  std::vector<std::string> inconsistencies, errors;
  int exit_code = 0;
};

SoakRun RunSoak(const SoakOptions& o, const std::string& backend, int domain, const Workload& w, const Expected& e) {
  SoakRun r;
  r.backend = backend;
  r.minutes = o.minutes;
  r.clients = o.clients;
  r.load_start = LoadAverage();
  CurbdSpec spec;
  spec.backend = backend;
  spec.model_dir = o.model_dir;
  spec.buffered_profile = o.buffered_profile;
  r.config = spec.Describe();
  auto server = StartCurbd(domain, spec);
  if (!server.ok()) {
    r.errors.push_back(server.status().ToString());
    return r;
  }
  const pid_t pid = server->pid();
  std::vector<std::unique_ptr<client::Client>> clients;
  std::vector<ReplyIdCheck> ids;
  for (int i = 0; i < o.clients; ++i) {
    auto c = CreateClient(domain, "curb_soak_" + std::to_string(i), false, o.buffered_profile);
    if (!c.ok() || !WaitForCurbd(**c, *server, 60s).ok()) {
      r.errors.push_back("soak client did not connect");
      return r;
    }
    clients.push_back(std::move(c).value());
    ids.emplace_back("curb_soak_" + std::to_string(i));
  }
  constexpr double kStampBase = 1.0e6;
  std::mutex mu;
  std::vector<Clock::time_point> published_at;
  std::vector<double> latency;
  published_at.reserve(static_cast<size_t>(o.minutes * 60 * 20 + 100));
  auto sub = clients[0]->SubscribeDrivableArea([&](const DrivableMask& m) {
    const auto now = Clock::now();
    const long index = std::lround(m.stamp_s - kStampBase);
    std::lock_guard<std::mutex> lock(mu);
    ++r.masks;
    if (index >= 0 && index < static_cast<long>(published_at.size())) {
      latency.push_back(Ms(now - published_at[static_cast<size_t>(index)]));
    }
  });
  if (!sub.ok()) {
    r.errors.push_back(sub.status().ToString());
    return r;
  }
  const UdpCounters udp0 = ReadUdpCounters();
  const long long drops_curbd0 = UdpSocketDrops(pid), drops_clients0 = UdpSocketDrops(0);
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.minutes * 60));
  std::atomic<bool> stop{false};
  std::vector<CallLog> logs(clients.size());
  std::vector<std::thread> threads;
  std::string publish_error;
  threads.emplace_back([&] {  // scenes at 20 Hz
    auto next = start;
    for (long n = 0; n < 100000000 && !stop && Clock::now() < end; ++n) {
      Scene scene = w.cases[static_cast<size_t>(n) % w.cases.size()].scene;
      {
        std::lock_guard<std::mutex> lock(mu);
        scene.stamp_s = kStampBase + static_cast<double>(published_at.size());
        published_at.push_back(Clock::now());
      }
      if (Status st = clients[0]->PublishScene(scene); !st.ok()) {
        publish_error = st.ToString();
        return;
      }
      next += 50ms;
      if (Clock::now() > next + 50ms) next = Clock::now();
      std::this_thread::sleep_until(next);
    }
  });
  for (size_t i = 0; i < clients.size(); ++i) {  // checks at 10 Hz from each client
    threads.emplace_back([&, i] {
      auto next = start + std::chrono::milliseconds(25 * static_cast<int>(i));
      for (long n = 0; n < 100000000 && !stop && Clock::now() < end; ++n) {
        std::this_thread::sleep_until(next);
        const size_t k = (i * 13 + static_cast<size_t>(n)) % w.cases.size();
        if (!Call(*clients[i], ids[i], w, e, k, std::chrono::milliseconds(o.deadline_ms), &logs[i])) return;
        next += 100ms;
        if (Clock::now() > next + 100ms) next = Clock::now();
      }
    });
  }
  bool died = false;
  for (long s = 0; s < 100000 && Clock::now() < end; ++s) {  // RSS every 10 s, curbd alive every 1 s
    const double t = std::chrono::duration<double>(Clock::now() - start).count();
    if (s % 10 == 0) r.rss.emplace_back(t, ReadMemory(pid).rss_mb);
    if (!server->Running()) {
      died = true;
      break;
    }
    std::this_thread::sleep_until(std::min(end, start + std::chrono::seconds(s + 1)));
  }
  r.rss.emplace_back(std::chrono::duration<double>(Clock::now() - start).count(), ReadMemory(pid).rss_mb);
  stop = true;
  for (auto& t : threads) t.join();
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  r.load_end = LoadAverage();
  const UdpCounters udp1 = ReadUdpCounters();
  r.udp_in = udp1.in_datagrams - udp0.in_datagrams;
  r.udp_dropped = udp1.rcvbuf_errors - udp0.rcvbuf_errors;
  r.drops_curbd = UdpSocketDrops(pid) - drops_curbd0;
  r.drops_clients = UdpSocketDrops(0) - drops_clients0;
  for (const auto& l : logs) r.checks.Merge(l);
  for (const auto& err : r.checks.errors) r.errors.push_back("soak: " + err);
  if (!publish_error.empty()) r.errors.push_back("PublishScene: " + publish_error);
  if (died || !server->Running()) {
    r.errors.push_back("curbd died during the soak: " + server->Log());
    return r;
  }
  r.hwm = ReadMemory(pid).hwm_mb;
  std::this_thread::sleep_for(500ms);  // the last masks
  clients[0]->Unsubscribe(*sub);
  {
    std::lock_guard<std::mutex> lock(mu);
    r.published = static_cast<long>(published_at.size());
    r.mask_latency = Summarise(latency);
  }
  r.first = r.min = r.max = r.rss.front().second;
  for (const auto& [t, mb] : r.rss) {
    r.min = std::min(r.min, mb);
    r.max = std::max(r.max, mb);
  }
  r.last = r.rss.back().second;
  double warm_max = -1;
  r.warm = -1;
  for (const auto& [t, mb] : r.rss) {
    if (t < 60.0) continue;
    if (r.warm < 0) r.warm = mb;
    warm_max = std::max(warm_max, mb);
  }
  if (r.warm >= 0) {
    r.growth = r.last - r.warm;
    r.growth_max = warm_max - r.warm;
  }
  auto h = SettledHealth(*clients.front(), WallNowS() + 0.3, 15s);
  if (!h.ok()) {
    r.errors.push_back("health: " + h.status().ToString());
  } else {
    r.health = *h;
    if (h->scenes_received != static_cast<std::uint64_t>(r.published)) {
      r.inconsistencies.push_back("scenes_received " + std::to_string(h->scenes_received) + " != published " +
                                  std::to_string(r.published));
    }
    if (h->areas_published + h->scenes_dropped != h->scenes_received) {
      r.inconsistencies.push_back("areas_published + scenes_dropped != scenes_received");
    }
    if (static_cast<std::uint64_t>(r.masks) != h->areas_published) {
      r.inconsistencies.push_back("masks received " + std::to_string(r.masks) + " != areas_published " +
                                  std::to_string(h->areas_published));
    }
    // Scenes and masks are latest-wins topics (KEEP_LAST 1): a difference there is reported, the
    // request counters must agree.
    if (const std::string d = CompareCounters(*h, r.checks.tally); !d.empty()) {
      r.inconsistencies.push_back(d);
      r.errors.push_back("curbd's request counters disagree with the clients': " + d);
    }
  }
  clients.clear();
  r.exit_code = server->Stop(SIGTERM);
  if (r.exit_code != 0) r.errors.push_back("curbd exited with " + std::to_string(r.exit_code));
  return r;
}

void PrintSoak(const SoakRun& r) {
  const Tally& t = r.checks.tally;
  std::printf(
      "\n== soak: backend %s, %s, %.1f min: scenes at 20 Hz + checks at 10 Hz from %d "
      "clients; load average %s at start, %s at end\n",
      r.backend.c_str(), r.config.c_str(), r.seconds / 60.0, r.clients, r.load_start.c_str(), r.load_end.c_str());
  std::printf(
      "  %-46s first %.1f, min %.1f, max %.1f, last %.1f MB; after the 1 min warm-up: %.1f -> %.1f MB, growth "
      "%+.2f MB (max %+.2f; target < 5 MB); VmHWM %.1f MB\n",
      "curbd RSS (every 10 s)", r.first, r.min, r.max, r.last, r.warm, r.last, r.growth, r.growth_max, r.hwm);
  std::printf("  %-46s", "  samples (s: MB)");
  for (const auto& [s, mb] : r.rss) std::printf(" %.0f:%.1f", s, mb);
  std::printf("\n  %-46s %ld published, %ld masks received (%.1f /s)\n", "scenes", r.published, r.masks,
              r.seconds > 0 ? r.masks / r.seconds : 0.0);
  Line("  scene -> mask latency", r.mask_latency);
  const std::uint64_t errors = t.calls() - t[Outcome::kOk] - t[Outcome::kShed];
  std::printf(
      "  %-46s %llu calls: %llu OK, %llu shed, %llu other errors (target 0): deadline by curbd %llu, no reply "
      "%llu, unavailable %llu, other %llu; %ld late\n",
      "checks", U(t.calls()), U(t[Outcome::kOk]), U(t[Outcome::kShed]), U(errors), U(t[Outcome::kServerDeadline]),
      U(t[Outcome::kClientTimeout]), U(t[Outcome::kUnavailable] + t[Outcome::kUnsent]), U(t[Outcome::kOther]),
      r.checks.late);
  Line("  OK round trip", Summarise(r.checks.ms[0]));
  std::printf(
      "  %-46s %lld received, %lld dropped (receive buffer full; all processes); of them on curbd's "
      "sockets %lld, on the clients' %lld\n",
      "UDP datagrams on this host", r.udp_in, r.udp_dropped, r.drops_curbd, r.drops_clients);
  std::printf("  %-46s %ld compared with in-process, %ld differ\n", "  verdicts", r.checks.verified,
              r.checks.mismatched);
  if (r.health) {
    const ServiceHealth& h = *r.health;
    std::printf(
        "  %-46s scenes_received %llu, scenes_dropped %llu, areas_published %llu, ok %llu, failed %llu, "
        "rejected %llu, replies_dropped %llu, samples_rejected %llu -> %s\n",
        "curbd health", U(h.scenes_received), U(h.scenes_dropped), U(h.areas_published), U(h.requests_ok),
        U(h.requests_failed), U(h.requests_rejected), U(h.replies_dropped), U(h.samples_rejected),
        r.inconsistencies.empty() ? "consistent with the clients" : "INCONSISTENT:");
    for (const auto& i : r.inconsistencies) std::printf("    %s\n", i.c_str());
  }
  for (const auto& [k, v] : r.checks.first_message) std::printf("  first %s: %s\n", k.c_str(), v.c_str());
  for (const auto& e : r.errors) std::printf("  ERROR: %s\n", e.c_str());
}

std::string JsonSoak(const SoakRun& r) {
  std::ostringstream j;
  j << "{\"backend\": " << JsonString(r.backend) << ", \"seconds\": " << r.seconds
    << ", \"load_average_start\": " << JsonString(r.load_start) << ", \"load_average_end\": " << JsonString(r.load_end)
    << ", \"rss_mb\": {\"first\": " << r.first << ", \"min\": " << r.min << ", \"max\": " << r.max
    << ", \"last\": " << r.last << ", \"after_warm_up\": " << r.warm << ", \"growth\": " << r.growth
    << ", \"growth_max\": " << r.growth_max << ", \"vmhwm\": " << r.hwm << ", \"samples\": [";
  for (size_t i = 0; i < r.rss.size(); ++i)
    j << (i ? ", " : "") << "[" << r.rss[i].first << ", " << r.rss[i].second << "]";
  j << "]}, \"scenes_published\": " << r.published << ", \"masks_received\": " << r.masks
    << ", \"mask_latency\": " << JsonStats(r.mask_latency) << ", \"checks\": " << r.checks.tally.Json()
    << ", \"check_ok\": " << JsonStats(Summarise(r.checks.ms[0])) << ", \"late_calls\": " << r.checks.late
    << ", \"verified\": " << r.checks.verified << ", \"mismatched\": " << r.checks.mismatched
    << ", \"udp_datagrams_received\": " << r.udp_in << ", \"udp_datagrams_dropped_rcvbuf\": " << r.udp_dropped
    << ", \"udp_drops_curbd_sockets\": " << r.drops_curbd << ", \"udp_drops_client_sockets\": " << r.drops_clients
    << ", \"config\": " << JsonString(r.config) << ", \"health\": " << (r.health ? JsonHealth(*r.health) : "null")
    << ", \"exit_code\": " << r.exit_code << ", \"errors\": [";
  for (size_t i = 0; i < r.errors.size(); ++i) j << (i ? ", " : "") << JsonString(r.errors[i]);
  j << "]}";
  return j.str();
}

}  // namespace

std::vector<std::string> Soak(const SoakOptions& o, const std::string& backend, int domain, const Workload& w,
                              const Expected& e, std::ostream& json) {
  const SoakRun r = RunSoak(o, backend, domain, w, e);
  PrintSoak(r);
  json << JsonSoak(r);
  return r.errors;
}

// ---- part 3: security cost ---------------------------------------------------------------------

namespace {

struct SecurityMode {
  const char* label;
  bool secure;
  int domain;
  std::optional<testing::CurbdProcess> server;
  std::unique_ptr<client::Client> client;
  std::optional<ReplyIdCheck> ids;
  double connect_ms = 0;
  std::vector<double> sliced, full, sliced_transport, full_transport, mask;
  Memory memory;
};

struct SecurityRun {
  std::string backend, load_start, load_end;
  int rounds = 0;
  SecurityMode modes[2] = {{"off", false, 0, {}, {}, {}, 0, {}, {}, {}, {}, {}, {}},
                           {"on", true, 0, {}, {}, {}, 0, {}, {}, {}, {}, {}, {}}};
  std::vector<std::string> errors;
};

// One round of one mode: 40 checks at the slice times, 20 at full resolution, 10 scenes -> masks.
Status SecurityRound(SecurityMode& m, const Workload& w, const Expected& e, bool record, std::mutex& mu,
                     std::condition_variable& cv, std::map<long, Clock::time_point>& arrived, long* next_stamp) {
  for (int i = 0; i < 60; ++i) {
    const size_t k = static_cast<size_t>(i) % w.cases.size();
    const bool full = i >= 40;
    m.ids->OnCall();
    auto r = m.client->Check(w.cases[k].scene, full ? w.cases[k].candidates : w.sliced[k], 2s);
    if (!r.ok()) return r.status().WithContext(std::string("security ") + m.label + " check");
    if (const std::string err = m.ids->OnOk(r->request_id); !err.empty()) return InternalError(err);
    if (!SameVerdicts(r->verdicts, full ? e.full[k] : e.sliced[k])) {
      return InternalError(std::string("security ") + m.label + ": verdicts of case " + std::to_string(k) + " differ");
    }
    if (!record) continue;
    (full ? m.full : m.sliced).push_back(r->round_trip_s * 1e3);
    (full ? m.full_transport : m.sliced_transport)
        .push_back((r->round_trip_s - r->compute_time_s - r->queue_time_s) * 1e3);
  }
  for (int i = 0; i < 10; ++i) {
    Scene scene = w.cases[static_cast<size_t>(i) % w.cases.size()].scene;
    const long stamp = (*next_stamp)++;
    scene.stamp_s = 2.0e6 + static_cast<double>(stamp);
    const auto t0 = Clock::now();
    CURB_RETURN_IF_ERROR(m.client->PublishScene(scene));
    std::unique_lock<std::mutex> lock(mu);
    if (!cv.wait_for(lock, 5s, [&] { return arrived.count(stamp) > 0; })) {
      return DeadlineExceededError(std::string("security ") + m.label + ": no mask within 5 s of a scene");
    }
    if (record) m.mask.push_back(Ms(arrived[stamp] - t0));
  }
  return Status::Ok();
}

SecurityRun RunSecurity(int rounds, int domain, const Workload& w, const Expected& e) {
  SecurityRun r;
  r.backend = "rule_based";
  r.rounds = rounds;
  r.load_start = LoadAverage();
  if (Status st = EnsurePki(); !st.ok()) {
    r.errors.push_back(st.ToString());
    return r;
  }
  std::mutex mu;
  std::condition_variable cv;
  std::map<long, Clock::time_point> arrived;
  std::vector<int> subs;
  for (int i = 0; i < 2; ++i) {
    SecurityMode& m = r.modes[i];
    m.domain = domain + i;
    CurbdSpec spec;
    spec.secure = m.secure;
    auto p = StartCurbd(m.domain, spec);
    if (!p.ok()) {
      r.errors.push_back(p.status().ToString());
      return r;
    }
    m.server.emplace(std::move(p).value());
    {  // curbd up first: the connect time below is the client's alone
      auto first = CreateClient(m.domain, std::string("curb_sec_first_") + m.label, m.secure);
      if (!first.ok() || !WaitForCurbd(**first, *m.server, 60s).ok()) {
        r.errors.push_back(std::string("security ") + m.label + ": curbd did not come up: " + m.server->Log());
        return r;
      }
    }
    const std::string name = std::string("curb_sec_") + m.label;
    const auto t0 = Clock::now();
    auto c = CreateClient(m.domain, name, m.secure);
    if (!c.ok()) {
      r.errors.push_back(c.status().ToString());
      return r;
    }
    m.client = std::move(c).value();
    if (Status st = WaitForCurbd(*m.client, *m.server, 60s); !st.ok()) {
      r.errors.push_back(std::string("security ") + m.label + ": " + st.ToString());
      return r;
    }
    m.connect_ms = Ms(Clock::now() - t0);
    m.ids.emplace(name);
    auto sub = m.client->SubscribeDrivableArea([&](const DrivableMask& mask) {
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(mu);
      arrived.emplace(std::lround(mask.stamp_s - 2.0e6), now);
      cv.notify_all();
    });
    if (!sub.ok()) {
      r.errors.push_back(sub.status().ToString());
      return r;
    }
  }
  long next_stamp = 0;
  for (int round = 0; round <= rounds && r.errors.empty(); ++round) {  // round 0 warms up
    for (int j = 0; j < 2 && r.errors.empty(); ++j) {
      SecurityMode& m = r.modes[(round + j) % 2];  // which mode goes first alternates
      if (Status st = SecurityRound(m, w, e, round > 0, mu, cv, arrived, &next_stamp); !st.ok()) {
        r.errors.push_back(st.ToString());
      }
    }
  }
  r.load_end = LoadAverage();
  for (SecurityMode& m : r.modes) {
    m.memory = ReadMemory(m.server->pid());
    if (!m.server->Running()) r.errors.push_back(std::string("security ") + m.label + ": curbd died");
    m.client.reset();
  }
  for (SecurityMode& m : r.modes) {
    const int code = m.server->Stop(SIGTERM);
    if (code != 0)
      r.errors.push_back(std::string("security ") + m.label + ": curbd exited with " + std::to_string(code));
  }
  return r;
}

void PrintSecurity(const SecurityRun& r, std::ostream& json) {
  std::printf(
      "\n== security cost: rule_based, config/fastdds_loopback.xml (off) vs %s (on, roles curbd/planner), "
      "%d rounds alternating which goes first (+1 warm-up); load average %s at start, %s at end\n",
      kSecureProfile, r.rounds, r.load_start.c_str(), r.load_end.c_str());
  struct Measure {
    const char* name;
    std::vector<double> SecurityMode::*values;
  };
  const Measure measures[] = {{"check 91 x 11 poses round trip", &SecurityMode::sliced},
                              {"  of which transport (- queue - compute)", &SecurityMode::sliced_transport},
                              {"check 91 x 51 poses round trip", &SecurityMode::full},
                              {"  of which transport (- queue - compute)", &SecurityMode::full_transport},
                              {"scene published -> mask received", &SecurityMode::mask}};
  json << "{\"backend\": \"rule_based\", \"rounds\": " << r.rounds
       << ", \"load_average_start\": " << JsonString(r.load_start)
       << ", \"load_average_end\": " << JsonString(r.load_end) << ", \"measures\": [";
  bool first = true;
  for (const Measure& me : measures) {
    const Stats off = Summarise(r.modes[0].*me.values), on = Summarise(r.modes[1].*me.values);
    Line((std::string(me.name) + " (off)").c_str(), off);
    Line((std::string(me.name) + " (on)").c_str(), on);
    const double p50 = off.p50_ms > 0 ? on.p50_ms / off.p50_ms : 0, p99 = off.p99_ms > 0 ? on.p99_ms / off.p99_ms : 0;
    std::printf("  %-46s p50 %.2fx (%+.3f ms)  p99 %.2fx (%+.3f ms)\n", "    on / off", p50, on.p50_ms - off.p50_ms,
                p99, on.p99_ms - off.p99_ms);
    json << (first ? "" : ", ") << "{\"measure\": " << JsonString(me.name) << ", \"off\": " << JsonStats(off)
         << ", \"on\": " << JsonStats(on) << ", \"p50_ratio\": " << p50 << ", \"p99_ratio\": " << p99 << "}";
    first = false;
  }
  json << "]";
  for (const SecurityMode& m : r.modes) {
    std::printf("  %-46s %.1f ms; curbd RSS %.1f MB (VmHWM %.1f)\n",
                (std::string("Client::Create -> WaitForServer OK (") + m.label + ")").c_str(), m.connect_ms,
                m.memory.rss_mb, m.memory.hwm_mb);
    json << ", \"connect_ms_" << m.label << "\": " << m.connect_ms << ", \"curbd_rss_" << m.label
         << "\": " << JsonMemory(m.memory);
  }
  json << ", \"errors\": [";
  for (size_t i = 0; i < r.errors.size(); ++i) {
    std::printf("  ERROR: %s\n", r.errors[i].c_str());
    json << (i ? ", " : "") << JsonString(r.errors[i]);
  }
  json << "]}";
}

}  // namespace

std::vector<std::string> SecurityCost(int rounds, int domain, const Workload& w, const Expected& e,
                                      std::ostream& json) {
  const SecurityRun r = RunSecurity(rounds, domain, w, e);
  PrintSecurity(r, json);
  return r.errors;
}

}  // namespace curb::bench
