#include "curb/serving/backends.hpp"

#include <malloc.h>

#include <algorithm>

#include "curb/model/learned_oracle.hpp"
#include "curb/model/networks.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"

namespace curb::serving {

namespace {

bool IsLearned(const CurbdConfig& config) { return model::ParseLearnedVariant(config.backend).has_value(); }

}  // namespace

Result<std::unique_ptr<ConstraintOracle>> MakeBackend(const CurbdConfig& config) {
  if (config.backend == "rule_based") {
    CURB_ASSIGN_OR_RETURN(RuleBasedConfig rb, LoadRuleBasedConfig(config.rule_based_config));
    CURB_ASSIGN_OR_RETURN(RuleBasedOracle oracle, RuleBasedOracle::Create(rb));
    return std::unique_ptr<ConstraintOracle>(std::make_unique<RuleBasedOracle>(std::move(oracle)));
  }
  if (IsLearned(config)) {
    return model::LoadLearnedOracle(config.model_dir, config.backend);
  }
  return InvalidArgumentError("backend: unknown backend '" + config.backend + "'");
}

void ConfigureServingProcess() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_ARENA_MAX, 1);
}

void PrepareBackendThread(const CurbdConfig& config) {
  if (IsLearned(config)) {
    model::ConfigureTorchThreads(1);
    model::SetBlasThreads(1);  // see ConfigureBackendProcess; set again per thread (see header)
  }
}

Status WarmUpBackend(ConstraintOracle& oracle) {
  constexpr double kLaneWidthM = 3.7;
  Scene scene;
  scene.stamp_s = 0.0;
  RoadGeometry& road = scene.road;
  road.speed_limit_mps = 29.0;
  for (double x = -100.0; x <= 300.0; x += 10.0) {
    road.reference_line_m.emplace_back(x, 0.0);
    road.left_edge_m.emplace_back(x, 1.5 * kLaneWidthM);
    road.right_edge_m.emplace_back(x, -1.5 * kLaneWidthM);
  }
  for (double y : {0.5 * kLaneWidthM, -0.5 * kLaneWidthM}) {
    LaneMarking m;
    m.type = MarkingType::kDashed;
    for (double x = -100.0; x <= 300.0; x += 10.0) m.points_m.emplace_back(x, y);
    road.markings.push_back(std::move(m));
  }
  const auto car = [](std::int64_t id, double x_m, double v_mps) {
    AgentState a;
    a.id = id;
    a.center_m = Vec2(x_m, 0.0);
    a.velocity_mps = Vec2(v_mps, 0.0);
    a.length_m = 4.5;
    a.width_m = 1.8;
    a.object_class = ObjectClass::kCar;
    return a;
  };
  scene.ego = car(1, 0.0, 20.0);
  scene.objects.push_back(car(2, 30.0, 18.0));
  // The reference planner's shape of request: 7 lateral targets x 13 speeds, 11 poses each.
  std::vector<Trajectory> candidates;
  for (int lateral = -3; lateral <= 3; ++lateral) {
    for (int speed = 0; speed < 13; ++speed) {
      const double d_m = 0.5 * kLaneWidthM * lateral;
      const double target_mps = 2.0 * speed;
      Trajectory t;
      for (int k = 0; k <= 10; ++k) {
        const double t_s = 0.5 * k;
        const double blend = std::min(1.0, t_s / 5.0);
        TrajectoryPoint p;
        p.t_s = t_s;
        p.speed_mps = 20.0 + (target_mps - 20.0) * blend;
        p.x_m = t_s * (20.0 + 0.5 * (target_mps - 20.0) * blend);
        p.y_m = d_m * blend;
        t.points.push_back(p);
      }
      candidates.push_back(std::move(t));
    }
  }
  CURB_ASSIGN_OR_RETURN(RoadModel road_model, RoadModel::Create(road));
  CURB_RETURN_IF_ERROR_CTX(oracle.Check(scene, road_model, candidates, CheckOptions{}).status(), "warm-up check");
  CURB_RETURN_IF_ERROR_CTX(oracle.DrivableArea(scene, road_model).status(), "warm-up drivable area");
  return Status::Ok();
}

std::string ConfigureBackendProcess(const CurbdConfig& config) {
  if (!IsLearned(config)) return "no BLAS settings (rule_based)";
  return model::SetBlasThreads(1) ? "OpenBLAS runs on the calling threads only (pool size 1)"
                                  : "the BLAS behind libtorch is not OpenBLAS: its threads are left as they are";
}

}  // namespace curb::serving
