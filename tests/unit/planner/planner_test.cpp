// The reference sampling planner: polynomials, candidate geometry, cost ordering, configs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/polynomial.hpp"
#include "curb/planner/unconstrained_oracle.hpp"
#include "curb/road/frenet_scene.hpp"
#include "test_scenes.hpp"

namespace curb {
namespace {

using testing::EgoScene;
using testing::StraightRoad;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

const std::string kPlannerYaml = std::string(CURB_SOURCE_DIR) + "/config/planner.yaml";

PlannerConfig ShippedConfig() {
  Result<PlannerConfig> config = LoadPlannerConfig(kPlannerYaml);
  EXPECT_TRUE(config.ok()) << config.status().ToString();
  return config.ok() ? *config : PlannerConfig{};
}

FrenetPlanner MakePlanner(const PlannerConfig& config) {
  Result<FrenetPlanner> planner = FrenetPlanner::Create(config);
  EXPECT_TRUE(planner.ok()) << planner.status().ToString();
  return std::move(planner).value();
}

// --- Polynomials -------------------------------------------------------------------------

TEST(PolynomialTest, QuinticMeetsBothEnds) {
  const Polynomial p = Polynomial::Quintic(1.5, -0.7, 0.3, -4.2, 0.4, -0.2, 5.0);
  EXPECT_NEAR(p.Eval(0.0), 1.5, 1e-12);
  EXPECT_NEAR(p.Eval(0.0, 1), -0.7, 1e-12);
  EXPECT_NEAR(p.Eval(0.0, 2), 0.3, 1e-12);
  EXPECT_NEAR(p.Eval(5.0), -4.2, 1e-9);
  EXPECT_NEAR(p.Eval(5.0, 1), 0.4, 1e-9);
  EXPECT_NEAR(p.Eval(5.0, 2), -0.2, 1e-9);
}

TEST(PolynomialTest, QuarticMeetsSpeedAndAcceleration) {
  const Polynomial p = Polynomial::Quartic(10.0, 18.0, 0.5, 6.0, 0.0, 5.0);
  EXPECT_NEAR(p.Eval(0.0), 10.0, 1e-12);
  EXPECT_NEAR(p.Eval(0.0, 1), 18.0, 1e-12);
  EXPECT_NEAR(p.Eval(0.0, 2), 0.5, 1e-12);
  EXPECT_NEAR(p.Eval(5.0, 1), 6.0, 1e-9);
  EXPECT_NEAR(p.Eval(5.0, 2), 0.0, 1e-9);
  EXPECT_EQ(p.coefficients()[5], 0.0);
}

TEST(PolynomialTest, JerkIntegralMatchesQuadratureAndClosedForm) {
  const Polynomial p = Polynomial::Quintic(0.0, 0.3, 0.0, 3.7, 0.0, 0.0, 5.0);
  double numeric = 0.0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = (i + 0.5) * 5.0 / n;
    numeric += std::pow(p.Eval(t, 3), 2) * 5.0 / n;
  }
  EXPECT_NEAR(p.SquaredDerivativeIntegral(3, 5.0), numeric, 1e-6 * numeric);
  // Rest-to-rest quintic over distance D in time T: int jerk^2 = 720 D^2 / T^5.
  const Polynomial rest = Polynomial::Quintic(0.0, 0.0, 0.0, 3.7, 0.0, 0.0, 5.0);
  EXPECT_NEAR(rest.SquaredDerivativeIntegral(3, 5.0), 720.0 * 3.7 * 3.7 / 3125.0, 1e-9);
  // Quartic speed change dv in T from rest acceleration: int jerk^2 = 12 dv^2 / T^3.
  const Polynomial q = Polynomial::Quartic(0.0, 20.0, 0.0, 12.0, 0.0, 5.0);
  EXPECT_NEAR(q.SquaredDerivativeIntegral(3, 5.0), 12.0 * 64.0 / 125.0, 1e-9);
}

// --- Lateral targets ---------------------------------------------------------------------

TEST(LateralTargetsTest, MiddleLaneSpansNeighbourCentres) {
  const RoadModel road = StraightRoad();
  const Result<LateralTargets> t = ComputeLateralTargets(road, 50.0, testing::kLane2 + 0.4, ShippedConfig());
  ASSERT_TRUE(t.ok()) << t.status().ToString();
  ASSERT_EQ(t->targets_d_m.size(), 7u);
  EXPECT_NEAR(t->ego_lane_center_d_m, testing::kLane2, 1e-6);
  EXPECT_NEAR(t->ego_lane_width_m, 3.7, 1e-6);
  EXPECT_NEAR(t->targets_d_m.front(), testing::kLane1, 1e-6);
  EXPECT_NEAR(t->targets_d_m.back(), testing::kLane3, 1e-6);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(t->targets_d_m[i], testing::kLane1 - i * 3.7 / 3.0, 1e-6);
}

TEST(LateralTargetsTest, MissingNeighbourIsExtendedByLaneWidth) {
  const RoadModel road = StraightRoad();
  const Result<LateralTargets> left = ComputeLateralTargets(road, 50.0, testing::kLane1, ShippedConfig());
  ASSERT_TRUE(left.ok());
  EXPECT_NEAR(left->targets_d_m.front(), testing::kLane1 + 3.7, 1e-6);  // beyond the left edge
  EXPECT_NEAR(left->targets_d_m.back(), testing::kLane2, 1e-6);
  const Result<LateralTargets> right = ComputeLateralTargets(road, 50.0, testing::kLane3 - 0.3, ShippedConfig());
  ASSERT_TRUE(right.ok());
  EXPECT_NEAR(right->targets_d_m.front(), testing::kLane2, 1e-6);
  EXPECT_NEAR(right->targets_d_m.back(), testing::kLane3 - 3.7, 1e-6);
}

// --- Candidate geometry ------------------------------------------------------------------

class CandidateGeometryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = EgoScene(30.0, testing::kLane2 + 0.6, 15.0);
    scene_.ego.velocity_mps = Vec2(15.0, -0.4);
    scene_.ego.yaw_rad = std::atan2(-0.4, 15.0);
    Result<std::vector<Candidate>> c = planner_.Candidates(scene_, road_);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    candidates_ = std::move(c).value();
  }
  RoadModel road_ = StraightRoad();
  FrenetPlanner planner_ = MakePlanner(ShippedConfig());
  Scene scene_;
  std::vector<Candidate> candidates_;
};

