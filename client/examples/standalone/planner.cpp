// A planner of its own world model (here: a three-lane straight highway, the ego at 25 m/s with a
// slower car ahead in its lane) that asks curbd which of its candidates are allowed, through the
// installed curb::client. Prints the verdicts, exits 0 when curbd answered.
//
//   planner [--domain N] [--profile FILE] [--partition NAME]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "curb/client/client.hpp"
#include "curb/planner/frenet_planner.hpp"

int main(int argc, char** argv) {
  curb::client::ClientOptions options;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--domain") options.domain_id = std::atoi(argv[i + 1]);
    else if (a == "--profile") options.profile_file = argv[i + 1];
    else if (a == "--partition") options.partition = argv[i + 1];
  }
  auto client = curb::client::Client::Create(options);
  if (!client.ok()) {
    std::fprintf(stderr, "planner: %s\n", client.status().ToString().c_str());
    return 1;
  }
  if (auto st = (*client)->WaitForServer(std::chrono::seconds(10)); !st.ok()) {
    std::fprintf(stderr, "planner: %s\n", st.ToString().c_str());
    return 1;
  }

  // The planner's world model: lanes 3.7 m wide, markings between them, edges outside.
  curb::Scene scene;
  scene.stamp_s = 0.0;
  scene.frame_id = "map";
  for (int i = 0; i <= 40; ++i) scene.road.reference_line_m.push_back(curb::Vec2(-50.0 + 10.0 * i, 0.0));
  scene.road.markings.push_back({{curb::Vec2(-50, 1.85), curb::Vec2(350, 1.85)}, curb::MarkingType::kDashed});
  scene.road.markings.push_back({{curb::Vec2(-50, -1.85), curb::Vec2(350, -1.85)}, curb::MarkingType::kDashed});
  scene.road.left_edge_m = {curb::Vec2(-50, 5.55), curb::Vec2(350, 5.55)};
  scene.road.right_edge_m = {curb::Vec2(-50, -5.55), curb::Vec2(350, -5.55)};
  scene.road.speed_limit_mps = 29.0;
  scene.ego = {1, curb::Vec2(0.0, 0.0), 0.0, curb::Vec2(25.0, 0.0), 4.8, 1.9, curb::ObjectClass::kCar, {}};
  scene.objects.push_back({2, curb::Vec2(30.0, 0.0), 0.0, curb::Vec2(15.0, 0.0), 4.5, 1.8, curb::ObjectClass::kCar, {}});

  auto road = curb::RoadModel::Create(scene.road);
  auto planner = curb::FrenetPlanner::Create(curb::PlannerConfig{});
  if (!road.ok() || !planner.ok()) return 1;
  curb::client::RemoteOracle oracle(std::shared_ptr<curb::client::Client>(std::move(*client)),
                                    std::chrono::milliseconds(500));
  auto plan = planner->Plan(scene, *road, oracle);
  if (!plan.ok()) {
    std::fprintf(stderr, "planner: %s\n", plan.status().ToString().c_str());
    return 1;
  }
  int allowed = 0;
  for (const auto& v : plan->verdicts) allowed += v.is_valid;
  std::printf("curbd allowed %d of %zu candidates", allowed, plan->candidates.size());
  if (plan->has_solution) {
    std::printf("; chose #%d: d %.2f m at %.1f m/s\n", plan->chosen_index, plan->chosen().target_d_m,
                plan->chosen().target_speed_mps);
  } else {
    std::printf("; no solution\n");
  }
  return 0;
}
