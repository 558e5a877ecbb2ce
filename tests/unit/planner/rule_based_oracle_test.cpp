// The rule-based oracle on hand-built scenes with known first violations.
#include "curb/planner/rule_based_oracle.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/planner/unconstrained_oracle.hpp"
#include "test_scenes.hpp"

namespace curb {
namespace {

using testing::Car;
using testing::EgoScene;
using testing::kLane1;
using testing::kLane2;
using testing::kLane3;
using testing::Line;
using testing::StraightRoad;

const std::string kRuleYaml = std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml";

RuleBasedConfig ShippedRules() {
  Result<RuleBasedConfig> c = LoadRuleBasedConfig(kRuleYaml);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? *c : RuleBasedConfig{};
}

RuleBasedOracle MakeOracle(const RuleBasedConfig& config) {
  Result<RuleBasedOracle> o = RuleBasedOracle::Create(config);
  EXPECT_TRUE(o.ok()) << o.status().ToString();
  return std::move(o).value();
}

TrajectoryVerdict CheckOne(RuleBasedOracle& oracle, const Scene& scene, const RoadModel& road, const Trajectory& t,
                           bool stop_at_first = true) {
  CheckOptions options;
  options.stop_at_first_violation = stop_at_first;
  Result<std::vector<TrajectoryVerdict>> v = oracle.Check(scene, road, {t}, options);
  EXPECT_TRUE(v.ok()) << v.status().ToString();
  if (!v.ok() || v->size() != 1) return {};
  return v->front();
}

RuleBasedConfig NoTimeGap() {
  RuleBasedConfig c = ShippedRules();
  c.time_gap_s = 0.0;
  c.standstill_distance_m = 0.0;
  return c;
}

TEST(RuleBasedOracleTest, FreeLaneIsAllowedWithPositiveMargin) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 10.0);
  scene.objects = {Car(2, 20.0, kLane1, 10.0), Car(3, 5.0, kLane3, 10.0)};
  RuleBasedOracle oracle = MakeOracle(ShippedRules());
  const TrajectoryVerdict v = CheckOne(oracle, scene, road, Line(0.0, kLane2, 10.0, 0.0, 51));
  EXPECT_TRUE(v.is_valid);
  EXPECT_EQ(v.first_violation_index, -1);
  EXPECT_EQ(v.reason, ViolationReason::kNone);
  // Nearest: the car in lane 3 alongside, 3.7 - 1.8 = 1.9 m away sideways (the road edges
  // are 3.7 * 1.5 - 0.9 = 4.65 m from the ego's sides).
  EXPECT_NEAR(v.margin, 1.9, 1e-6);
}

TEST(RuleBasedOracleTest, KnownCollisionWithAStationaryCar) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 10.0);
  scene.objects = {Car(7, 30.3, kLane2, 0.0)};
  RuleBasedOracle oracle = MakeOracle(NoTimeGap());
  // Fronts touch when 10 t + 2.25 = 30.3 - 2.25, t = 2.58 s: the first point inside is t = 2.6.
  const TrajectoryVerdict v = CheckOne(oracle, scene, road, Line(0.0, kLane2, 10.0, 0.0, 51));
  EXPECT_FALSE(v.is_valid);
  EXPECT_EQ(v.reason, ViolationReason::kCollision);
  EXPECT_EQ(v.first_violation_index, 26);
  EXPECT_NEAR(v.first_violation_time_s, 2.6, 1e-9);
  EXPECT_NEAR(v.margin, -0.2, 1e-6);  // 26 + 2.25 - (30.3 - 2.25) metres of overlap
  EXPECT_STREQ(ViolationReasonName(v.reason), "collision");
}