TEST_F(CandidateGeometryTest, NinetyOneCandidatesOverTargetsAndSpeeds) {
  ASSERT_EQ(candidates_.size(), 91u);
  const std::vector<double> speeds = planner_.TargetSpeeds();
  ASSERT_EQ(speeds.size(), 13u);
  for (int j = 0; j < 13; ++j) EXPECT_NEAR(speeds[j], 2.0 * j, 1e-12);
  for (std::size_t i = 0; i < candidates_.size(); ++i) {
    const Candidate& c = candidates_[i];
    EXPECT_EQ(c.lateral_index, static_cast<int>(i / 13));
    EXPECT_EQ(c.speed_index, static_cast<int>(i % 13));
    EXPECT_NEAR(c.target_d_m, testing::kLane1 - c.lateral_index * 3.7 / 3.0, 1e-6);
    EXPECT_DOUBLE_EQ(c.target_speed_mps, speeds[c.speed_index]);
  }
}

TEST_F(CandidateGeometryTest, PolynomialBoundaryConditions) {
  for (const Candidate& c : candidates_) {
    const FrenetSample& first = c.frenet.front();
    const FrenetSample& last = c.frenet.back();
    EXPECT_NEAR(first.t_s, 0.0, 1e-12);
    EXPECT_NEAR(last.t_s, 5.0, 1e-12);
    EXPECT_NEAR(first.s_m, 30.0 + 200.0, 1e-6);  // s runs from the reference line's start at x = -200
    EXPECT_NEAR(first.d_m, testing::kLane2 + 0.6, 1e-6);
    EXPECT_NEAR(first.d_dot_mps, -0.4, 1e-6);
    EXPECT_NEAR(first.s_dot_mps, 15.0, 1e-6);
    EXPECT_NEAR(first.s_ddot_mps2, 0.0, 1e-12);
    EXPECT_NEAR(first.d_ddot_mps2, 0.0, 1e-12);
    EXPECT_NEAR(last.d_m, c.target_d_m, 1e-6);
    EXPECT_NEAR(last.d_dot_mps, 0.0, 1e-9);
    EXPECT_NEAR(last.d_ddot_mps2, 0.0, 1e-9);
    EXPECT_NEAR(last.s_dot_mps, c.target_speed_mps, 1e-9);
    EXPECT_NEAR(last.s_ddot_mps2, 0.0, 1e-9);
    // End speed of the Cartesian trajectory on a straight road at rest laterally.
    EXPECT_NEAR(c.trajectory.points.back().speed_mps, c.target_speed_mps, 1e-6);
    EXPECT_NEAR(c.trajectory.points.back().y_m, c.target_d_m, 1e-6);
  }
}

TEST_F(CandidateGeometryTest, TrajectoriesAreContinuousAndTimed) {
  for (const Candidate& c : candidates_) {
    ASSERT_EQ(c.trajectory.points.size(), 51u);
    ASSERT_EQ(c.frenet.size(), 51u);
    EXPECT_NEAR(c.trajectory.points.front().x_m, 30.0, 1e-6);
    EXPECT_NEAR(c.trajectory.points.front().y_m, testing::kLane2 + 0.6, 1e-6);
    for (std::size_t k = 1; k < c.trajectory.points.size(); ++k) {
      const TrajectoryPoint& a = c.trajectory.points[k - 1];
      const TrajectoryPoint& b = c.trajectory.points[k];
      EXPECT_NEAR(b.t_s - a.t_s, 0.1, 1e-9);
      const double step = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
      // No jumps: a step is the mean of the two speeds times dt, to second order.
      EXPECT_NEAR(step, 0.5 * (a.speed_mps + b.speed_mps) * 0.1, 0.02);
      EXPECT_LT(std::abs(WrapAngle(b.yaw_rad - a.yaw_rad)), 0.2);
      // Never backwards (the longitudinal profile is monotone from 15 m/s to >= 0).
      EXPECT_GE(b.x_m - a.x_m, -1e-9);
    }
  }
}

