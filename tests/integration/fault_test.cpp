// Faults with real processes: curbd killed (SIGKILL) and restarted under load from several
// clients, curbd frozen (SIGSTOP) past the deadlines, clients killed mid-request and a requester
// that never reads its replies, and start-up faults (corrupt model files, bad profiles). Every
// DDS participant uses config/fastdds_loopback.xml (participant lease 1 s).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <fcntl.h>
#include <filesystem>
#include <optional>
#include <fstream>
#include <mutex>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/wire.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curbd_process.hpp"
#include "raw_writer.hpp"

extern char** environ;

namespace curb {
namespace {

using namespace std::chrono_literals;
using Steady = std::chrono::steady_clock;
using testing::CurbdProcess;

double Ms(Steady::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// Real scenes with the rule-based oracle's verdicts: what every OK reply must say.
struct Expected {
  testing::SceneCase scene_case;
  std::vector<TrajectoryVerdict> verdicts;
};

const std::vector<Expected>& Cases() {
  static const std::vector<Expected> cases = [] {
    std::vector<Expected> out;
    auto c = testing::LoadSceneCases(24);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    if (!c.ok()) return out;
    auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
    auto oracle = RuleBasedOracle::Create(*cfg);
    for (auto& sc : *c) {
      auto road = RoadModel::Create(sc.scene.road);
      auto v = oracle->Check(sc.scene, *road, sc.candidates, {});
      EXPECT_TRUE(v.ok());
      out.push_back({sc, *v});
    }
    return out;
  }();
  return cases;
}

bool SameVerdicts(const std::vector<TrajectoryVerdict>& a, const std::vector<TrajectoryVerdict>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].is_valid != b[i].is_valid || a[i].first_violation_index != b[i].first_violation_index ||
        a[i].reason != b[i].reason) {
      return false;
    }
  }
  return true;
}

std::unique_ptr<client::Client> Connect(int domain, const std::string& name = "curb_client") {
  client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = testing::LoopbackProfile();
  o.name = name;
  auto c = client::Client::Create(o);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? std::move(c).value() : nullptr;
}

// Waits until curbd's log says it serves; the time it did, or nullopt.
std::optional<Steady::time_point> WaitServing(const CurbdProcess& p, std::chrono::seconds timeout) {
  const auto until = Steady::now() + timeout;
  while (Steady::now() < until) {
    if (p.Log().find("serving on domain") != std::string::npos) return Steady::now();
    std::this_thread::sleep_for(2ms);
  }
  return std::nullopt;
}

// What the clients' calls saw, shared by the calling threads.
struct CallLog {
  std::mutex mu;
  std::uint64_t ok = 0, unavailable = 0, deadline = 0, shed = 0, other = 0, wrong = 0, late = 0;
  double max_over_deadline_ms = -1e9;
  std::vector<double> unavailable_ms;       // durations of UNAVAILABLE calls
  std::vector<Steady::time_point> fast_unavailable_at;  // ends of UNAVAILABLE calls under 5 ms
  std::vector<Steady::time_point> ok_at;
  std::string first_other;
  std::string last_unavailable;
};