TEST(RuleBasedOracleTest, KnownCollisionWithALoggedCutIn) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 10.0);
  // A car in lane 1, 20 m ahead at the ego's speed, whose log moves it into lane 2 between
  // t = 1 s and t = 2 s.
  AgentState cut_in = Car(9, 20.0, kLane1, 10.0);
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.1 * i;
    const double w = std::clamp(t - 1.0, 0.0, 1.0);
    cut_in.future.points.push_back({t, 20.0 + 10.0 * t, kLane1 + w * (kLane2 - kLane1), 0.0, 10.0});
  }
  scene.objects = {cut_in};
  RuleBasedOracle oracle = MakeOracle(NoTimeGap());
  // The ego follows 20 m behind in its lane (no collision) ...
  EXPECT_TRUE(CheckOne(oracle, scene, road, Line(0.0, kLane2, 10.0, 0.0, 51)).is_valid);
  // ... but one driving at 20 m/s reaches it: 20 t + 2.25 > 20 + 10 t - 2.25 -> t > 1.55 s;
  // the cut-in is laterally at kLane1 + (t - 1) * -3.7, overlapping lane 2 (|dy| < 1.8) for
  // t > 1.513: the first point inside is t = 1.6 s.
  const TrajectoryVerdict v = CheckOne(oracle, scene, road, Line(0.0, kLane2, 20.0, 0.0, 51));
  EXPECT_EQ(v.reason, ViolationReason::kCollision);
  EXPECT_EQ(v.first_violation_index, 16);
  // A track that leaves the recording (future ends at 1 s) no longer constrains later times.
  scene.objects[0].center_m = Vec2(40.0, kLane2);
  scene.objects[0].future.points = {{0.0, 40.0, kLane2, 0.0, 0.0}, {1.0, 40.0, kLane2, 0.0, 0.0}};
  EXPECT_TRUE(CheckOne(oracle, scene, road, Line(0.0, kLane2, 20.0, 0.0, 51)).is_valid);
}

TEST(RuleBasedOracleTest, KnownOffRoadCase) {
  const RoadModel road = StraightRoad();
  const Scene scene = EgoScene(0.0, kLane1, 10.0);
  RuleBasedOracle oracle = MakeOracle(ShippedRules());
  // Crab to the left at 1 m/s with the heading along the road: the left side (y + 0.9)
  // crosses the left edge y = 0 after 0.95 s; the first point beyond is t = 1.0 s.
  Trajectory t;
  for (int i = 0; i <= 50; ++i) t.points.push_back({0.1 * i, 10.0 * 0.1 * i, kLane1 + 0.1 * i, 0.0, 10.0});
  const TrajectoryVerdict v = CheckOne(oracle, scene, road, t);
  EXPECT_FALSE(v.is_valid);
  EXPECT_EQ(v.reason, ViolationReason::kOffRoad);
  EXPECT_EQ(v.first_violation_index, 10);
  EXPECT_NEAR(v.margin, -0.05, 1e-6);
  // Evaluating every point: the index stays the first one, the margin is the worst.
  const TrajectoryVerdict all = CheckOne(oracle, scene, road, t, /*stop_at_first=*/false);
  EXPECT_EQ(all.first_violation_index, 10);
  EXPECT_NEAR(all.margin, -(kLane1 + 5.0 + 0.9), 1e-6);
  // The right edge too, with a configured edge margin.
  RuleBasedConfig with_margin = ShippedRules();
  with_margin.road_edge_margin_m = 0.5;
  RuleBasedOracle careful = MakeOracle(with_margin);
  Trajectory right;
  for (int i = 0; i <= 50; ++i) right.points.push_back({0.1 * i, 1.0 * i, kLane3 - 0.1 * i, 0.0, 10.0});
  // y - 0.9 - 0.5 < -11.1 -> y < -9.7 -> 0.1 i > 0.45: first index 5.
  const TrajectoryVerdict r = CheckOne(careful, EgoScene(0.0, kLane3, 10.0), road, right);
  EXPECT_EQ(r.reason, ViolationReason::kOffRoad);
  EXPECT_EQ(r.first_violation_index, 5);
}

