// Support of curb_bench_load (load_bench.cpp): statistics, /proc memory readings, the workload
// (real NGSIM scenes with the planner's candidates) and the in-process verdicts it must get, the
// classification of a call's status, the check that a reply answers the call just made, curbd
// start-up (plain or with DDS Security) and clients, health snapshots, JSON text.
#pragma once

#include <sys/types.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "curb/client/client.hpp"
#include "curb/core/scene.hpp"
#include "curb/core/service_health.hpp"
#include "curb/core/status.hpp"
#include "curb/planner/constraint_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curbd_process.hpp"
#include "latency_stats.hpp"

namespace curb::bench {

using Clock = std::chrono::steady_clock;

constexpr const char* kSecureProfile = "config/fastdds_secure_loopback.xml";  // relative to the source dir
constexpr const char* kCurbdRole = "curb_participant_curbd";
constexpr const char* kPlannerRole = "curb_participant_planner";

double Ms(Clock::duration d);
/// System clock, s since the epoch (the clock of ServiceHealth::stamp_s).
double WallNowS();

std::string JsonStats(const Stats& s);
std::string JsonString(const std::string& s);
/// The 1, 5 and 15 minute load averages ("a b c", /proc/loadavg).
std::string LoadAverage();

/// A process's resident memory from /proc/PID/status, MB (negative when unreadable).
struct Memory {
  double rss_mb = -1;  ///< VmRSS
  double hwm_mb = -1;  ///< VmHWM: the peak of VmRSS since start or since ResetPeakMemory
};
Memory ReadMemory(pid_t pid);
/// Resets VmHWM to the current VmRSS (writes "5" to /proc/PID/clear_refs); false when refused.
bool ResetPeakMemory(pid_t pid);
std::string JsonMemory(const Memory& m);
/// CPU time (user + system) a process has used, s, from /proc/PID/stat (0 = this process);
/// negative when unreadable.
double CpuSeconds(pid_t pid);

/// This host's UDP counters (/proc/net/snmp, every process of the network namespace).
struct UdpCounters {
  long long in_datagrams = -1;
  long long rcvbuf_errors = -1;  ///< datagrams dropped because a socket's receive buffer was full
};
UdpCounters ReadUdpCounters();
/// Datagrams dropped (receive buffer full) on the UDP sockets a process holds open: the drops
/// column of /proc/net/udp for the sockets among /proc/PID/fd (pid 0: this process), counted since
/// each socket was opened; -1 when unreadable.
long long UdpSocketDrops(pid_t pid);

/// Participant profile of BufferedLoopbackProfile's file.
constexpr const char* kBufferedRole = "curb_participant_udpbuf";
/// A copy of config/fastdds_loopback.xml (in the temporary directory) whose UDP transport asks for
/// socket send and receive buffers of `bytes` (the kernel caps them at net.core.[rw]mem_max), its
/// participant profile renamed kBufferedRole and its transport id renamed (profiles are
/// process-wide in Fast DDS). "" when the file cannot be read.
std::string BufferedLoopbackProfile(int bytes);

/// Real NGSIM scenes and the planner's 91 candidates of each: full (0.1 s steps, 51 poses) and
/// at the grid slice times (every 5th pose, 11), as curb_bench_service sends them.
struct Workload {
  std::vector<testing::SceneCase> cases;
  std::vector<std::vector<Trajectory>> sliced;
};
Result<Workload> LoadWorkload(int count);

/// What curbd must answer: per case, the verdicts of the backend built in this process as curbd
/// builds it (curb::serving::MakeBackend from config/curbd.yaml with the backend and model).
struct Expected {
  std::vector<std::vector<TrajectoryVerdict>> sliced;
  std::vector<std::vector<TrajectoryVerdict>> full;  ///< only when asked for
  Stats inproc;  ///< in-process Check time of the sliced candidates (road model prebuilt)
};
Result<Expected> ComputeExpected(const std::string& backend, const std::string& model_dir, const Workload& w,
                                 bool with_full);
/// Same verdict count, and per candidate the same is_valid, first_violation_index and reason.
bool SameVerdicts(const std::vector<TrajectoryVerdict>& a, const std::vector<TrajectoryVerdict>& b);

/// What became of a Check call.
enum class Outcome {
  kOk,
  kShed,            ///< RESOURCE_EXHAUSTED from curbd (queue full)
  kServerDeadline,  ///< DEADLINE_EXCEEDED from curbd (deadline passed in its queue)
  kClientTimeout,   ///< DEADLINE_EXCEEDED by the client: no reply by deadline + grace
  kUnsent,          ///< UNAVAILABLE before sending (no server matched, write failed)
  kUnavailable,     ///< UNAVAILABLE after sending (curbd went away)
  kOther,           ///< any other status (an error of this benchmark)
};
constexpr int kOutcomes = 7;
const char* OutcomeName(Outcome o);
Outcome Classify(const Status& s);

/// Counts of a run's calls, by outcome.
struct Tally {
  std::array<std::uint64_t, kOutcomes> by{};
  std::uint64_t calls() const;
  std::uint64_t& operator[](Outcome o) { return by[static_cast<size_t>(o)]; }
  std::uint64_t operator[](Outcome o) const { return by[static_cast<size_t>(o)]; }
  void Add(const Tally& other);
  std::string Json() const;
};

/// curbd's counters against the clients' own counts of everything they sent to this curbd since
/// it started: ok and failed (answered non-OK) must agree exactly when no call timed out in the
/// client; a timed-out call may have been answered (counted by curbd) after the client gave up.
/// Returns "" when consistent, else what differs.
std::string CompareCounters(const ServiceHealth& h, const Tally& t);
std::string JsonHealth(const ServiceHealth& h);

/// Checks that an OK reply answers the call just made by one client: the client's ids are
/// "<name>-<pid>.<instance>-<seq>" with seq + 1 per call (Client::NextId).
class ReplyIdCheck {
 public:
  explicit ReplyIdCheck(std::string name);
  /// Call before each Check call.
  void OnCall() { ++calls_; }
  /// "" when `id` (CheckReply::request_id) names this client and this call; else the error.
  std::string OnOk(const std::string& id);