// One client calling Check back to back with `timeout` until `stop`.
void CallLoop(client::Client& client, int seed, std::chrono::milliseconds timeout, std::chrono::milliseconds slack,
              const std::atomic<bool>& stop, CallLog& log) {
  std::size_t n = static_cast<std::size_t>(seed);
  while (!stop.load()) {
    const Expected& e = Cases()[n++ % Cases().size()];
    const auto t0 = Steady::now();
    auto r = client.Check(e.scene_case.scene, e.scene_case.candidates, timeout);
    const auto t1 = Steady::now();
    const double ms = Ms(t1 - t0);
    bool failed_fast = false;
    {
      std::lock_guard<std::mutex> lock(log.mu);
      log.max_over_deadline_ms = std::max(log.max_over_deadline_ms, ms - Ms(timeout));
      if (ms > Ms(timeout + slack)) ++log.late;
      if (r.ok()) {
        ++log.ok;
        log.ok_at.push_back(t1);
        if (!SameVerdicts(r->verdicts, e.verdicts)) ++log.wrong;
        continue;
      }
      switch (r.status().code()) {
        case StatusCode::kUnavailable:
          ++log.unavailable;
          log.last_unavailable = r.status().message();
          log.unavailable_ms.push_back(ms);
          if (ms < 5.0) log.fast_unavailable_at.push_back(t1);
          failed_fast = true;
          break;
        case StatusCode::kDeadlineExceeded:
          ++log.deadline;
          break;
        case StatusCode::kResourceExhausted:  // curbd busy (shed_wait_factor): an answer, at once
          ++log.shed;
          break;
        default:
          if (log.other++ == 0) log.first_other = r.status().ToString();
      }
    }
    if (failed_fast) std::this_thread::sleep_for(1ms);  // do not spin on fast failures
  }
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

TEST(Faults, KilledAndRestartedTenTimesWithoutAHungCallOrAWrongReply) {
  constexpr int kDomain = 151;
  constexpr int kClients = 4;
  constexpr int kCycles = 10;
  const auto timeout = 300ms;
  const auto slack = 150ms;  // the client's deadline grace (50 ms) and its reaper's wake-up
  ASSERT_GE(Cases().size(), 20u);
  auto started = CurbdProcess::Start(kDomain);
  ASSERT_TRUE(started.ok());
  std::optional<CurbdProcess> server;
  server.emplace(std::move(started).value());
  std::vector<std::unique_ptr<client::Client>> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(Connect(kDomain, "fault_client_" + std::to_string(i)));
    ASSERT_NE(clients.back(), nullptr);
    ASSERT_TRUE(clients.back()->WaitForServer(10s).ok()) << server->Log();
  }
  CallLog log;
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&, i] { CallLoop(*clients[static_cast<std::size_t>(i)], i * 5, timeout, slack, stop, log); });
  }
  std::vector<double> detect_ms, recover_ms;
  // Joins the callers however the test ends.
  struct Joiner {
    std::atomic<bool>& stop;
    std::vector<std::thread>& threads;
    ~Joiner() {
      stop = true;
      for (auto& t : threads) {
        if (t.joinable()) t.join();
      }
    }
  } joiner{stop, threads};
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    std::this_thread::sleep_for(400ms);
    const auto killed = Steady::now();
    server->Stop(SIGKILL);
    // Gone: calls fail fast (under 5 ms) with UNAVAILABLE from some time after the kill.
    std::optional<Steady::time_point> known;
    while (!known && Steady::now() < killed + 5s) {
      std::this_thread::sleep_for(5ms);
      std::lock_guard<std::mutex> lock(log.mu);
      for (auto t : log.fast_unavailable_at) {
        if (t > killed) {
          known = t;
          break;
        }
      }
    }
    if (!known) {
      std::lock_guard<std::mutex> lock(log.mu);
      ADD_FAILURE() << "cycle " << cycle << ": no fast UNAVAILABLE within 5 s of the kill; calls: " << log.ok
                    << " ok, " << log.unavailable << " unavailable (p50 " << Percentile(log.unavailable_ms, 0.5)
                    << " ms), " << log.deadline << " deadline, " << log.other << " other (" << log.first_other << ")";
    } else {
      detect_ms.push_back(Ms(*known - killed));
    }
    std::this_thread::sleep_for(200ms);
    // Restarted on the same domain: the same Client objects succeed again.
    auto restarted = CurbdProcess::Start(kDomain);
    ASSERT_TRUE(restarted.ok());
    server.reset();
    server.emplace(std::move(restarted).value());
    auto ready = WaitServing(*server, 30s);
    ASSERT_TRUE(ready.has_value()) << server->Log();
    std::optional<Steady::time_point> back;
    while (!back && Steady::now() < *ready + 10s) {
      std::this_thread::sleep_for(5ms);
      std::lock_guard<std::mutex> lock(log.mu);
      for (auto t : log.ok_at) {
        if (t > *ready) {
          back = t;
          break;
        }
      }
    }
    if (!back) {
      std::lock_guard<std::mutex> lock(log.mu);
      ADD_FAILURE() << "cycle " << cycle << ": no OK reply within 10 s of READY (last UNAVAILABLE: "
                    << log.last_unavailable << "); calls: " << log.ok << " ok, "
                    << log.unavailable << " unavailable, " << log.deadline << " deadline, " << log.other << " other ("
                    << log.first_other << ")\n"
                    << server->Log();
      return;
    }
    recover_ms.push_back(Ms(*back - *ready));
  }
  std::this_thread::sleep_for(300ms);
  stop = true;
  for (auto& t : threads) t.join();
  std::lock_guard<std::mutex> lock(log.mu);
  std::printf("%d kill/restart cycles, %d clients: %llu OK, %llu UNAVAILABLE (p50 %.2f ms, p99 %.2f ms), %llu "
              "DEADLINE_EXCEEDED, %llu RESOURCE_EXHAUSTED, %llu other, %llu wrong, %llu late; latest end past the deadline %+.1f ms; gone known "
              "after p50 %.0f / max %.0f ms; OK again after READY p50 %.0f / max %.0f ms\n",
              kCycles, kClients, (unsigned long long)log.ok, (unsigned long long)log.unavailable,
              Percentile(log.unavailable_ms, 0.5), Percentile(log.unavailable_ms, 0.99),
              (unsigned long long)log.deadline, (unsigned long long)log.shed, (unsigned long long)log.other,
              (unsigned long long)log.wrong,
              (unsigned long long)log.late, log.max_over_deadline_ms, Percentile(detect_ms, 0.5),
              *std::max_element(detect_ms.begin(), detect_ms.end()), Percentile(recover_ms, 0.5),
              *std::max_element(recover_ms.begin(), recover_ms.end()));
  EXPECT_EQ(log.wrong, 0u) << "a reply delivered to the wrong request";
  EXPECT_EQ(log.late, 0u) << "a call ended " << log.max_over_deadline_ms << " ms past its deadline";
  EXPECT_EQ(log.other, 0u) << log.first_other;
  EXPECT_GT(log.ok, 100u);
  EXPECT_GT(log.unavailable, 0u);
  // Documented targets (README, reliability): gone known within 1.5 s (lease 1 s), UNAVAILABLE
  // under 5 ms once known.
  EXPECT_LT(*std::max_element(detect_ms.begin(), detect_ms.end()), 1500.0);
  EXPECT_LT(Percentile(log.unavailable_ms, 0.5), 5.0);
  clients.clear();
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

