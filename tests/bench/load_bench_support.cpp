#include "load_bench_support.hpp"

#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "curb/serving/backends.hpp"
#include "curb/serving/curbd_config.hpp"

namespace curb::bench {

using namespace std::chrono_literals;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

double WallNowS() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

std::string JsonStats(const Stats& s) {
  std::ostringstream j;
  j << "{\"p50_ms\": " << s.p50_ms << ", \"p99_ms\": " << s.p99_ms << ", \"mean_ms\": " << s.mean_ms
    << ", \"max_ms\": " << s.max_ms << ", \"n\": " << s.n << "}";
  return j.str();
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string LoadAverage() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  f >> a >> b >> c;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.2f %.2f %.2f", a, b, c);
  return buf;
}

Memory ReadMemory(pid_t pid) {
  Memory m;
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);) {
    double kb = 0;
    if (std::sscanf(line.c_str(), "VmRSS: %lf kB", &kb) == 1) m.rss_mb = kb / 1024.0;
    if (std::sscanf(line.c_str(), "VmHWM: %lf kB", &kb) == 1) m.hwm_mb = kb / 1024.0;
  }
  return m;
}

bool ResetPeakMemory(pid_t pid) {
  std::ofstream f("/proc/" + std::to_string(pid) + "/clear_refs");
  if (!f) return false;
  f << "5";
  f.flush();
  return static_cast<bool>(f);
}

double CpuSeconds(pid_t pid) {
  std::ifstream f(pid == 0 ? std::string("/proc/self/stat") : "/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t paren = text.rfind(')');
  if (paren == std::string::npos) return -1;
  std::istringstream in(text.substr(paren + 2));  // from field 3 (state) on
  std::string field;
  double utime = -1, stime = -1;
  for (int i = 3; i <= 15 && in >> field; ++i) {
    if (i == 14) utime = std::atof(field.c_str());
    if (i == 15) stime = std::atof(field.c_str());
  }
  if (utime < 0 || stime < 0) return -1;
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::string JsonMemory(const Memory& m) {
  std::ostringstream j;
  j << "{\"rss_mb\": " << m.rss_mb << ", \"hwm_mb\": " << m.hwm_mb << "}";
  return j.str();
}

UdpCounters ReadUdpCounters() {
  UdpCounters u;
  std::ifstream f("/proc/net/snmp");
  std::vector<std::string> names;
  for (std::string line; std::getline(f, line);) {
    if (line.rfind("Udp: ", 0) != 0) continue;
    std::istringstream in(line.substr(5));
    std::vector<std::string> fields;
    for (std::string x; in >> x;) fields.push_back(x);
    if (names.empty()) {
      names = fields;
      continue;
    }
    for (size_t i = 0; i < names.size() && i < fields.size(); ++i) {
      if (names[i] == "InDatagrams") u.in_datagrams = std::atoll(fields[i].c_str());
      if (names[i] == "RcvbufErrors") u.rcvbuf_errors = std::atoll(fields[i].c_str());
    }
    break;
  }
  return u;
}

long long UdpSocketDrops(pid_t pid) {
  const std::string fd_dir = pid == 0 ? std::string("/proc/self/fd") : "/proc/" + std::to_string(pid) + "/fd";
  std::set<std::string> inodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(fd_dir, ec)) {
    std::error_code link_ec;
    const std::string target = std::filesystem::read_symlink(e.path(), link_ec).string();
    if (!link_ec && target.rfind("socket:[", 0) == 0) inodes.insert(target.substr(8, target.size() - 9));
  }
  if (ec) return -1;
  std::ifstream f("/proc/net/udp");
  if (!f) return -1;
  long long drops = 0;
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::istringstream in(line);
    std::vector<std::string> fields;
    for (std::string x; in >> x;) fields.push_back(x);
    if (fields.size() >= 13 && inodes.count(fields[9]) > 0) drops += std::atoll(fields.back().c_str());
  }
  return drops;
}

