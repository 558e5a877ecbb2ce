// curb_bench_service: the raw Fast DDS ping-pong (the echo process, instant or running a backend, and its client).
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "curb/msgs/convert.hpp"
#include "curb/serving/backends.hpp"
#include "curb/serving/curbd_config.hpp"
#include "service_bench_support.hpp"

namespace curb::service_bench {

// ---- raw ping-pong -----------------------------------------------------------------------

namespace {

curb::msgs::ParticipantOptions RawParticipantOptions(int domain, const char* name) {
  curb::msgs::ParticipantOptions po;
  po.domain_id = domain;
  po.profile_file = curb::testing::LoopbackProfile();
  po.name = name;
  return po;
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

}  // namespace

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

pid_t StartEcho(const char* self, int domain, const std::string& backend, const std::string& model_dir) {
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

curb::Result<std::unique_ptr<RawPinger>> RawPinger::Connect(int domain, const std::vector<CheckRequest>& requests,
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

RawPinger::~RawPinger() {
  if (reader_) participant_->Delete(reader_);
}

curb::Result<double> RawPinger::RoundTripMs(const CheckRequest& req, Clock::duration timeout) {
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

void StopEcho(pid_t echo) {
  kill(echo, SIGTERM);
  int status = 0;
  waitpid(echo, &status, 0);
}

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

}  // namespace curb::service_bench