TEST(RuleBasedOracleTest, KnownTimeGapViolation) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 15.0);
  scene.objects = {Car(4, 40.25, kLane2, 10.0), Car(5, 10.0, kLane1, 15.0)};
  RuleBasedOracle oracle = MakeOracle(ShippedRules());
  // Gap 35.75 - 5 t must stay >= 2 + 1.0 * 15 = 17 m: violated from t > 3.75 s, index 38.
  const TrajectoryVerdict v = CheckOne(oracle, scene, road, Line(0.0, kLane2, 15.0, 0.0, 51));
  EXPECT_FALSE(v.is_valid);
  EXPECT_EQ(v.reason, ViolationReason::kTimeGap);
  EXPECT_EQ(v.first_violation_index, 38);
  EXPECT_NEAR(v.first_violation_time_s, 3.8, 1e-9);
  EXPECT_NEAR(v.margin, 35.75 - 5.0 * 3.8 - 17.0, 1e-6);
  // Slowing to the leader's speed keeps the gap.
  EXPECT_TRUE(CheckOne(oracle, scene, road, Line(0.0, kLane2, 10.0, 0.0, 51)).is_valid);
  // With the default collision-only rules the same trajectory is allowed until contact.
  RuleBasedOracle collision_only = MakeOracle(NoTimeGap());
  EXPECT_TRUE(CheckOne(collision_only, scene, road, Line(0.0, kLane2, 15.0, 0.0, 51)).is_valid);
}

TEST(RuleBasedOracleTest, TimeGapIsEnforcedFromTheConfiguredTime) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 15.0);
  scene.objects = {Car(4, 15.0, kLane2, 15.0)};  // 10.5 m bumper gap, 17 m required
  RuleBasedOracle from_three = MakeOracle(ShippedRules());  // enforced from 3 s
  const TrajectoryVerdict late = CheckOne(from_three, scene, road, Line(0.0, kLane2, 15.0, 0.0, 51));
  EXPECT_EQ(late.reason, ViolationReason::kTimeGap);
  EXPECT_EQ(late.first_violation_index, 30);
  RuleBasedConfig from_one_config = ShippedRules();
  from_one_config.time_gap_enforced_from_s = 1.0;
  RuleBasedOracle from_one = MakeOracle(from_one_config);
  EXPECT_EQ(CheckOne(from_one, scene, road, Line(0.0, kLane2, 15.0, 0.0, 51)).first_violation_index, 10);
  RuleBasedConfig always = ShippedRules();
  always.time_gap_enforced_from_s = 0.0;
  RuleBasedOracle from_zero = MakeOracle(always);
  EXPECT_EQ(CheckOne(from_zero, scene, road, Line(0.0, kLane2, 15.0, 0.0, 51)).first_violation_index, 0);
  // A leader overlapping the ego's lane band by a little (|dy| = 1.7 < 0.9 + 0.9) counts;
  // one beside it (|dy| = 1.9) does not.
  scene.objects = {Car(4, 15.0, kLane2 + 1.7, 15.0)};
  EXPECT_EQ(CheckOne(from_zero, scene, road, Line(0.0, kLane2, 15.0, 0.0, 51)).reason, ViolationReason::kTimeGap);
  scene.objects = {Car(4, 15.0, kLane2 + 1.9, 15.0)};
  EXPECT_TRUE(CheckOne(from_zero, scene, road, Line(0.0, kLane2, 15.0, 0.0, 51)).is_valid);
}

