// `curb check`: checks the reference planner's candidates of one scene against the running
// curbd and prints one verdict per candidate.
#include <cstdio>
#include <limits>

#include "args.hpp"
#include "commands.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "dds_options.hpp"

namespace curb::cli {
namespace {

constexpr const char* kUsage =
    "usage: curb check --data FILE --vehicle ID --frame N [--planner-config FILE] [--deadline-ms MS]\n"
    "                  [--relaxed] [DDS flags]\n"
    "  --data     NGSIM trajectory file or CommonRoad 2020a XML scenario\n"
    "  --vehicle  vehicle id used as the ego; --frame its frame (0-based)\n"
    "  --planner-config  reference planner config (default config/planner.yaml: 91 candidates)\n"
    "  --deadline-ms     deadline of the request (default 2000)\n"
    "  --relaxed  check against the backend's relaxed constraint (a learned model's fallback threshold)\n";

constexpr CommandErrors kErrors{"curb check", kUsage};

}  // namespace

int RunCheck(const std::vector<std::string>& argv) {
  const std::vector<std::string> flags = WithDdsFlags({"data", "vehicle", "frame", "planner-config", "deadline-ms"});
  const auto args = Args::Parse(argv, flags, {"relaxed"});
  if (!args.ok()) return kErrors.Usage(args.status());
  const auto data = args->Required("data");
  if (!data.ok()) return kErrors.Usage(data.status());
  const auto vehicle = args->RequiredInteger("vehicle", std::numeric_limits<long long>::min(),
                                             std::numeric_limits<long long>::max());
  if (!vehicle.ok()) return kErrors.Usage(vehicle.status());
  const auto frame = args->RequiredInteger("frame", 0, std::numeric_limits<int>::max());
  if (!frame.ok()) return kErrors.Usage(frame.status());
  const auto planner_config = args->Optional("planner-config", "config/planner.yaml");
  if (!planner_config.ok()) return kErrors.Usage(planner_config.status());
  const auto deadline_ms = args->Integer("deadline-ms", 2000, 1, 3600000);
  if (!deadline_ms.ok()) return kErrors.Usage(deadline_ms.status());

  auto pc = LoadPlannerConfig(*planner_config);
  if (!pc.ok()) return kErrors.Fail(pc.status());
  auto planner = FrenetPlanner::Create(*pc);
  if (!planner.ok()) return kErrors.Fail(planner.status());
  auto recording = LoadRecording(*data);
  if (!recording.ok()) return kErrors.Fail(recording.status());
  auto scene = SceneOf(*recording, *vehicle, static_cast<int>(*frame));
  if (!scene.ok()) return kErrors.Fail(scene.status());
  auto road = RoadModel::Create(scene->road);
  if (!road.ok()) return kErrors.Fail(road.status().WithContext("scene.road"));
  auto candidates = planner->Candidates(*scene, *road);
  if (!candidates.ok()) return kErrors.Fail(candidates.status());
  std::vector<Trajectory> trajectories;
  for (const auto& c : *candidates) trajectories.push_back(c.trajectory);

  auto client = ConnectFromArgs(*args, "curb_check");
  if (!client.ok()) return kErrors.Fail(client.status());
  CheckOptions options;
  options.relaxed = args->Has("relaxed");
  auto reply = (*client)->Check(*scene, trajectories, std::chrono::milliseconds(*deadline_ms), options);
  if (!reply.ok()) return kErrors.Fail(reply.status());

  // lateral: d(t) ("time") or, in the planner's low-speed mode, d of the arc length ("arc").
  std::printf("%5s %4s %7s %6s %9s %6s %-18s %5s %7s %9s %9s\n", "cand", "lat", "lateral", "d_m", "v_mps", "valid",
              "reason", "index", "t_s", "margin", "cost");
  int valid = 0;
  for (size_t i = 0; i < candidates->size(); ++i) {
    const Candidate& c = (*candidates)[i];
    const TrajectoryVerdict& v = reply->verdicts[i];
    valid += v.is_valid;
    std::printf("%5zu %4d %7s %6.2f %9.2f %6s %-18s %5d %7.2f %9.3f %9.2f\n", i, c.lateral_index,
                c.lateral_in_arc_length ? "arc" : "time", c.target_d_m, c.target_speed_mps, v.is_valid ? "yes" : "no",
                ViolationReasonName(v.reason), v.first_violation_index, v.first_violation_time_s, v.margin, c.cost);
  }
  std::printf("%d of %zu candidates allowed; round trip %.2f ms (curbd: %.2f ms queued, %.2f ms computing; request %s)\n",
              valid, candidates->size(), reply->round_trip_s * 1e3, reply->queue_time_s * 1e3,
              reply->compute_time_s * 1e3, reply->request_id.c_str());
  return 0;
}

}  // namespace curb::cli