TEST_F(CandidateGeometryTest, SlicesAgreeWithTheRoadModelsFrenetView) {
  for (const Candidate& c : candidates_) {
    ASSERT_EQ(c.ego_at_slices.size(), 11u);
    for (int k = 0; k < 11; ++k) {
      const FrenetAgentState& e = c.ego_at_slices[k];
      const FrenetSample& f = c.frenet[static_cast<std::size_t>(5 * k)];
      EXPECT_NEAR(f.t_s, 0.5 * k, 1e-9);
      EXPECT_DOUBLE_EQ(e.s_m, f.s_m);
      EXPECT_DOUBLE_EQ(e.d_m, f.d_m);
      // The same state through AgentState -> ToFrenet (what encoders of expert data use).
      const TrajectoryPoint& p = c.trajectory.points[static_cast<std::size_t>(5 * k)];
      AgentState a = scene_.ego;
      a.center_m = Vec2(p.x_m, p.y_m);
      a.yaw_rad = p.yaw_rad;
      a.velocity_mps = p.speed_mps * Vec2(std::cos(p.yaw_rad), std::sin(p.yaw_rad));
      const FrenetAgentState g = ToFrenet(a, road_);
      EXPECT_NEAR(e.s_m, g.s_m, 1e-6);
      EXPECT_NEAR(e.d_m, g.d_m, 1e-6);
      EXPECT_NEAR(e.vs_mps, g.vs_mps, 1e-6);
      EXPECT_NEAR(e.vd_mps, g.vd_mps, 1e-6);
      EXPECT_NEAR(e.heading_rad, g.heading_rad, 1e-6);
      EXPECT_EQ(e.id, scene_.ego.id);
      EXPECT_DOUBLE_EQ(e.length_m, scene_.ego.length_m);
    }
  }
}

TEST(CandidateCurvedRoadTest, FollowsACurvedReferenceLine) {
  // A left-hand arc of radius 300 m: a lane-keeping candidate stays at its offset.
  RoadGeometry g;
  const double radius = 300.0;
  Polyline ref, left, right;
  for (int i = 0; i <= 200; ++i) {
    const double a = i * 0.004;  // 0 .. 0.8 rad
    const Vec2 c(radius * std::sin(a), radius - radius * std::cos(a));
    const Vec2 n(-std::sin(a), std::cos(a));
    ref.push_back(c);
    left.push_back(c + 2.0 * n);
    right.push_back(c - 9.0 * n);
  }
  g.reference_line_m = ref;
  g.left_edge_m = left;
  g.right_edge_m = right;
  g.markings = {{[&] {
                   Polyline m;
                   for (int i = 0; i <= 200; ++i) {
                     const double a = i * 0.004;
                     m.push_back(Vec2(radius * std::sin(a), radius - radius * std::cos(a)) -
                                 3.5 * Vec2(-std::sin(a), std::cos(a)));
                   }
                   return m;
                 }(),
                 MarkingType::kDashed}};
  g.speed_limit_mps = 20.0;
  Result<RoadModel> road = RoadModel::Create(g);
  ASSERT_TRUE(road.ok()) << road.status().ToString();
  Scene scene;
  const double a0 = 30.0 / radius;
  const Vec2 n0(-std::sin(a0), std::cos(a0));
  scene.ego = testing::Car(1, 0, 0, 0);
  scene.ego.center_m = Vec2(radius * std::sin(a0), radius - radius * std::cos(a0)) - 6.25 * n0;  // right lane centre
  scene.ego.yaw_rad = a0;
  // ds/dt = 20 m/s at the start: the tangential speed of the outer lane is (R + 6.25) / R larger.
  scene.ego.velocity_mps = 20.0 * (radius + 6.25) / radius * Vec2(std::cos(a0), std::sin(a0));
  scene.road = g;
  const FrenetPlanner planner = MakePlanner(ShippedConfig());
  Result<std::vector<Candidate>> c = planner.Candidates(scene, *road);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  // The lane to the right of the right lane does not exist: the targets extend past it.
  const Candidate& keep = (*c)[3 * 13 + 10];  // ego lane, 20 m/s
  EXPECT_NEAR(keep.target_d_m, -6.25, 0.05);
  for (const TrajectoryPoint& p : keep.trajectory.points) {
    // Distance from the arc's centre (0, R) is R + 6.25 (the lane is outside the arc).
    EXPECT_NEAR((Vec2(p.x_m, p.y_m) - Vec2(0, radius)).norm(), radius + 6.25, 0.05);
    EXPECT_NEAR(p.speed_mps, 20.0 * (radius + 6.25) / radius, 0.1);
  }
  // 100 m of s along the reference line turn the heading by 100 / R.
  EXPECT_NEAR(keep.trajectory.points.back().yaw_rad, a0 + 100.0 / radius, 0.01);
}

// --- Cost ordering -----------------------------------------------------------------------