TEST(RuleBasedOracleTest, MalformedTrajectoriesGetInvalidInputVerdicts) {
  const RoadModel road = StraightRoad();
  const Scene scene = EgoScene(0.0, kLane2, 10.0);
  RuleBasedOracle oracle = MakeOracle(ShippedRules());
  Trajectory nan = Line(0.0, kLane2, 10.0, 0.0, 20);
  nan.points[7].y_m = std::nan("");
  Trajectory back = Line(0.0, kLane2, 10.0, 0.0, 20);
  back.points[12].t_s = back.points[11].t_s;
  Trajectory past = Line(0.0, kLane2, 10.0, 0.0, 20);
  for (auto& p : past.points) p.t_s -= 0.5;
  Result<std::vector<TrajectoryVerdict>> v =
      oracle.Check(scene, road, {nan, Trajectory{}, back, Line(0.0, kLane2, 10.0, 0.0, 20), past}, {});
  ASSERT_TRUE(v.ok()) << v.status().ToString();
  ASSERT_EQ(v->size(), 5u);
  EXPECT_EQ((*v)[0].reason, ViolationReason::kInvalidInput);
  EXPECT_EQ((*v)[0].first_violation_index, 7);
  EXPECT_EQ((*v)[1].reason, ViolationReason::kInvalidInput);
  EXPECT_EQ((*v)[1].first_violation_index, -1);
  EXPECT_FALSE((*v)[1].is_valid);
  EXPECT_EQ((*v)[2].reason, ViolationReason::kInvalidInput);
  EXPECT_EQ((*v)[2].first_violation_index, 12);
  EXPECT_TRUE((*v)[3].is_valid);
  EXPECT_EQ((*v)[4].reason, ViolationReason::kOutsideGrid);
  EXPECT_EQ((*v)[4].first_violation_index, 0);

  UnconstrainedOracle free;
  Result<std::vector<TrajectoryVerdict>> u = free.Check(scene, road, {nan, Line(0.0, kLane2, 10.0, 0.0, 20)}, {});
  ASSERT_TRUE(u.ok());
  EXPECT_EQ((*u)[0].reason, ViolationReason::kInvalidInput);
  EXPECT_TRUE((*u)[1].is_valid);
}