std::string BufferedLoopbackProfile(int bytes) {
  std::ifstream f(testing::LoopbackProfile());
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto replace_all = [&](const std::string& from, const std::string& to) {
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) {
      text.replace(at, from.size(), to);
    }
  };
  if (text.find("<type>UDPv4</type>") == std::string::npos) return "";
  replace_all("curb_loopback_udp<", "curb_loopback_udp_buffered<");
  replace_all("profile_name=\"curb_participant\"", std::string("profile_name=\"") + kBufferedRole + "\"");
  const std::string n = std::to_string(bytes);
  replace_all("<type>UDPv4</type>", "<type>UDPv4</type>\n        <sendBufferSize>" + n +
                                        "</sendBufferSize>\n        <receiveBufferSize>" + n + "</receiveBufferSize>");
  return testing::WriteTempFile("fastdds_loopback_udpbuf.xml", text);
}

// The candidates at the grid slice times: every 5th point of the 0.1 s trajectories.
static std::vector<Trajectory> AtSlices(const std::vector<Trajectory>& in) {
  std::vector<Trajectory> out;
  for (const auto& t : in) {
    Trajectory s;
    for (size_t i = 0; i < t.points.size(); i += 5) s.points.push_back(t.points[i]);
    out.push_back(s);
  }
  return out;
}

Result<Workload> LoadWorkload(int count) {
  Workload w;
  CURB_ASSIGN_OR_RETURN(w.cases, testing::LoadSceneCases(count));
  for (const auto& c : w.cases) w.sliced.push_back(AtSlices(c.candidates));
  return w;
}

Result<Expected> ComputeExpected(const std::string& backend, const std::string& model_dir, const Workload& w,
                                 bool with_full) {
  const std::string src = CURB_SOURCE_DIR;
  CURB_ASSIGN_OR_RETURN(serving::CurbdConfig config, serving::LoadCurbdConfig(src + "/config/curbd.yaml"));
  config.backend = backend;
  config.model_dir = model_dir;
  if (std::filesystem::path(config.rule_based_config).is_relative()) {
    config.rule_based_config = src + "/" + config.rule_based_config;
  }
  serving::ConfigureBackendProcess(config);  // as curbd does
  CURB_ASSIGN_OR_RETURN(auto oracle, serving::MakeBackend(config));
  serving::PrepareBackendThread(config);
  Expected e;
  std::vector<double> ms;
  for (size_t k = 0; k < w.cases.size(); ++k) {
    CURB_ASSIGN_OR_RETURN(RoadModel road, RoadModel::Create(w.cases[k].scene.road));
    const auto t0 = Clock::now();
    auto v = oracle->Check(w.cases[k].scene, road, w.sliced[k], CheckOptions{});
    ms.push_back(Ms(Clock::now() - t0));
    if (!v.ok()) return v.status().WithContext("in-process " + backend + " check of case " + std::to_string(k));
    e.sliced.push_back(std::move(v).value());
    if (with_full) {
      auto f = oracle->Check(w.cases[k].scene, road, w.cases[k].candidates, CheckOptions{});
      if (!f.ok())
        return f.status().WithContext("in-process " + backend + " check (full) of case " + std::to_string(k));
      e.full.push_back(std::move(f).value());
    }
  }
  e.inproc = Summarise(ms);
  return e;
}

bool SameVerdicts(const std::vector<TrajectoryVerdict>& a, const std::vector<TrajectoryVerdict>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].is_valid != b[i].is_valid || a[i].first_violation_index != b[i].first_violation_index ||
        a[i].reason != b[i].reason) {
      return false;
    }
  }
  return true;
}

const char* OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kOk:
      return "ok";
    case Outcome::kShed:
      return "resource_exhausted";
    case Outcome::kServerDeadline:
      return "deadline_exceeded_by_curbd";
    case Outcome::kClientTimeout:
      return "deadline_exceeded_no_reply";
    case Outcome::kUnsent:
      return "unavailable_not_sent";
    case Outcome::kUnavailable:
      return "unavailable";
    case Outcome::kOther:
      return "other";
  }
  return "?";
}

Outcome Classify(const Status& s) {
  const std::string& m = s.message();
  switch (s.code()) {
    case StatusCode::kOk:
      return Outcome::kOk;
    case StatusCode::kResourceExhausted:
      // Shed load: a full queue, or admission by expected wait ("curbd: busy ...").
      return m.find("queue is full") != std::string::npos || m.find("curbd: busy") != std::string::npos
                 ? Outcome::kShed
                 : Outcome::kOther;
    case StatusCode::kDeadlineExceeded:
      return m.find("no reply from curbd") != std::string::npos ? Outcome::kClientTimeout : Outcome::kServerDeadline;
    case StatusCode::kUnavailable:
      return (m.find("no curbd server is matched") != std::string::npos ||
              m.find("writing the request failed") != std::string::npos)
                 ? Outcome::kUnsent
                 : Outcome::kUnavailable;
    default:
      return Outcome::kOther;
  }
}