// True once every thread of `pid` is stopped (state T in /proc/PID/task/*/stat).
bool WaitStopped(pid_t pid, std::chrono::milliseconds timeout) {
  const auto until = Steady::now() + timeout;
  while (Steady::now() < until) {
    bool all = true;
    for (const auto& t : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task")) {
      std::ifstream in(t.path() / "stat");
      std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const auto close = stat.rfind(')');
      if (close == std::string::npos || close + 2 >= stat.size() || stat[close + 2] != 'T') all = false;
    }
    if (all) return true;
    std::this_thread::sleep_for(1ms);
  }
  return false;
}

TEST(Faults, AFrozenServerTimesOutCleanlyAndItsBacklogIsNeverReturned) {
  constexpr int kDomain = 152;
  const auto timeout = 200ms;
  auto server = CurbdProcess::Start(kDomain);
  ASSERT_TRUE(server.ok());
  auto client = Connect(kDomain);
  ASSERT_TRUE(client->WaitForServer(10s).ok()) << server->Log();
  for (int i = 0; i < 5; ++i) {
    const Expected& e = Cases()[static_cast<std::size_t>(i)];
    auto r = client->Check(e.scene_case.scene, e.scene_case.candidates, timeout);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
  }
  const std::uint64_t unmatched_before = client->unmatched_replies();
  ASSERT_EQ(kill(server->pid(), SIGSTOP), 0);
  // kill() returns before every thread of curbd has stopped: wait for the state T.
  ASSERT_TRUE(WaitStopped(server->pid(), 2s)) << "curbd did not stop";
  // Frozen for 0.7 s, longer than the deadlines and shorter than the participant lease (1 s; a
  // freeze beyond the lease is a documented limitation, docs/service.md): every call ends by its
  // deadline plus the grace with DEADLINE_EXCEEDED.
  const auto frozen = Steady::now();
  int deadline_exceeded = 0;
  int unavailable = 0;
  while (Steady::now() < frozen + 700ms) {
    std::vector<std::future<Result<client::CheckReply>>> calls;
    std::vector<Steady::time_point> sent;
    for (int k = 0; k < 4; ++k) {
      const Expected& e = Cases()[static_cast<std::size_t>(k)];
      sent.push_back(Steady::now());
      calls.push_back(client->CheckAsync(e.scene_case.scene, e.scene_case.candidates, timeout));
    }
    for (std::size_t k = 0; k < calls.size(); ++k) {
      auto r = calls[k].get();
      const double ms = Ms(Steady::now() - sent[k]);
      ASSERT_FALSE(r.ok()) << "a reply from a frozen curbd";
      EXPECT_LT(ms, Ms(timeout) + 150.0) << r.status().ToString();
      if (r.status().code() == StatusCode::kDeadlineExceeded) ++deadline_exceeded;
      else if (r.status().code() == StatusCode::kUnavailable) ++unavailable;
      else ADD_FAILURE() << r.status().ToString();
    }
  }
  ASSERT_EQ(kill(server->pid(), SIGCONT), 0);
  // Back: new calls succeed with their own verdicts; the backlog's replies (to calls that gave up)
  // are dropped by the client, never returned.
  const auto until = Steady::now() + 10s;
  int ok = 0;
  while (Steady::now() < until && ok < 40) {
    const Expected& e = Cases()[static_cast<std::size_t>(ok) % Cases().size()];
    auto r = client->Check(e.scene_case.scene, e.scene_case.candidates, 500ms);
    if (!r.ok()) {
      std::this_thread::sleep_for(10ms);
      continue;
    }
    EXPECT_TRUE(SameVerdicts(r->verdicts, e.verdicts)) << "call " << ok;
    ++ok;
  }
  EXPECT_EQ(ok, 40) << server->Log();
  std::this_thread::sleep_for(300ms);
  const std::uint64_t stale = client->unmatched_replies() - unmatched_before;
  std::printf("frozen 0.7 s: %d DEADLINE_EXCEEDED, %d UNAVAILABLE; after SIGCONT %llu stale replies dropped by the "
              "client\n",
              deadline_exceeded, unavailable, static_cast<unsigned long long>(stale));
  EXPECT_GT(deadline_exceeded, 0);
  EXPECT_GT(stale, 0u) << "the requests sent before the lease ran out were answered after SIGCONT";
  client.reset();
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

long VmRssKiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// Round trips of `n` checks from one client, ms.
std::vector<double> RoundTrips(client::Client& client, int n) {
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const Expected& e = Cases()[static_cast<std::size_t>(i) % Cases().size()];
    const auto t0 = Steady::now();
    auto r = client.Check(e.scene_case.scene, e.scene_case.candidates, 1s);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    if (r.ok()) {
      EXPECT_TRUE(SameVerdicts(r->verdicts, e.verdicts));
    }
    ms.push_back(Ms(Steady::now() - t0));
  }
  return ms;
}