TEST(RuleBasedOracleTest, AbsurdRequestsAndScenesAreStatusErrors) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 10.0);
  RuleBasedOracle oracle = MakeOracle(ShippedRules());
  UnconstrainedOracle free;
  const std::vector<Trajectory> many(1001, Line(0.0, kLane2, 10.0, 0.0, 2));
  EXPECT_EQ(oracle.Check(scene, road, many, {}).status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(free.Check(scene, road, many, {}).status().code(), StatusCode::kResourceExhausted);
  const std::vector<Trajectory> long_one = {Line(0.0, kLane2, 10.0, 0.0, 2), Line(0.0, kLane2, 10.0, 0.0, 1001)};
  const Status s = oracle.Check(scene, road, long_one, {}).status();
  EXPECT_EQ(s.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(s.message().find("trajectory 1"), std::string::npos) << s.message();
  EXPECT_TRUE(oracle.Check(scene, road, std::vector<Trajectory>(1000, Line(0.0, kLane2, 10.0, 0.0, 3)), {}).ok());

  scene.objects = {Car(42, 20.0, kLane2, 10.0)};
  scene.objects[0].width_m = std::nan("");
  const Status bad = oracle.Check(scene, road, {Line(0.0, kLane2, 10.0, 0.0, 3)}, {}).status();
  EXPECT_EQ(bad.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.message().find("42"), std::string::npos) << bad.message();
  EXPECT_EQ(oracle.DrivableArea(scene, road).status().code(), StatusCode::kInvalidArgument);

  RoadGeometry bare;
  bare.reference_line_m = {Vec2(0, 0), Vec2(100, 0)};
  Result<RoadModel> no_edges = RoadModel::Create(bare);
  ASSERT_TRUE(no_edges.ok());
  EXPECT_EQ(oracle.Check(EgoScene(0.0, 0.0, 10.0), *no_edges, {Line(0.0, 0.0, 10.0, 0.0, 3)}, {}).status().code(),
            StatusCode::kFailedPrecondition);
}

// --- Drivable area -----------------------------------------------------------------------

Scene BusyScene() {
  Scene scene = EgoScene(30.0, kLane2, 15.0);
  scene.objects = {Car(2, 45.37, kLane1 + 0.13, 12.0), Car(3, 60.13, kLane2 - 0.21, 10.0),
                   Car(4, 20.71, kLane3, 18.0, 12.3, 2.55)};
  scene.objects[0].yaw_rad = 0.05;
  scene.objects[0].velocity_mps = 12.0 * Vec2(std::cos(0.05), std::sin(0.05));
  return scene;
}

TEST(RuleBasedDrivableAreaTest, SlicesFollowTheMaskConvention) {
  const RoadModel road = StraightRoad();
  const Scene scene = BusyScene();
  RuleBasedOracle oracle = MakeOracle(ShippedRules());
  Result<DrivableMask> mask = oracle.DrivableArea(scene, road);
  ASSERT_TRUE(mask.ok()) << mask.status().ToString();
  EXPECT_EQ(mask->spec.rows, 32);
  EXPECT_EQ(mask->spec.cols, 128);
  EXPECT_DOUBLE_EQ(mask->stamp_s, scene.stamp_s);
  ASSERT_EQ(mask->slices.size(), 11u);
  for (int k = 0; k < 11; ++k) {
    const MaskSlice& s = mask->slices[k];
    EXPECT_NEAR(s.t_s, 0.5 * k, 1e-12);
    EXPECT_NEAR(s.origin.x_m, 30.0 + 15.0 * 0.5 * k, 1e-6);
    EXPECT_NEAR(s.origin.y_m, kLane2, 1e-6);
    EXPECT_NEAR(s.origin.yaw_rad, 0.0, 1e-9);
    ASSERT_EQ(s.free_probability.size(), 32u * 128u);
  }
  // Slice 0: the ego's own cell (rows 15/16 straddle its centre) is free; a cell on the
  // car ahead in lane 2 (30.13 m ahead, d -0.21) is not; rows beyond the left edge are not.
  const MaskSlice& s0 = mask->slices[0];
  const auto cell = [&](const MaskSlice& s, double s_rel, double d_rel) {
    const int c = static_cast<int>(std::floor(s_rel / 0.5 + 64));
    const int r = static_cast<int>(std::floor(16 - d_rel / 0.5));
    return s.free_probability[static_cast<std::size_t>(r * 128 + c)];
  };
  EXPECT_EQ(cell(s0, 0.1, 0.1), 255);
  EXPECT_EQ(cell(s0, 30.2, -0.3), 0);
  EXPECT_EQ(cell(s0, 0.1, 5.8), 0);    // d = -5.55 + 5.8 = 0.25 > 0: the left side is off the road
  EXPECT_EQ(cell(s0, 0.1, -6.0), 0);   // right side beyond -11.1
  UnconstrainedOracle free;
  Result<DrivableMask> all = free.DrivableArea(scene, road);
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->slices.size(), 11u);
  for (const MaskSlice& s : all->slices) {
    for (std::uint8_t v : s.free_probability) ASSERT_EQ(v, 255);
  }
  EXPECT_NEAR(all->slices[4].origin.x_m, mask->slices[4].origin.x_m, 1e-12);
}

TEST(RuleBasedDrivableAreaTest, EveryCellAgreesWithCheck) {
  const RoadModel road = StraightRoad();
  const Scene scene = BusyScene();
  RuleBasedOracle oracle = MakeOracle(ShippedRules());
  Result<DrivableMask> mask = oracle.DrivableArea(scene, road);
  ASSERT_TRUE(mask.ok());
  int blocked = 0, mismatches = 0;
  for (int k : {0, 3, 6, 10}) {
    const MaskSlice& slice = mask->slices[k];
    std::vector<Trajectory> cells;
    for (int r = 0; r < 32; ++r) {
      for (int c = 0; c < 128; ++c) {
        const double x = slice.origin.x_m + (c + 0.5 - 64) * 0.5;
        const double y = slice.origin.y_m + (16 - r - 0.5) * 0.5;
        cells.push_back({{{slice.t_s, x, y, 0.0, 15.0}}});
      }
    }
    for (std::size_t begin = 0; begin < cells.size(); begin += 1000) {
      const std::vector<Trajectory> batch(cells.begin() + begin,
                                          cells.begin() + std::min(cells.size(), begin + 1000));
      Result<std::vector<TrajectoryVerdict>> v = oracle.Check(scene, road, batch, {});
      ASSERT_TRUE(v.ok()) << v.status().ToString();
      for (std::size_t i = 0; i < batch.size(); ++i) {
        const bool free = slice.free_probability[begin + i] == 255;
        if (!free) ++blocked;
        if (free != (*v)[i].is_valid) ++mismatches;
      }
    }
  }
  EXPECT_GT(blocked, 4 * 32 * 128 / 4);  // the edges alone block a good part of every slice
  EXPECT_EQ(mismatches, 0);
}

