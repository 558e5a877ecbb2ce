// An existing planner (curb::FrenetPlanner, the paper's sampling planner) integrated with Curb:
// the planner only knows the ConstraintOracle interface, so switching from the in-process
// rule-based oracle to curbd over DDS is one line (see `oracle` below).
//
//   curb_example_remote_planner --data data/ngsim/us101_crwin_02.csv --vehicle 493 --frames 0 40
//       [--domain N] [--profile config/fastdds_loopback.xml] [--local]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "curb/client/client.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/rule_based_oracle.hpp"

namespace {

int Fail(const curb::Status& s) {
  std::fprintf(stderr, "remote_planner: %s\n", s.ToString().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = "data/ngsim/us101_crwin_02.csv";
  std::string profile = "config/fastdds_loopback.xml";
  long long vehicle = 493;
  int first = 0, last = 40, domain = 0;
  bool local = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) data = argv[++i];
    else if (a == "--vehicle" && i + 1 < argc) vehicle = std::atoll(argv[++i]);
    else if (a == "--frames" && i + 2 < argc) { first = std::atoi(argv[++i]); last = std::atoi(argv[++i]); }
    else if (a == "--domain" && i + 1 < argc) domain = std::atoi(argv[++i]);
    else if (a == "--profile" && i + 1 < argc) profile = argv[++i];
    else if (a == "--local") local = true;
    else {
      std::fprintf(stderr, "usage: %s [--data FILE] [--vehicle ID] [--frames FIRST LAST] [--domain N] "
                           "[--profile FILE] [--local]\n", argv[0]);
      return 2;
    }
  }

  auto recording = curb::LoadRecording(data);
  if (!recording.ok()) return Fail(recording.status());
  auto planner = curb::FrenetPlanner::Create(curb::PlannerConfig{});
  if (!planner.ok()) return Fail(planner.status());

  // The one line that changes: an in-process oracle, or curbd over DDS.
  std::unique_ptr<curb::ConstraintOracle> oracle;
  if (local) {
    auto rule = curb::RuleBasedOracle::Create(curb::RuleBasedConfig{});
    if (!rule.ok()) return Fail(rule.status());
    oracle = std::make_unique<curb::RuleBasedOracle>(std::move(rule).value());
  } else {
    curb::client::ClientOptions options;
    options.domain_id = domain;
    options.profile_file = profile;
    auto client = curb::client::Client::Create(options);
    if (!client.ok()) return Fail(client.status());
    if (auto st = (*client)->WaitForServer(std::chrono::seconds(10)); !st.ok()) return Fail(st);
    oracle = std::make_unique<curb::client::RemoteOracle>(std::shared_ptr<curb::client::Client>(std::move(*client)),
                                                          std::chrono::milliseconds(500));
  }

  int planned = 0, solved = 0;
  for (int frame = first; frame <= last; ++frame) {
    auto scene = curb::SceneAt(*recording, vehicle, frame, curb::DemonstrationConfig{});
    if (!scene.ok()) continue;  // the vehicle is not in the recording at this frame
    auto road = curb::RoadModel::Create(scene->road);
    if (!road.ok()) return Fail(road.status());
    const auto t0 = std::chrono::steady_clock::now();
    auto plan = planner->Plan(*scene, *road, *oracle);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!plan.ok()) return Fail(plan.status());
    ++planned;
    solved += plan->has_solution;
    int allowed = 0;
    for (const auto& v : plan->verdicts) allowed += v.is_valid;
    if (plan->has_solution) {
      std::printf("frame %3d: %2d/%zu allowed, chose #%d (d %.2f m, %.1f m/s), %.2f ms with %s\n", frame, allowed,
                  plan->candidates.size(), plan->chosen_index, plan->chosen().target_d_m,
                  plan->chosen().target_speed_mps, ms, oracle->name().c_str());
    } else {
      std::printf("frame %3d: no allowed candidate of %zu, %.2f ms with %s\n", frame, plan->candidates.size(), ms,
                  oracle->name().c_str());
    }
  }
  std::printf("%d scenes planned, %d with a solution\n", planned, solved);
  return planned > 0 ? 0 : 1;
}
