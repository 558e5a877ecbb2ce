// curb_bench_service: the reference planner's Plan through curbd (RemoteOracle) beside the same Plan in-process.
#include <algorithm>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "curb/client/client.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/road/road_model.hpp"
#include "service_bench_support.hpp"

namespace curb::service_bench {

curb::Result<HeldOutScenes> LoadHeldOutScenes(std::size_t max_scenes) {
  const std::string src = CURB_SOURCE_DIR;
  std::vector<std::vector<curb::Demonstration>> per_window;
  HeldOutScenes out;
  curb::DemonstrationConfig dc;
  dc.frame_stride = 10;
  for (const char* w : {"05", "13", "20", "27"}) {
    CURB_ASSIGN_OR_RETURN(curb::Recording rec,
                          curb::LoadRecording(src + "/data/ngsim/us101_crwin_" + std::string(w) + ".csv"));
    per_window.push_back(curb::BuildDemonstrations(rec, dc));
  }
  // Round robin over the windows, so that every window contributes.
  for (std::size_t i = 0; out.scenes.size() < max_scenes; ++i) {
    bool any = false;
    for (const auto& demos : per_window) {
      if (i < demos.size() && out.scenes.size() < max_scenes) {
        out.scenes.push_back(demos[i].scene);
        any = true;
      }
    }
    if (!any) break;
  }
  for (const curb::Scene& s : out.scenes) {
    CURB_ASSIGN_OR_RETURN(curb::RoadModel road, curb::RoadModel::Create(s.road));
    out.roads.push_back(std::move(road));
  }
  return out;
}

PlanTiming TimePlans(const std::shared_ptr<curb::client::Client>& client, curb::ConstraintOracle& in_process,
                     const HeldOutScenes& scenes, std::size_t n) {
  PlanTiming t;
  auto config = curb::LoadPlannerConfig(std::string(CURB_SOURCE_DIR) + "/config/planner.yaml");
  if (!config.ok()) {
    t.error = config.status().ToString();
    return t;
  }
  auto planner = curb::FrenetPlanner::Create(*config);
  if (!planner.ok()) {
    t.error = planner.status().ToString();
    return t;
  }
  curb::client::RemoteOracle remote(client, 2s);
  std::vector<double> remote_ms, local_ms;
  n = std::min(n, scenes.scenes.size());
  constexpr std::size_t kWarmUp = 3;
  for (std::size_t i = 0; i < n + kWarmUp; ++i) {
    const std::size_t k = i % n;
    const curb::Scene& scene = scenes.scenes[k];
    const curb::RoadModel& road = scenes.roads[k];
    curb::Result<curb::PlanResult> got = curb::InternalError("unset"), want = curb::InternalError("unset");
    double remote_one = 0.0, local_one = 0.0;
    for (int order = 0; order < 2; ++order) {  // which of the two goes first alternates
      const bool remote_now = (order == 0) == (i % 2 == 0);
      const auto t0 = Clock::now();
      if (remote_now) {
        got = planner->Plan(scene, road, remote);
        remote_one = Ms(Clock::now() - t0);
      } else {
        want = planner->Plan(scene, road, in_process);
        local_one = Ms(Clock::now() - t0);
      }
    }
    if (!got.ok() || !want.ok()) {
      t.error = "Plan: " + (got.ok() ? want.status() : got.status()).ToString();
      return t;
    }
    if (got->has_solution != want->has_solution || got->chosen_index != want->chosen_index ||
        got->relaxed_check != want->relaxed_check) {
      ++t.choice_mismatches;
    }
    if (i < kWarmUp) continue;
    t.relaxed += want->relaxed_check;
    remote_ms.push_back(remote_one);
    local_ms.push_back(local_one);
  }
  t.remote = Summarise(remote_ms);
  t.in_process = Summarise(local_ms);
  // At a planner's rate: one Plan through curbd every 100 ms (curbd idle in between, so the
  // strict check is answered inline and the relaxed one follows at once).
  std::vector<double> paced_ms;
  const std::size_t paced = std::min<std::size_t>(kPacedPlans, n);
  auto next = Clock::now();
  for (std::size_t i = 0; i < paced + kWarmUp; ++i) {
    std::this_thread::sleep_until(next);
    next += 100ms;
    const std::size_t k = (i * 7) % n;
    const auto t0 = Clock::now();
    auto got = planner->Plan(scenes.scenes[k], scenes.roads[k], remote);
    const double ms = Ms(Clock::now() - t0);
    if (!got.ok()) {
      t.error = "Plan at 10 Hz: " + got.status().ToString();
      return t;
    }
    if (i < kWarmUp) continue;
    paced_ms.push_back(ms);
    t.paced_relaxed += got->relaxed_check;
  }
  t.remote_paced = Summarise(paced_ms);
  return t;
}

}  // namespace curb::service_bench