std::uint64_t Tally::calls() const {
  std::uint64_t n = 0;
  for (auto v : by) n += v;
  return n;
}

void Tally::Add(const Tally& other) {
  for (size_t i = 0; i < by.size(); ++i) by[i] += other.by[i];
}

std::string Tally::Json() const {
  std::ostringstream j;
  j << "{\"calls\": " << calls();
  for (int i = 0; i < kOutcomes; ++i)
    j << ", \"" << OutcomeName(static_cast<Outcome>(i)) << "\": " << by[static_cast<size_t>(i)];
  j << "}";
  return j.str();
}

std::string CompareCounters(const ServiceHealth& h, const Tally& t) {
  const std::uint64_t ok = t[Outcome::kOk];
  // Answered non-OK by curbd, as the clients saw it.
  const std::uint64_t failed = t[Outcome::kShed] + t[Outcome::kServerDeadline] + t[Outcome::kOther];
  const std::uint64_t open = t[Outcome::kClientTimeout] + t[Outcome::kUnavailable];  // sent, no reply seen
  std::ostringstream d;
  if (h.requests_rejected < t[Outcome::kShed] || h.requests_rejected > t[Outcome::kShed] + open) {
    d << "requests_rejected " << h.requests_rejected << " outside RESOURCE_EXHAUSTED seen " << t[Outcome::kShed]
      << " + up to " << open << " unanswered; ";
  }
  if (open == 0) {
    if (h.requests_ok != ok) d << "requests_ok " << h.requests_ok << " != OK seen " << ok << "; ";
    if (h.requests_failed != failed)
      d << "requests_failed " << h.requests_failed << " != failed seen " << failed << "; ";
  } else {
    const std::uint64_t total = h.requests_ok + h.requests_failed;
    if (h.requests_ok < ok || h.requests_ok > ok + open) {
      d << "requests_ok " << h.requests_ok << " outside OK seen " << ok << " + up to " << open << " unanswered; ";
    }
    if (h.requests_failed < failed || h.requests_failed > failed + open) {
      d << "requests_failed " << h.requests_failed << " outside failed seen " << failed << " + up to " << open
        << " unanswered; ";
    }
    if (total > ok + failed + open) d << "curbd answered " << total << " > " << ok + failed + open << " sent; ";
  }
  if (h.replies_dropped != 0) d << "replies_dropped " << h.replies_dropped << "; ";
  if (h.samples_rejected != 0) d << "samples_rejected " << h.samples_rejected << "; ";
  return d.str();
}

std::string JsonHealth(const ServiceHealth& h) {
  std::ostringstream j;
  j << "{\"backend\": " << JsonString(h.backend) << ", \"scenes_received\": " << h.scenes_received
    << ", \"scenes_dropped\": " << h.scenes_dropped << ", \"areas_published\": " << h.areas_published
    << ", \"requests_ok\": " << h.requests_ok << ", \"requests_failed\": " << h.requests_failed
    << ", \"requests_rejected\": " << h.requests_rejected << ", \"requests_inline\": " << h.requests_inline
    << ", \"samples_rejected\": " << h.samples_rejected << ", \"replies_dropped\": " << h.replies_dropped
    << ", \"queue_depth\": " << h.queue_depth << ", \"queue_capacity\": " << h.queue_capacity
    << ", \"uptime_s\": " << h.uptime_s << "}";
  return j.str();
}

ReplyIdCheck::ReplyIdCheck(std::string name) : prefix_(name + "-" + std::to_string(getpid()) + ".") {}

std::string ReplyIdCheck::OnOk(const std::string& id) {
  const long call = calls_ - 1;
  const size_t dash = id.rfind('-');
  if (id.rfind(prefix_, 0) != 0 || dash == std::string::npos || dash < prefix_.size()) {
    return "reply id '" + id + "' is not of this client (" + prefix_ + "*)";
  }
  char* end = nullptr;
  const long seq = std::strtol(id.c_str() + dash + 1, &end, 10);
  if (end == nullptr || *end != '\0' || seq <= 0) return "reply id '" + id + "' has no sequence number";
  if (last_ok_call_ >= 0 && seq != last_ok_seq_ + (call - last_ok_call_)) {
    return "reply id '" + id + "' answers request " + std::to_string(seq) + ", the call sent request " +
           std::to_string(last_ok_seq_ + (call - last_ok_call_));
  }
  last_ok_call_ = call;
  last_ok_seq_ = seq;
  return "";
}

