// Scale-out of curbd (GitHub issue 18): 1, 2 and 4 replicas of one partition behind one Fast DDS
// Discovery Server, with --clients Client objects (default 16) calling Check back to back for
// --seconds each run, per backend. Every participant is on this machine: the discovery server
// (`fastdds discovery`) listens on 127.0.0.1, curbd and the clients use
// config/fastdds_discovery_client.xml restricted to 127.0.0.1 (a temporary copy with an interface
// whitelist) and find each other through the server (ROS_DISCOVERY_SERVER), DDS domains 186-187.
// Each client chooses one replica (curb/msgs/replica_choice.hpp); every OK reply is compared with
// the in-process verdicts and must answer the call just made. Prints, per backend and replica
// count: the host's cores, OK calls/s, p50/p99 of OK calls, shed share, deadline misses (by curbd
// or the client), late replies (to calls that had timed out), how the clients spread over the
// replicas, and every error. --json FILE writes the numbers. Asserts no timing: exits non-zero
// on real errors (a wrong verdict, a reply to another request, a call that never returns, a
// replica that dies).
//
//   curb_bench_fleet [--backends rule_based,learned_dense] [--model models/default] [--replicas 1,2,4]
//                    [--clients 16] [--seconds 10] [--deadline-ms 200] [--domain 186] [--json FILE]
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <atomic>
#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include "load_bench_support.hpp"

extern char** environ;

using namespace curb;
using namespace curb::bench;
using namespace std::chrono_literals;