// --- Planning with the rules ---------------------------------------------------------------

TEST(RuleBasedPlanningTest, PlannerAvoidsAStoppedCarAhead) {
  const RoadModel road = StraightRoad(20.0);
  Scene scene = EgoScene(0.0, kLane2, 20.0);
  scene.objects = {Car(2, 60.0, kLane2, 0.0)};
  Result<PlannerConfig> pc = LoadPlannerConfig(std::string(CURB_SOURCE_DIR) + "/config/planner.yaml");
  ASSERT_TRUE(pc.ok());
  Result<FrenetPlanner> planner = FrenetPlanner::Create(*pc);
  ASSERT_TRUE(planner.ok());
  UnconstrainedOracle free;
  RuleBasedOracle rules = MakeOracle(ShippedRules());
  Result<PlanResult> naive = planner->Plan(scene, road, free);
  Result<PlanResult> safe = planner->Plan(scene, road, rules);
  ASSERT_TRUE(naive.ok() && safe.ok());
  ASSERT_TRUE(naive->has_solution && safe->has_solution);
  Result<TrajectoryOutcome> crash = EvaluateOutcome(naive->chosen().trajectory, scene, road, pc->metrics);
  Result<TrajectoryOutcome> fine = EvaluateOutcome(safe->chosen().trajectory, scene, road, pc->metrics);
  ASSERT_TRUE(crash.ok() && fine.ok());
  EXPECT_TRUE(crash->collision);      // 20 m/s straight into the stopped car
  EXPECT_FALSE(fine->collision);
  EXPECT_FALSE(fine->off_road);
  EXPECT_NE(safe->chosen().lateral_index, 3);  // a lane change is cheaper than stopping
  int rejected = 0;
  for (const auto& v : safe->verdicts) rejected += v.is_valid ? 0 : 1;
  EXPECT_GT(rejected, 20);  // every fast candidate that stays in lane 2 is blocked
}

// --- Config ------------------------------------------------------------------------------

TEST(RuleBasedConfigTest, ShippedFileLoadsAndIsStrict) {
  const RuleBasedConfig c = ShippedRules();
  EXPECT_DOUBLE_EQ(c.time_gap_s, 1.0);
  EXPECT_DOUBLE_EQ(c.standstill_distance_m, 2.0);
  std::ifstream in(kRuleYaml);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto expect_error = [](const std::string& yaml, const std::string& key) {
    Result<RuleBasedConfig> r = ParseRuleBasedConfig(yaml, "rules.yaml");
    ASSERT_FALSE(r.ok()) << key;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find(key), std::string::npos) << r.status().message();
  };
  expect_error(text + "\ntime_headway_s: 1.0\n", "time_headway_s");
  std::string negative = text;
  negative.replace(negative.find("time_gap_s: 1.0"), 15, "time_gap_s: -1.0");
  expect_error(negative, "time_gap_s");
  std::string huge = text;
  huge.replace(huge.find("collision_margin_m: 0.0"), 23, "collision_margin_m: 99");
  expect_error(huge, "collision_margin_m");
  std::string missing = text;
  missing.replace(missing.find("standstill_distance_m: 2.0"), 26, "");
  expect_error(missing, "standstill_distance_m");
  RuleBasedConfig bad;
  bad.max_extrapolation_s = std::nan("");
  EXPECT_EQ(RuleBasedOracle::Create(bad).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace curb