TEST(PlannerCostTest, FreeRoadChoosesSpeedLimitInEgoLane) {
  const RoadModel road = StraightRoad(20.0);
  const Scene scene = EgoScene(30.0, testing::kLane2, 20.0);
  const FrenetPlanner planner = MakePlanner(ShippedConfig());
  UnconstrainedOracle oracle;
  Result<PlanResult> plan = planner.Plan(scene, road, oracle);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  ASSERT_TRUE(plan->has_solution);
  EXPECT_EQ(plan->candidates.size(), 91u);
  EXPECT_EQ(plan->verdicts.size(), 91u);
  EXPECT_EQ(plan->chosen().lateral_index, 3);
  EXPECT_EQ(plan->chosen().speed_index, 10);
  EXPECT_NEAR(plan->chosen().cost, 0.0, 1e-9);
  EXPECT_NEAR(plan->ego_lane_center_d_m, testing::kLane2, 1e-6);
  EXPECT_DOUBLE_EQ(plan->speed_limit_mps, 20.0);
}

TEST(PlannerCostTest, SpeedLimitAboveTheTargetsChoosesTheFastest) {
  const RoadModel road = StraightRoad(29.0);
  const Scene scene = EgoScene(30.0, testing::kLane2, 20.0, 29.0);
  const FrenetPlanner planner = MakePlanner(ShippedConfig());
  UnconstrainedOracle oracle;
  Result<PlanResult> plan = planner.Plan(scene, road, oracle);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->chosen().lateral_index, 3);
  EXPECT_EQ(plan->chosen().speed_index, 12);
}

TEST(PlannerCostTest, JerkierCandidatesCostMore) {
  const RoadModel road = StraightRoad(20.0);
  const Scene scene = EgoScene(30.0, testing::kLane2, 20.0);
  PlannerConfig config = ShippedConfig();
  const FrenetPlanner planner = MakePlanner(config);
  Result<std::vector<Candidate>> c = planner.Candidates(scene, road);
  ASSERT_TRUE(c.ok());
  const auto at = [&](int lat, int spd) -> const Candidate& { return (*c)[static_cast<std::size_t>(lat * 13 + spd)]; };
  // Lateral jerk grows with the lateral distance, longitudinal jerk with the speed change.
  for (int lat = 0; lat < 3; ++lat) {
    EXPECT_GT(at(lat, 10).lateral_jerk, at(lat + 1, 10).lateral_jerk);
    EXPECT_GT(at(6 - lat, 10).lateral_jerk, at(5 - lat, 10).lateral_jerk);
    EXPECT_GT(at(lat, 10).cost, at(lat + 1, 10).cost);
  }
  for (int spd = 0; spd < 10; ++spd) {
    EXPECT_GT(at(3, spd).longitudinal_jerk, at(3, spd + 1).longitudinal_jerk);
    EXPECT_GT(at(3, spd).cost, at(3, spd + 1).cost);
  }
  EXPECT_GT(at(3, 12).cost, at(3, 11).cost);
  // The cost is exactly the weighted sum of its terms.
  for (const Candidate& k : *c) {
    EXPECT_NEAR(k.cost,
                config.lateral_jerk_weight * k.lateral_jerk + config.longitudinal_jerk_weight * k.longitudinal_jerk +
                    config.speed_weight * k.speed_error_mps * k.speed_error_mps +
                    config.lane_offset_weight * k.lane_offset_m * k.lane_offset_m,
                1e-9);
  }
  // With jerk weights only, the ego lane at its current speed is the cheapest; doubling the
  // lateral weight makes a lane change cost more.
  config.speed_weight = 0.0;
  config.lane_offset_weight = 0.0;
  const FrenetPlanner jerk_only = MakePlanner(config);
  Result<std::vector<Candidate>> j = jerk_only.Candidates(scene, road);
  ASSERT_TRUE(j.ok());
  const auto cheapest = std::min_element(j->begin(), j->end(),
                                         [](const Candidate& a, const Candidate& b) { return a.cost < b.cost; });
  EXPECT_EQ(cheapest->lateral_index, 3);
  EXPECT_EQ(cheapest->speed_index, 10);
}

// An oracle that forbids a fixed set of candidates: the planner picks the cheapest of the rest.
class ForbidOracle final : public ConstraintOracle {
 public:
  explicit ForbidOracle(std::vector<int> forbidden) : forbidden_(std::move(forbidden)) {}
  std::string name() const override { return "forbid"; }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene&, const RoadModel&, const std::vector<Trajectory>& t,
                                              const CheckOptions&) override {
    ++calls;
    std::vector<TrajectoryVerdict> v(t.size());
    for (int i : forbidden_) {
      if (i < static_cast<int>(v.size())) {
        v[i].is_valid = false;
        v[i].reason = ViolationReason::kCollision;
      }
    }
    return v;
  }
  Result<DrivableMask> DrivableArea(const Scene&, const RoadModel&) override { return DrivableMask{}; }
  int calls = 0;

 private:
  std::vector<int> forbidden_;
};