namespace {

struct Options {
  std::vector<std::string> backends = {"rule_based", "learned_dense"};
  std::string model_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  std::vector<int> replicas = {1, 2, 4};
  int clients = 16;
  double seconds = 10.0;
  int deadline_ms = 200;
  int domain = 186;
  std::string json;
};

// config/fastdds_discovery_client.xml with its UDP transport confined to 127.0.0.1.
std::string LoopbackDiscoveryClientProfile() {
  std::ifstream in(std::string(CURB_SOURCE_DIR) + "/config/fastdds_discovery_client.xml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  const std::string anchor = "<type>UDPv4</type>";
  xml.replace(xml.find(anchor), anchor.size(), anchor + "<interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>");
  return testing::WriteTempFile("fastdds_discovery_client_loopback.xml", xml);
}

// A child process: the discovery server.
pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

struct FleetRun {
  std::string backend;
  int replicas = 0, clients = 0;
  double seconds = 0, ok_per_s = 0, shed_share = 0;
  Stats ok;
  Tally tally;
  std::map<std::uint32_t, int> clients_per_replica;  // by the replica's queue capacity (its id here)
  std::uint64_t unmatched = 0;  // replies during the run that answered no pending call (late ones included)
  std::vector<std::string> errors;
};

FleetRun Run(const Options& o, const std::string& backend, int replicas, int domain, const std::string& profile,
             const Workload& w, const Expected& e) {
  FleetRun r;
  r.backend = backend;
  r.replicas = replicas;
  r.clients = o.clients;
  const int port = 11811 + domain - 186 + 100;  // one server port per domain
  setenv("ROS_DISCOVERY_SERVER", ("127.0.0.1:" + std::to_string(port)).c_str(), 1);
  const pid_t ds = Spawn({"fastdds", "discovery", "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port)},
                         testing::WriteTempFile("fleet_discovery.log", ""));
  if (ds < 0) {
    r.errors.push_back("cannot start fastdds discovery (fastdds-tools)");
    return r;
  }
  std::vector<testing::CurbdProcess> servers;
  for (int i = 0; i < replicas; ++i) {
    // queue_capacity 64 + i: the replica's id in its health reports, nothing else differs.
    const std::string config = testing::WriteTempFile(
        "curbd_fleet.yaml", testing::CurbdConfigWith({{"partition", "fleet"}, {"queue_capacity", std::to_string(64 + i)},
                                                      {"backend", backend}}));
    std::vector<std::string> extra = {"--profile", profile};
    if (backend != "rule_based") extra.insert(extra.end(), {"--model-dir", o.model_dir});
    auto s = testing::CurbdProcess::Start(domain, config, extra);
    if (!s.ok()) {
      r.errors.push_back(s.status().ToString());
      break;
    }
    servers.push_back(std::move(s).value());
  }
  std::vector<std::unique_ptr<client::Client>> clients;
  std::vector<ReplyIdCheck> ids;
  for (int i = 0; i < o.clients && r.errors.empty(); ++i) {
    client::ClientOptions co;
    co.domain_id = domain;
    co.profile_file = profile;
    co.partition = "fleet";
    co.name = "curb_fleet_" + std::to_string(i);
    auto c = client::Client::Create(co);
    if (!c.ok()) {
      r.errors.push_back(c.status().ToString());
      break;
    }
    clients.push_back(std::move(c).value());
    ids.emplace_back(co.name);
  }
  // Every replica known before the clients settle on one (a client that knew one replica first
  // may move once it hears of the others).
  for (auto& c : clients) {
    if (!r.errors.empty()) break;
    if (Status st = c->WaitForServer(120s); !st.ok()) r.errors.push_back("client: " + st.ToString());
  }
  std::this_thread::sleep_for(2s);
  for (auto& c : clients) {
    if (!r.errors.empty()) break;
    auto h = c->GetHealth(5s);
    if (h.ok()) ++r.clients_per_replica[h->queue_capacity];
  }
  std::vector<CallLog> logs(clients.size());
  std::uint64_t unmatched_before = 0;  // e.g. a handshake of WaitForServer answered after its retry
  for (auto& c : clients) unmatched_before += c->unmatched_replies();
  if (r.errors.empty()) {
    const auto start = Clock::now() + 200ms;
    const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.seconds));
    std::vector<std::thread> threads;
    for (size_t i = 0; i < clients.size(); ++i) {
      threads.emplace_back([&, i] {
        std::this_thread::sleep_until(start);
        for (long n = 0; Clock::now() < end; ++n) {
          const size_t k = (i * 7 + static_cast<size_t>(n)) % w.cases.size();
          if (!Call(*clients[i], ids[i], w, e, k, std::chrono::milliseconds(o.deadline_ms), &logs[i])) return;
        }
      });
    }
    for (auto& t : threads) t.join();
    r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  }
  CallLog all;
  for (auto& l : logs) all.Merge(l);
  for (const auto& err : all.errors) r.errors.push_back(err);
  r.tally = all.tally;
  r.ok = Summarise(all.ms[static_cast<size_t>(Outcome::kOk)]);
  if (r.seconds > 0) r.ok_per_s = static_cast<double>(r.tally[Outcome::kOk]) / r.seconds;
  if (r.tally.calls() > 0) r.shed_share = static_cast<double>(r.tally[Outcome::kShed]) / static_cast<double>(r.tally.calls());
  if (r.tally[Outcome::kOther] > 0) r.errors.push_back(std::to_string(r.tally[Outcome::kOther]) + " calls with an unexpected status");
  for (auto& c : clients) r.unmatched += c->unmatched_replies();
  r.unmatched -= unmatched_before;
  // A reply to a call that already timed out in the client is unmatched too; without timeouts, an
  // unmatched reply can only be a second answer to one request.
  if (r.unmatched > 0 && r.tally[Outcome::kClientTimeout] == 0) {
    r.errors.push_back(std::to_string(r.unmatched) + " replies answered no pending call, and no call timed out: duplicate answers");
  }
  clients.clear();
  for (auto& s : servers) {
    if (!s.Running()) r.errors.push_back("a replica died: " + s.Log());
    if (const int rc = s.Stop(SIGTERM); rc != 0) r.errors.push_back("a replica exited " + std::to_string(rc));
  }
  kill(ds, SIGTERM);
  waitpid(ds, nullptr, 0);
  unsetenv("ROS_DISCOVERY_SERVER");
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--backends") o.backends = Split(v);
    else if (a == "--model") o.model_dir = v;
    else if (a == "--replicas") {
      o.replicas.clear();
      for (const auto& s : Split(v)) o.replicas.push_back(std::stoi(s));
    } else if (a == "--clients") o.clients = std::stoi(v);
    else if (a == "--seconds") o.seconds = std::stod(v);
    else if (a == "--deadline-ms") o.deadline_ms = std::stoi(v);
    else if (a == "--domain") o.domain = std::stoi(v);
    else if (a == "--json") o.json = v;
    else {
      std::fprintf(stderr, "curb_bench_fleet: unknown flag %s\n", a.c_str());
      return 2;
    }
  }
  auto w = LoadWorkload(60);
  if (!w.ok()) {
    std::fprintf(stderr, "curb_bench_fleet: %s\n", w.status().ToString().c_str());
    return 1;
  }
  const std::string profile = LoopbackDiscoveryClientProfile();
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("fleet: %d clients back to back, deadline %d ms, %.0f s per run, %u cores, load average %s\n", o.clients,
              o.deadline_ms, o.seconds, cores, LoadAverage().c_str());
  std::printf("%-14s %8s %10s %9s %9s %7s %9s %9s  %s\n", "backend", "replicas", "OK calls/s", "p50 ms", "p99 ms",
              "shed %", "timeouts", "late rep.", "clients per replica");
  std::ostringstream json;
  json << "{\"cores\": " << cores << ", \"clients\": " << o.clients << ", \"seconds\": " << o.seconds << ", \"runs\": [";
  std::vector<std::string> errors;
  bool first = true;
  int domain = o.domain;
  for (const auto& backend : o.backends) {
    auto e = ComputeExpected(backend, o.model_dir, *w, false);
    if (!e.ok()) {
      errors.push_back(backend + ": " + e.status().ToString());
      continue;
    }
    for (int n : o.replicas) {
      FleetRun r = Run(o, backend, n, domain, profile, *w, *e);
      domain = domain == o.domain ? o.domain + 1 : o.domain;  // alternate: no leftovers of the last run
      std::string spread;
      for (const auto& [id, count] : r.clients_per_replica) {
        if (!spread.empty()) spread += ' ';
        spread += std::to_string(count);
      }
      std::printf("%-14s %8d %10.1f %9.2f %9.2f %7.1f %9llu %9llu  %s\n", backend.c_str(), n, r.ok_per_s, r.ok.p50_ms,
                  r.ok.p99_ms, 100.0 * r.shed_share,
                  static_cast<unsigned long long>(r.tally[Outcome::kClientTimeout] + r.tally[Outcome::kServerDeadline]),
                  static_cast<unsigned long long>(r.unmatched), spread.c_str());
      std::fflush(stdout);
      json << (first ? "" : ", ") << "{\"backend\": " << JsonString(backend) << ", \"replicas\": " << n
           << ", \"ok_per_s\": " << r.ok_per_s << ", \"ok\": " << JsonStats(r.ok) << ", \"shed_share\": " << r.shed_share
           << ", \"tally\": " << r.tally.Json() << ", \"unmatched_replies\": " << r.unmatched
           << ", \"clients_per_replica\": \"" << spread << "\"}";
      first = false;
      for (const auto& err : r.errors) errors.push_back(backend + " x" + std::to_string(n) + ": " + err);
    }
  }
  json << "]}\n";
  if (!o.json.empty()) std::ofstream(o.json) << json.str();
  for (const auto& err : errors) std::fprintf(stderr, "curb_bench_fleet: %s\n", err.c_str());
  return errors.empty() ? 0 : 1;
}