TEST(Faults, KilledClientsAndARequesterThatNeverReadsLeaveTheOthersServed) {
  constexpr int kDomain = 153;
  auto server = CurbdProcess::Start(kDomain);
  ASSERT_TRUE(server.ok());
  auto client = Connect(kDomain);
  ASSERT_TRUE(client->WaitForServer(10s).ok()) << server->Log();
  RoundTrips(*client, 20);  // warm-up
  const std::vector<double> quiet = RoundTrips(*client, 100);
  const long rss_before = VmRssKiB(server->pid());

  // A requester that never reads its replies: valid check requests at full rate from a
  // participant without reply readers.
  testing::RawWriters raw(kDomain, "never_reads");
  ASSERT_TRUE(raw.ok());
  const msgs::EndpointInfo& info = msgs::Info(msgs::Endpoint::kCheckRequest);
  auto* writer = raw.Writer(info.topic, info.type_name);
  ASSERT_NE(writer, nullptr);
  ASSERT_TRUE(testing::WaitMatched(writer, 1, 5s));
  std::atomic<bool> stop{false};
  std::atomic<std::size_t> abuser_sent{0};
  std::thread abuser([&] {
    std::size_t n = 0;
    while (!stop.load()) {
      const Expected& e = Cases()[n++ % Cases().size()];
      curb_msgs::srv::dds_::CheckTrajectories_Request_ req;
      req.request_id("never-reads-" + std::to_string(n));
      msgs::ToWire(e.scene_case.scene, &req.scene());
      msgs::ToWire(e.scene_case.candidates, &req.candidates());
      testing::Bytes bytes = testing::SerializeSample<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(req);
      writer->write(&bytes);
      ++abuser_sent;
      // 50 requests/s: little work for curbd, but each reply would have held a worker for
      // reply_match_timeout_s (1 s) had curbd waited for the missing reply reader.
      std::this_thread::sleep_for(20ms);
    }
  });
  const std::vector<double> loaded = RoundTrips(*client, 100);
  // At least 20 requests of the abuser (about 0.4 s), however fast the round trips were.
  while (abuser_sent.load() < 20) std::this_thread::sleep_for(10ms);
  stop = true;
  abuser.join();
  // Clients killed mid-request: `curb check` processes killed at staggered times.
  const auto& k = Cases()[0].scene_case;
  std::vector<pid_t> killed;
  for (int i = 0; i < 5; ++i) {
    std::vector<std::string> args = {std::string(CURB_BINARY_DIR) + "/bin/curb", "check", "--data",
                                     std::string(CURB_SOURCE_DIR) + "/data/ngsim/" + k.window + ".csv",
                                     "--vehicle", std::to_string(k.vehicle_id), "--frame", std::to_string(k.frame),
                                     "--domain", std::to_string(kDomain), "--profile", testing::LoopbackProfile()};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
    pid_t pid = -1;
    ASSERT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    killed.push_back(pid);
  }
  for (std::size_t i = 0; i < killed.size(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(60 * static_cast<int>(i)));
    kill(killed[i], SIGKILL);
    int status = 0;
    waitpid(killed[i], &status, 0);
  }
  const std::vector<double> after_kills = RoundTrips(*client, 100);
  std::this_thread::sleep_for(1500ms);  // the deferred replies of the abuser expire
  const std::vector<double> after = RoundTrips(*client, 50);
  const long rss_after = VmRssKiB(server->pid());
  auto health = client->GetHealth(2s);
  ASSERT_TRUE(health.ok());
  std::printf("check round trip p50/p99 ms: quiet %.2f/%.2f, with a requester that never reads %.2f/%.2f, after 5 "
              "clients were killed %.2f/%.2f, afterwards %.2f/%.2f; curbd RSS %.1f -> %.1f MB; %llu replies dropped\n",
              Percentile(quiet, 0.5), Percentile(quiet, 0.99), Percentile(loaded, 0.5), Percentile(loaded, 0.99),
              Percentile(after_kills, 0.5), Percentile(after_kills, 0.99), Percentile(after, 0.5),
              Percentile(after, 0.99), rss_before / 1024.0, rss_after / 1024.0,
              static_cast<unsigned long long>(health->replies_dropped));
  EXPECT_GT(health->replies_dropped, 0u) << "the abuser's replies were dropped, not waited for";
  // No request waits for the abuser's missing reader: had curbd held a worker for
  // reply_match_timeout_s (1 s) per such reply, the others' calls would queue behind them for
  // most of a second. Below half of that, with the others' latency measured by the benchmark
  // (curb_bench_service), not here: this machine's load moves p99 by tens of ms.
  EXPECT_LT(Percentile(loaded, 0.99), 500.0);
  EXPECT_LT(Percentile(after_kills, 0.99), 500.0);
  EXPECT_LT(Percentile(after, 0.99), 500.0);
  EXPECT_LT(rss_after - rss_before, 100 * 1024) << "curbd's RSS grew by more than 100 MB";
  client.reset();
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

// Copies models/default into a fresh directory and returns it.
std::string CopyOfShippedModel(const std::string& name) {
  const std::string dir = testing::WriteTempFile(name, "");
  std::filesystem::remove(dir);
  std::filesystem::copy(std::string(CURB_SOURCE_DIR) + "/models/default", dir, std::filesystem::copy_options::recursive);
  return dir;
}

TEST(Faults, StartUpFaultsExitNonZeroNamingTheCause) {
  constexpr int kDomain = 154;
  struct Case {
    std::string what;
    std::vector<std::string> args;
    std::string named;
  };
  std::vector<Case> cases;
  {  // one flipped byte in g.pt
    const std::string dir = CopyOfShippedModel("flipped_g");
    std::fstream f(dir + "/g.pt", std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(1000);
    char c = 0;
    f.read(&c, 1);
    c = static_cast<char>(c ^ 0x5a);
    f.seekp(1000);
    f.write(&c, 1);
    cases.push_back({"a flipped byte in g.pt", {"--backend", "learned", "--model-dir", dir}, "g.pt"});
  }
  {  // truncated vae.pt
    const std::string dir = CopyOfShippedModel("truncated_vae");
    std::filesystem::resize_file(dir + "/vae.pt", std::filesystem::file_size(dir + "/vae.pt") / 2);
    cases.push_back({"a truncated vae.pt", {"--backend", "learned", "--model-dir", dir}, "vae.pt"});
  }
  {  // another format version
    const std::string dir = CopyOfShippedModel("old_format");
    std::ifstream in(dir + "/model.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("format_version:");
    ASSERT_NE(at, std::string::npos);
    text.replace(at, text.find('\n', at) - at, "format_version: 2");
    std::ofstream(dir + "/model.yaml") << text;
    cases.push_back({"model.yaml of format 2", {"--backend", "learned_dense", "--model-dir", dir}, "format"});
  }
  {  // a missing weight file
    const std::string dir = CopyOfShippedModel("missing_dense");
    std::filesystem::remove(dir + "/dense.pt");
    cases.push_back({"dense.pt missing", {"--backend", "learned_dense", "--model-dir", dir}, "dense.pt"});
  }
  const std::string garbage = testing::WriteTempFile("garbage_profile.xml", "<dds><profiles><participant");
  cases.push_back({"an invalid profile", {"--profile", garbage}, "garbage_profile.xml"});
  cases.push_back({"a missing profile", {"--profile", "/nonexistent/profile.xml"}, "/nonexistent/profile.xml"});
  const std::string unreadable = testing::WriteTempFile("unreadable_profile.xml", "<dds/>");
  std::filesystem::permissions(unreadable, std::filesystem::perms::none);
  if (getuid() != 0) {  // root reads anything
    cases.push_back({"an unreadable profile", {"--profile", unreadable}, "unreadable_profile.xml"});
  }
  std::vector<CurbdProcess> procs;
  for (const auto& c : cases) {
    auto p = CurbdProcess::Start(kDomain, "", c.args);
    ASSERT_TRUE(p.ok());
    procs.push_back(std::move(p).value());
  }
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(procs[i].Wait(60s), 1) << cases[i].what << ": " << procs[i].Log();
    EXPECT_NE(procs[i].Log().find(cases[i].named), std::string::npos) << cases[i].what << ": " << procs[i].Log();
    EXPECT_EQ(procs[i].Log().find("serving on domain"), std::string::npos) << cases[i].what;
  }
}

}  // namespace
}  // namespace curb