TEST(PlannerCostTest, DisallowedCandidatesAreDroppedAndNoSolutionIsAResult) {
  const RoadModel road = StraightRoad(20.0);
  const Scene scene = EgoScene(30.0, testing::kLane2, 20.0);
  const FrenetPlanner planner = MakePlanner(ShippedConfig());
  ForbidOracle one({3 * 13 + 10});
  Result<PlanResult> plan = planner.Plan(scene, road, one);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(one.calls, 1);
  ASSERT_TRUE(plan->has_solution);
  EXPECT_NE(plan->chosen_index, 3 * 13 + 10);
  double best = 1e300;
  for (std::size_t i = 0; i < plan->candidates.size(); ++i) {
    if (i != 3 * 13 + 10) best = std::min(best, plan->candidates[i].cost);
  }
  EXPECT_DOUBLE_EQ(plan->chosen().cost, best);

  std::vector<int> all(91);
  for (int i = 0; i < 91; ++i) all[i] = i;
  ForbidOracle none(all);
  Result<PlanResult> empty = planner.Plan(scene, road, none);
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(empty->has_solution);
  EXPECT_EQ(empty->chosen_index, -1);
  EXPECT_EQ(empty->candidates.size(), 91u);
}

// An oracle with a strict and a relaxed constraint: strictly it forbids `strict_forbidden`,
// relaxed only `relaxed_forbidden`; it records the relaxed flag of every call.
class TwoLevelOracle final : public ConstraintOracle {
 public:
  TwoLevelOracle(std::vector<int> strict_forbidden, std::vector<int> relaxed_forbidden)
      : strict_(std::move(strict_forbidden)), relaxed_(std::move(relaxed_forbidden)) {}
  std::string name() const override { return "two_level"; }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene&, const RoadModel&, const std::vector<Trajectory>& t,
                                              const CheckOptions& options) override {
    relaxed_calls.push_back(options.relaxed);
    std::vector<TrajectoryVerdict> v(t.size());
    for (int i : options.relaxed ? relaxed_ : strict_) {
      if (i < static_cast<int>(v.size())) {
        v[i].is_valid = false;
        v[i].reason = ViolationReason::kLearnedConstraint;
      }
    }
    return v;
  }
  Result<DrivableMask> DrivableArea(const Scene&, const RoadModel&) override { return DrivableMask{}; }
  std::vector<bool> relaxed_calls;

 private:
  std::vector<int> strict_, relaxed_;
};

TEST(RelaxedFallbackTest, AsksRelaxedOnlyWhenTheStrictCheckAllowsNoCandidate) {
  const RoadModel road = StraightRoad(20.0);
  const Scene scene = EgoScene(30.0, testing::kLane2, 20.0);
  std::vector<int> all(91), all_but_two;
  for (int i = 0; i < 91; ++i) {
    all[i] = i;
    if (i != 5 && i != 40) all_but_two.push_back(i);
  }
  const FrenetPlanner planner = MakePlanner(ShippedConfig());
  ASSERT_TRUE(ShippedConfig().relaxed_fallback);

  // Strictly nothing is allowed; relaxed 5 and 40: the cheaper of the two, from the relaxed check.
  TwoLevelOracle fallback(all, all_but_two);
  Result<PlanResult> plan = planner.Plan(scene, road, fallback);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  EXPECT_EQ(fallback.relaxed_calls, (std::vector<bool>{false, true}));
  ASSERT_TRUE(plan->has_solution);
  EXPECT_TRUE(plan->relaxed_check);
  const int cheaper = plan->candidates[5].cost <= plan->candidates[40].cost ? 5 : 40;
  EXPECT_EQ(plan->chosen_index, cheaper);
  EXPECT_TRUE(plan->verdicts[5].is_valid);  // the relaxed check's verdicts
  EXPECT_FALSE(plan->verdicts[0].is_valid);

  // A strict solution: one check, the strict choice, even where relaxed would allow more.
  TwoLevelOracle strict_ok(all_but_two, {});
  Result<PlanResult> direct = planner.Plan(scene, road, strict_ok);
  ASSERT_TRUE(direct.ok());
  EXPECT_EQ(strict_ok.relaxed_calls, (std::vector<bool>{false}));
  EXPECT_FALSE(direct->relaxed_check);
  EXPECT_EQ(direct->chosen_index, cheaper);

  // Nothing allowed either way: no solution after both checks.
  TwoLevelOracle never(all, all);
  Result<PlanResult> none = planner.Plan(scene, road, never);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_solution);
  EXPECT_TRUE(none->relaxed_check);
  EXPECT_EQ(never.relaxed_calls.size(), 2u);

  // relaxed_fallback off: the paper's planner, one strict check and no solution.
  PlannerConfig paper = ShippedConfig();
  paper.relaxed_fallback = false;
  TwoLevelOracle off(all, all_but_two);
  Result<PlanResult> strict_only = MakePlanner(paper).Plan(scene, road, off);
  ASSERT_TRUE(strict_only.ok());
  EXPECT_EQ(off.relaxed_calls, (std::vector<bool>{false}));
  EXPECT_FALSE(strict_only->has_solution);
  EXPECT_FALSE(strict_only->relaxed_check);
}