std::string CurbdSpec::Describe() const {
  if (overrides.empty() && !secure && buffered_profile.empty()) return "config/curbd.yaml (shipped)";
  std::string d = "config/curbd.yaml with";
  for (const auto& [k, v] : overrides) d += " " + k + ": " + v + ";";
  if (secure) d += " participant_profile: " + std::string(kCurbdRole) + "; --profile " + kSecureProfile;
  if (!secure && !buffered_profile.empty()) {
    d += " participant_profile: " + std::string(kBufferedRole) + "; --profile " + buffered_profile;
  }
  return d;
}

Result<testing::CurbdProcess> StartCurbd(int domain, const CurbdSpec& spec) {
  std::vector<std::string> extra = {"--backend", spec.backend};
  if (spec.backend != "rule_based") extra.insert(extra.end(), {"--model-dir", spec.model_dir});
  std::string config = "config/curbd.yaml";
  std::map<std::string, std::string> overrides = spec.overrides;
  if (spec.secure) {
    overrides["participant_profile"] = kCurbdRole;
    extra.insert(extra.end(), {"--profile", kSecureProfile});  // after the loopback one: it wins
  } else if (!spec.buffered_profile.empty()) {
    overrides["participant_profile"] = kBufferedRole;
    extra.insert(extra.end(), {"--profile", spec.buffered_profile});
  }
  if (!overrides.empty()) {
    config = testing::WriteTempFile("curbd_load.yaml", testing::CurbdConfigWith(overrides));
  }
  return testing::CurbdProcess::Start(domain, config, extra);
}

Result<std::unique_ptr<client::Client>> CreateClient(int domain, const std::string& name, bool secure,
                                                     const std::string& buffered_profile) {
  client::ClientOptions o;
  o.domain_id = domain;
  o.name = name;
  if (secure) {
    o.profile_file = std::string(CURB_SOURCE_DIR) + "/" + kSecureProfile;
    o.participant_profile = kPlannerRole;
  } else if (!buffered_profile.empty()) {
    o.profile_file = buffered_profile;
    o.participant_profile = kBufferedRole;
  } else {
    o.profile_file = testing::LoopbackProfile();
  }
  return client::Client::Create(o);
}

Status WaitForCurbd(client::Client& c, testing::CurbdProcess& curbd, std::chrono::seconds timeout) {
  const auto until = Clock::now() + timeout;
  while (Clock::now() < until) {
    if (!curbd.Running()) return UnavailableError("curbd exited while a client waited for it: " + curbd.Log());
    if (c.WaitForServer(1s).ok()) return Status::Ok();
  }
  return UnavailableError("curbd did not answer within " + std::to_string(timeout.count()) + " s: " + curbd.Log());
}

Result<ServiceHealth> SettledHealth(client::Client& c, double after_wall_s, std::chrono::seconds timeout) {
  const auto until = Clock::now() + timeout;
  std::optional<ServiceHealth> last;
  while (Clock::now() < until) {
    auto h = c.GetHealth(1s);
    if (h.ok()) {
      last = *h;
      if (h->stamp_s > after_wall_s && h->queue_depth == 0) return *h;
    }
    std::this_thread::sleep_for(50ms);
  }
  if (last) {
    return DeadlineExceededError("no settled health report (last: stamp " + std::to_string(last->stamp_s) +
                                 ", queue_depth " + std::to_string(last->queue_depth) + ")");
  }
  return UnavailableError("no health report from curbd");
}

Status EnsurePki() {
  const std::string src = CURB_SOURCE_DIR;
  bool complete = true;
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s", "curbd/cert.pem", "curbd/key.pem",
                        "curbd/permissions.p7s", "planner/cert.pem", "planner/key.pem", "planner/permissions.p7s"}) {
    complete = complete && std::filesystem::exists(src + "/build/pki/" + f);
  }
  if (complete) return Status::Ok();
  std::fprintf(stderr, "curb_bench_load: build/pki is incomplete: running deploy/security/make-pki.sh build/pki\n");
  const std::string cmd = "cd '" + src + "' && deploy/security/make-pki.sh build/pki >&2";
  if (std::system(cmd.c_str()) != 0) return InternalError("deploy/security/make-pki.sh build/pki failed");
  return Status::Ok();
}