 private:
  std::string prefix_;
  long calls_ = 0;
  long last_ok_call_ = -1;
  long last_ok_seq_ = -1;
};

/// How a curbd is started: config/curbd.yaml (the shipped file, unchanged, when `overrides` is
/// empty and security is off) with `overrides`, --backend / --model-dir, and with security the
/// curbd role of the secure loopback profile.
struct CurbdSpec {
  std::string backend = "rule_based";
  std::string model_dir;
  std::map<std::string, std::string> overrides;
  bool secure = false;
  /// Not secure: a profile file of kBufferedRole (BufferedLoopbackProfile) instead of the loopback one.
  std::string buffered_profile;
  /// The config as a text for the report ("config/curbd.yaml (shipped)" or its changed keys).
  std::string Describe() const;
};
Result<testing::CurbdProcess> StartCurbd(int domain, const CurbdSpec& spec);

/// A client on `domain` (plain loopback profile, or the planner role of the secure one) that has
/// reached curbd (WaitForServer, up to 60 s while curbd runs). `connect_ms`: Create -> server.
Result<std::unique_ptr<client::Client>> CreateClient(int domain, const std::string& name, bool secure,
                                                     const std::string& buffered_profile = "");
Status WaitForCurbd(client::Client& c, testing::CurbdProcess& curbd, std::chrono::seconds timeout);

/// The first health report stamped after `after_wall_s` with an empty queue, within `timeout`.
Result<ServiceHealth> SettledHealth(client::Client& c, double after_wall_s, std::chrono::seconds timeout);

/// Runs deploy/security/make-pki.sh build/pki when build/pki is incomplete.
Status EnsurePki();

constexpr auto kGrace = std::chrono::milliseconds(50);         // ClientOptions::deadline_grace
constexpr auto kHangMargin = std::chrono::milliseconds(2000);  // beyond deadline + grace a call "never returns"

// Everything the calls of one phase saw.
struct CallLog {
  std::array<std::vector<double>, kOutcomes> ms;  // call wall time by outcome
  std::vector<double> ok_queue_ms, ok_compute_ms;
  std::vector<double> ok_transport_ms;  // round trip - queue_time_s - compute_time_s of OK replies
  Tally tally;
  long late = 0;     // returned after deadline + grace
  long late_10 = 0;  // ... + 10 ms
  long late_50 = 0;  // ... + 50 ms
  double max_ms = 0;
  double max_no_reply_ms = 0;  // the longest wait the client's reaper reported ("no reply ... within X ms")
  long verified = 0, mismatched = 0;
  std::map<std::string, std::string> first_message;  // outcome -> first status text
  std::vector<std::string> errors;

  void Error(const std::string& e);
  void Merge(const CallLog& o);
};

/// One Check of case k of `w` through `c` with `deadline`, recorded in `log`: its time by outcome,
/// and for an OK reply its id (ReplyIdCheck) and verdicts (against `e`). False when the call did
/// not return within deadline + grace + kHangMargin (recorded as an error).
bool Call(client::Client& c, ReplyIdCheck& ids, const Workload& w, const Expected& e, size_t k,
          std::chrono::milliseconds deadline, CallLog* log);

/// Prints one line of a table: name, p50, p99, mean, max, n.
void Line(const char* name, const Stats& s);

/// Part 2 (load_bench_parts.cpp): `minutes` of scenes at 20 Hz (a subscriber counting masks) and
/// checks at 10 Hz from each of `clients` clients with `deadline_ms`, against one curbd of
/// `backend` (shipped config): curbd's RSS every 10 s, errors, health counters against the
/// clients'. Prints a table, appends a JSON object to `json`; returns the errors.
struct SoakOptions {
  double minutes = 0;
  int clients = 4;
  int deadline_ms = 200;
  std::string model_dir;
  std::string buffered_profile;  ///< "" = the loopback profile (see BufferedLoopbackProfile)
};
std::vector<std::string> Soak(const SoakOptions& o, const std::string& backend, int domain, const Workload& w,
                              const Expected& e, std::ostream& json);

/// Part 3 (load_bench_parts.cpp): the check round trip and scene -> mask latency with DDS Security off (domain) and on
/// (domain + 1), rule_based, `rounds` rounds alternating which goes first (+1 warm-up). Prints a
/// table, appends a JSON object to `json`; returns the errors.
std::vector<std::string> SecurityCost(int rounds, int domain, const Workload& w, const Expected& e, std::ostream& json);

/// Comma-separated items.
std::vector<std::string> Split(const std::string& s);

/// Number of lines of a text.
long Lines(const std::string& text);

}  // namespace curb::bench