// An oracle that forbids every trajectory holding a point at t <= 0 and flags the point at
// t = 1 s of the others: the planner must ask about the planned future only and report the
// violation index in the full candidate's points.
class StartPointOracle final : public ConstraintOracle {
 public:
  std::string name() const override { return "start_point"; }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene&, const RoadModel&, const std::vector<Trajectory>& t,
                                              const CheckOptions&) override {
    std::vector<TrajectoryVerdict> v(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) {
      const auto& pts = t[i].points;
      const bool has_start = std::any_of(pts.begin(), pts.end(), [](const TrajectoryPoint& p) { return p.t_s <= 0.0; });
      if (has_start || i % 2 == 1) {
        const auto at = std::find_if(pts.begin(), pts.end(), [](const TrajectoryPoint& p) { return p.t_s >= 1.0 - 1e-9; });
        v[i].is_valid = false;
        v[i].reason = ViolationReason::kCollision;
        v[i].first_violation_index = has_start ? 0 : static_cast<int>(at - pts.begin());
        v[i].first_violation_time_s = has_start ? 0.0 : at->t_s;
      }
      first_times.push_back(pts.empty() ? -1.0 : pts.front().t_s);
    }
    return v;
  }
  Result<DrivableMask> DrivableArea(const Scene&, const RoadModel&) override { return DrivableMask{}; }
  std::vector<double> first_times;
};

TEST(PlannerCostTest, OracleJudgesThePlannedFutureNotTheSharedStart) {
  const RoadModel road = StraightRoad(20.0);
  const Scene scene = EgoScene(30.0, testing::kLane2, 20.0);
  const FrenetPlanner planner = MakePlanner(ShippedConfig());
  StartPointOracle oracle;
  Result<PlanResult> plan = planner.Plan(scene, road, oracle);
  ASSERT_TRUE(plan.ok()) << plan.status().ToString();
  ASSERT_EQ(oracle.first_times.size(), 91u);
  for (double t : oracle.first_times) EXPECT_NEAR(t, 0.1, 1e-9);  // trajectory_dt_s = 0.1 s
  ASSERT_TRUE(plan->has_solution);
  EXPECT_EQ(plan->chosen_index % 2, 0);
  for (std::size_t i = 1; i < plan->verdicts.size(); i += 2) {
    const TrajectoryVerdict& v = plan->verdicts[i];
    ASSERT_FALSE(v.is_valid);
    const TrajectoryPoint& p = plan->candidates[i].trajectory.points[static_cast<std::size_t>(v.first_violation_index)];
    EXPECT_NEAR(p.t_s, 1.0, 1e-9) << "candidate " << i;
    EXPECT_NEAR(v.first_violation_time_s, 1.0, 1e-9);
  }
}