void CallLog::Error(const std::string& e) {
  if (errors.size() < 5) errors.push_back(e);
}

void CallLog::Merge(const CallLog& o) {
  for (int i = 0; i < kOutcomes; ++i) ms[i].insert(ms[i].end(), o.ms[i].begin(), o.ms[i].end());
  ok_queue_ms.insert(ok_queue_ms.end(), o.ok_queue_ms.begin(), o.ok_queue_ms.end());
  ok_compute_ms.insert(ok_compute_ms.end(), o.ok_compute_ms.begin(), o.ok_compute_ms.end());
  ok_transport_ms.insert(ok_transport_ms.end(), o.ok_transport_ms.begin(), o.ok_transport_ms.end());
  max_no_reply_ms = std::max(max_no_reply_ms, o.max_no_reply_ms);
  tally.Add(o.tally);
  late += o.late;
  late_10 += o.late_10;
  late_50 += o.late_50;
  max_ms = std::max(max_ms, o.max_ms);
  verified += o.verified;
  mismatched += o.mismatched;
  for (const auto& [k, v] : o.first_message) first_message.emplace(k, v);
  for (const auto& e : o.errors) Error(e);
}

// One Check of case k, recorded; false when the call did not return (recorded as an error).
bool Call(client::Client& c, ReplyIdCheck& ids, const Workload& w, const Expected& e, size_t k,
          std::chrono::milliseconds deadline, CallLog* log) {
  ids.OnCall();
  const auto t0 = Clock::now();
  auto f = c.CheckAsync(w.cases[k].scene, w.sliced[k], deadline);
  if (f.wait_for(deadline + kGrace + kHangMargin) != std::future_status::ready) {
    log->Error("a Check call with a " + std::to_string(deadline.count()) + " ms deadline did not return in " +
               std::to_string((deadline + kGrace + kHangMargin).count()) + " ms");
    return false;
  }
  auto r = f.get();
  const double ms = Ms(Clock::now() - t0);
  const Outcome o = r.ok() ? Outcome::kOk : Classify(r.status());
  ++log->tally[o];
  log->ms[static_cast<size_t>(o)].push_back(ms);
  log->max_ms = std::max(log->max_ms, ms);
  const double limit_ms = static_cast<double>((deadline + kGrace).count());
  if (ms > limit_ms) ++log->late;
  if (ms > limit_ms + 10) ++log->late_10;
  if (ms > limit_ms + 50) ++log->late_50;
  if (o == Outcome::kClientTimeout) {
    const Status st = r.status();
    const std::string& m = st.message();
    const size_t at = m.find("within ");
    if (at != std::string::npos) log->max_no_reply_ms = std::max(log->max_no_reply_ms, std::atof(m.c_str() + at + 7));
  }
  if (o != Outcome::kOk) {
    log->first_message.emplace(OutcomeName(o), r.status().ToString());
    if (o == Outcome::kOther) log->Error("unexpected status: " + r.status().ToString());
    return true;
  }
  log->ok_queue_ms.push_back(r->queue_time_s * 1e3);
  log->ok_compute_ms.push_back(r->compute_time_s * 1e3);
  log->ok_transport_ms.push_back((r->round_trip_s - r->queue_time_s - r->compute_time_s) * 1e3);
  if (const std::string err = ids.OnOk(r->request_id); !err.empty()) log->Error(err);
  ++log->verified;
  if (!SameVerdicts(r->verdicts, e.sliced[k])) {
    ++log->mismatched;
    log->Error("the verdicts of scene case " + std::to_string(k) + " differ from in-process");
  }
  return true;
}

void Line(const char* name, const Stats& s) {
  std::printf("  %-46s p50 %8.3f  p99 %8.3f  mean %8.3f  max %8.3f ms  (n = %d)\n", name, s.p50_ms, s.p99_ms, s.mean_ms,
              s.max_ms, s.n);
}

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string x; std::getline(in, x, ',');) {
    if (!x.empty()) out.push_back(x);
  }
  return out;
}

long Lines(const std::string& text) { return static_cast<long>(std::count(text.begin(), text.end(), '\n')); }

}  // namespace curb::bench
