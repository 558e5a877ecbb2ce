// curb_bench_service: one backend through curbd (check round trips paired with in-process and the echo, scene -> mask).
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "curb/client/client.hpp"
#include "curb/serving/backends.hpp"
#include "curb/serving/curbd_config.hpp"
#include "service_bench_support.hpp"

namespace curb::service_bench {

// ---- curbd ---------------------------------------------------------------------------------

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
                         const std::vector<CheckRequest>& wire_requests, int requests, bool interleave_echo) {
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

  // Not interleaved (--echo-interleaved 0): every curbd request first, back to back, then every
  // echo round trip; curbd's backend then runs with no other process computing between calls.
  std::vector<double> raw_ms;
  for (int i = 0; i < total; ++i) {
    const size_t k = static_cast<size_t>(i) % cases.size();
    curb::Result<double> raw = 0.0;
    if (interleave_echo && i % 2 == 1) raw = (*pinger)->RoundTripMs(wire_requests[k]);
    const auto t1 = Clock::now();
    auto reply = (*client)->Check(cases[k].scene, sliced[k], 5s);
    const double ms = Ms(Clock::now() - t1);
    if (interleave_echo && i % 2 == 0) raw = (*pinger)->RoundTripMs(wire_requests[k]);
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
    if (interleave_echo) raw_ms.push_back(*raw);
    rtt.push_back(ms);
    inproc.push_back(local_ms[static_cast<size_t>(i)]);
    overhead.push_back(ms - inproc.back());
    model.push_back(reply->compute_time_s * 1e3);
    queue.push_back(reply->queue_time_s * 1e3);
    service.push_back(ms - model.back());
  }
  if (!interleave_echo && r.error.empty()) {
    for (int i = 0; i < total; ++i) {
      const size_t k = static_cast<size_t>(i) % cases.size();
      auto raw = (*pinger)->RoundTripMs(wire_requests[k]);
      if (!raw.ok()) {
        r.raw_matched.error = raw.status().ToString();
        break;
      }
      if (i >= 3) raw_ms.push_back(*raw);
    }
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

  // The reference planner: Plan through curbd and in-process on held-out scenes, with a client
  // of its own (a planner's RemoteOracle shares one connection).
  if (r.error.empty()) {
    auto scenes = LoadHeldOutScenes(200);
    curb::client::ClientOptions po = o;
    po.name = "curb_bench_service_planner";
    auto planner_client = curb::client::Client::Create(po);
    if (!scenes.ok() || !planner_client.ok()) {
      r.error = "plan: " + (scenes.ok() ? planner_client.status() : scenes.status()).ToString();
      return r;
    }
    std::shared_ptr<curb::client::Client> shared(std::move(planner_client).value());
    bool planner_up = false;
    for (int i = 0; i < 60 && !planner_up && server->Running(); ++i) planner_up = shared->WaitForServer(1s).ok();
    r.plan = TimePlans(shared, **oracle, *scenes, backend == "learned" ? 60 : 200);
    if (!r.plan.error.empty()) r.error = "plan: " + r.plan.error;
    if (r.plan.choice_mismatches > 0 && r.error.empty()) {
      r.error = std::to_string(r.plan.choice_mismatches) + " Plans through curbd chose differently from in-process";
    }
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

}  // namespace curb::service_bench