TEST(PlannerErrorsTest, BadInputsAreErrorsNotCrashes) {
  const FrenetPlanner planner = MakePlanner(ShippedConfig());
  Scene scene = EgoScene(30.0, testing::kLane2, 20.0);
  scene.ego.center_m.x() = std::nan("");
  UnconstrainedOracle oracle;
  EXPECT_EQ(planner.Plan(scene, StraightRoad(), oracle).status().code(), StatusCode::kInvalidArgument);
  const Scene ok_scene = EgoScene(30.0, testing::kLane2, 20.0, 0.0);
  const Result<PlanResult> no_limit = planner.Plan(ok_scene, StraightRoad(0.0), oracle);
  EXPECT_EQ(no_limit.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(no_limit.status().message().find("speed limit"), std::string::npos);
  RoadGeometry bare;
  bare.reference_line_m = {Vec2(0, 0), Vec2(100, 0)};
  bare.speed_limit_mps = 20.0;
  Result<RoadModel> bare_road = RoadModel::Create(bare);
  ASSERT_TRUE(bare_road.ok());
  EXPECT_EQ(planner.Plan(EgoScene(30.0, 0.0, 20.0), *bare_road, oracle).status().code(),
            StatusCode::kFailedPrecondition);
}

// --- Low-speed mode ----------------------------------------------------------------------

// Heading of a trajectory point against the straight test road (which runs along +x).
double RoadHeading(const TrajectoryPoint& p) { return WrapAngle(p.yaw_rad); }

TEST(LowSpeedModeTest, StandingEgoKeepsItsPlaceAndHeading) {
  // Standing 0.6 m left of its lane centre: every lateral target asks it to move sideways.
  const Scene scene = EgoScene(30.0, testing::kLane2 + 0.6, 0.0);
  const RoadModel road = StraightRoad();
  const PlannerConfig config = ShippedConfig();
  ASSERT_GT(config.low_speed_threshold_mps, 0.0);
  Result<std::vector<Candidate>> candidates = MakePlanner(config).Candidates(scene, road);
  ASSERT_TRUE(candidates.ok()) << candidates.status().ToString();
  for (const Candidate& c : *candidates) {
    EXPECT_TRUE(c.lateral_in_arc_length);
    const double travel = c.frenet.back().s_m - c.frenet.front().s_m;
    for (const TrajectoryPoint& p : c.trajectory.points) {
      // The heading never turns further from the road than the reach heading, on the spot or not.
      EXPECT_LE(std::abs(RoadHeading(p)), config.low_speed_max_heading_rad + 1e-6) << c.lateral_index;
    }
    if (c.speed_index == 0) {
      // Target speed 0 from standing: it stays where it is, as it is.
      EXPECT_NEAR(travel, 0.0, 1e-9);
      for (const TrajectoryPoint& p : c.trajectory.points) {
        EXPECT_NEAR(p.x_m, 30.0, 1e-9);
        EXPECT_NEAR(p.y_m, testing::kLane2 + 0.6, 1e-9);
        EXPECT_NEAR(p.yaw_rad, 0.0, 1e-9);
      }
    }
    // Sideways only as far as the path travelled allows: |shift| <= (8/15) tan(h) * max(travel, L).
    const double path = std::max(travel, config.low_speed_min_path_m);
    EXPECT_LE(std::abs(c.target_d_m - (testing::kLane2 + 0.6)),
              (8.0 / 15.0) * std::tan(config.low_speed_max_heading_rad) * path + 1e-9);
    EXPECT_NEAR(c.frenet.back().d_m, c.target_d_m, 1e-9);
    EXPECT_NEAR(c.lane_offset_m, c.target_d_m - testing::kLane2, 1e-9);
  }
}

TEST(LowSpeedModeTest, OffItIsThePapersPlannerThatSlidesAStandingEgoSideways) {
  PlannerConfig config = ShippedConfig();
  config.low_speed_threshold_mps = 0.0;
  const Scene scene = EgoScene(30.0, testing::kLane2 + 0.6, 0.0);
  Result<std::vector<Candidate>> candidates = MakePlanner(config).Candidates(scene, StraightRoad());
  ASSERT_TRUE(candidates.ok()) << candidates.status().ToString();
  // Lane keeping at target speed 0: d(t) reaches the lane centre 0.6 m away without moving
  // forward, so the motion (and the heading taken from it) is sideways.
  const Candidate& keep = (*candidates)[3 * 13 + 0];
  EXPECT_FALSE(keep.lateral_in_arc_length);
  EXPECT_NEAR(keep.target_d_m, testing::kLane2, 1e-9);
  EXPECT_NEAR(keep.trajectory.points.back().y_m, testing::kLane2, 1e-6);
  EXPECT_NEAR(keep.trajectory.points.back().x_m, 30.0, 1e-9);
  EXPECT_NEAR(std::abs(RoadHeading(keep.trajectory.points[25])), 1.5707963, 1e-3);
}

TEST(LowSpeedModeTest, LateralPathByTheChainRuleAtConstantSpeed) {
  // At a constant 4 m/s (below a threshold of 10) sigma = 4 t: d(t) = D(4 t), so the time
  // derivatives are 4^k D^(k) and the lateral jerk cost is 4^5 times D's over the 20 m.
  PlannerConfig config = ShippedConfig();
  config.low_speed_threshold_mps = 10.0;
  Scene scene = EgoScene(30.0, testing::kLane2 + 0.6, 4.0);
  Result<std::vector<Candidate>> candidates = MakePlanner(config).Candidates(scene, StraightRoad());
  ASSERT_TRUE(candidates.ok()) << candidates.status().ToString();
  const double reach = (8.0 / 15.0) * std::tan(config.low_speed_max_heading_rad) * 20.0;
  for (int lateral = 0; lateral < 7; ++lateral) {
    const Candidate& c = (*candidates)[lateral * 13 + 2];  // target speed 4 m/s
    ASSERT_TRUE(c.lateral_in_arc_length);
    ASSERT_NEAR(c.frenet.back().s_m - c.frenet.front().s_m, 20.0, 1e-9);
    // The nominal target, limited to the reach of a 20 m path.
    const double nominal = testing::kLane1 - lateral * 3.7 / 3.0;
    const double start = testing::kLane2 + 0.6;
    EXPECT_NEAR(c.target_d_m, start + std::clamp(nominal - start, -reach, reach), 1e-9);
    for (const FrenetSample& f : c.frenet) {
      const double sigma = 4.0 * f.t_s;
      EXPECT_NEAR(f.d_m, c.lateral.Eval(sigma), 1e-9);
      EXPECT_NEAR(f.d_dot_mps, 4.0 * c.lateral.Eval(sigma, 1), 1e-9);
      EXPECT_NEAR(f.d_ddot_mps2, 16.0 * c.lateral.Eval(sigma, 2), 1e-9);
    }
    const double expected = std::pow(4.0, 5) * c.lateral.SquaredDerivativeIntegral(3, 20.0);
    EXPECT_NEAR(c.lateral_jerk, expected, 1e-6 * std::max(1.0, expected)) << lateral;
  }
}

TEST(LowSpeedModeTest, CandidatesAboveTheThresholdKeepTheirTimeProfile) {
  // Start and target speed at or above the threshold: the paper's d(t), to the bit.
  PlannerConfig paper = ShippedConfig();
  paper.low_speed_threshold_mps = 0.0;
  const Scene scene = EgoScene(30.0, testing::kLane2 + 0.6, 15.0);
  Result<std::vector<Candidate>> with = MakePlanner(ShippedConfig()).Candidates(scene, StraightRoad());
  Result<std::vector<Candidate>> without = MakePlanner(paper).Candidates(scene, StraightRoad());
  ASSERT_TRUE(with.ok() && without.ok());
  int time_mode = 0;
  for (std::size_t i = 0; i < with->size(); ++i) {
    const Candidate& a = (*with)[i];
    const Candidate& b = (*without)[i];
    EXPECT_EQ(a.lateral_in_arc_length, a.target_speed_mps < ShippedConfig().low_speed_threshold_mps);
    if (a.lateral_in_arc_length) continue;
    ++time_mode;
    EXPECT_EQ(a.lateral.coefficients(), b.lateral.coefficients());
    EXPECT_DOUBLE_EQ(a.cost, b.cost);
    EXPECT_DOUBLE_EQ(a.trajectory.points.back().y_m, b.trajectory.points.back().y_m);
  }
  EXPECT_EQ(time_mode, 7 * 10);  // target speeds 6 .. 24 m/s
}

// --- Config ------------------------------------------------------------------------------

TEST(PlannerConfigTest, ShippedFileLoads) {
  Result<PlannerConfig> c = LoadPlannerConfig(kPlannerYaml);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->num_lateral_targets, 7);
  EXPECT_EQ(c->num_speed_targets, 13);
  EXPECT_DOUBLE_EQ(c->horizon_s, 5.0);
  EXPECT_DOUBLE_EQ(c->max_target_speed_mps, 24.0);
  EXPECT_DOUBLE_EQ(c->metrics.max_extrapolation_s, 0.5);
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(PlannerConfigTest, StrictKeysAndRanges) {
  const std::string text = ReadText(kPlannerYaml);
  ASSERT_FALSE(text.empty());
  const auto expect_error = [](const std::string& yaml, const std::string& key) {
    Result<PlannerConfig> c = ParsePlannerConfig(yaml, "test.yaml");
    ASSERT_FALSE(c.ok()) << key;
    EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(c.status().message().find(key), std::string::npos) << c.status().message();
  };
  expect_error(text + "\nhorizon_seconds: 5.0\n", "horizon_seconds");
  expect_error(Replace(text, "num_speed_targets: 13", "num_speed_targets: 1"), "num_speed_targets");
  expect_error(Replace(text, "lateral_jerk_weight: 1.0", "lateral_jerk_weight: -1.0"), "lateral_jerk_weight");
  expect_error(Replace(text, "max_target_speed_mps: 24.0", "max_target_speed_mps: fast"), "max_target_speed_mps");
  expect_error(Replace(text, "trajectory_dt_s: 0.1", "trajectory_dt_s: 0.3"), "trajectory_dt_s");
  expect_error(Replace(text, "slice_dt_s: 0.5", "slice_dt_s: 0.25"), "slice_dt_s");
  expect_error(Replace(text, "min_target_speed_mps: 0.0", "min_target_speed_mps: 30.0"), "max_target_speed_mps");
  expect_error(Replace(text, "  max_extrapolation_s: 0.5", "  max_extrapolation_s: 0.5\n  bogus: 1"), "metrics.bogus");
  expect_error(Replace(text, "speed_weight: 1.0\n", ""), "speed_weight");
  expect_error(Replace(text, "low_speed_max_heading_rad: 0.3", "low_speed_max_heading_rad: 2.0"),
               "low_speed_max_heading_rad");
  expect_error(Replace(text, "low_speed_min_path_m: 10.0\n", ""), "low_speed_min_path_m");
  expect_error(Replace(text, "low_speed_threshold_mps: 5.0", "low_speed_threshold_mps: -1.0"),
               "low_speed_threshold_mps");
  expect_error(Replace(text, "relaxed_fallback: true\n", ""), "relaxed_fallback");
  expect_error(Replace(text, "relaxed_fallback: true", "relaxed_fallback: sometimes"), "relaxed_fallback");
  expect_error(Replace(text, "check_batch_candidates: 0", "check_batch_candidates: -1"), "check_batch_candidates");
  expect_error(Replace(text, "check_batch_candidates: 0", "check_batch_candidates: 8.5"), "check_batch_candidates");
  expect_error(Replace(text, "check_batch_candidates: 0", "check_batch_candidates: 100000"), "check_batch_candidates");
  // The one optional key: absent is 0, every candidate in one check.
  Result<PlannerConfig> without = ParsePlannerConfig(Replace(text, "check_batch_candidates: 0\n", ""), "test.yaml");
  ASSERT_TRUE(without.ok()) << without.status().ToString();
  EXPECT_EQ(without->check_batch_candidates, 0);
  Result<PlannerConfig> eight = ParsePlannerConfig(Replace(text, "check_batch_candidates: 0", "check_batch_candidates: 8"),
                                                   "test.yaml");
  ASSERT_TRUE(eight.ok()) << eight.status().ToString();
  EXPECT_EQ(eight->check_batch_candidates, 8);
  // FrenetPlanner::Create applies the same rules to a config built in code.
  PlannerConfig bad;
  bad.trajectory_dt_s = 0.3;
  EXPECT_EQ(FrenetPlanner::Create(bad).status().code(), StatusCode::kInvalidArgument);
  PlannerConfig negative_batch;
  negative_batch.check_batch_candidates = -3;
  EXPECT_EQ(FrenetPlanner::Create(negative_batch).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(LoadPlannerConfig("/nonexistent/planner.yaml").status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace curb
