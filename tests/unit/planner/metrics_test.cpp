// Evaluation metrics on hand-built scenes with known collisions and off-road cases.
#include "curb/planner/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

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

const MetricsConfig kMetrics{0.5};

TEST(MetricsTest, CleanTrajectoryHasNoEvents) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 10.0);
  scene.objects = {Car(2, 20.0, kLane1, 10.0), Car(3, 8.0, kLane3, 10.0)};
  Result<TrajectoryOutcome> o = EvaluateOutcome(Line(0.0, kLane2, 10.0, 0.0, 51), scene, road, kMetrics);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_FALSE(o->collision);
  EXPECT_FALSE(o->off_road);
  EXPECT_EQ(o->collision_index, -1);
  EXPECT_EQ(o->off_road_index, -1);
  EXPECT_NEAR(o->min_edge_clearance_m, 4.65, 1e-6);
}

TEST(MetricsTest, KnownCollisionWithReplayedFuture) {
  const RoadModel road = StraightRoad();
  Scene scene = EgoScene(0.0, kLane2, 10.0);
  // A logged leader that brakes from 10 m/s to a stop at 25.5 m: x(t) = 20.5 + 10 t - t^2 for t <= 5.
  AgentState leader = Car(77, 20.5, kLane2, 10.0);
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.1 * i;
    leader.future.points.push_back({t, 20.5 + 10.0 * t - t * t, kLane2, 0.0, 10.0 - 2.0 * t});
  }
  scene.objects = {Car(5, 0.0, kLane3, 10.0), leader};
  // The ego keeps 10 m/s: contact when 10 t + 4.5 > 20.5 + 10 t - t^2, t > 4 s; first point 4.1 s.
  Result<TrajectoryOutcome> o = EvaluateOutcome(Line(0.0, kLane2, 10.0, 0.0, 51), scene, road, kMetrics);
  ASSERT_TRUE(o.ok());
  EXPECT_TRUE(o->collision);
  EXPECT_EQ(o->collision_index, 41);
  EXPECT_NEAR(o->collision_time_s, 4.1, 1e-9);
  EXPECT_EQ(o->collision_object_id, 77);
  EXPECT_FALSE(o->off_road);
  // A leader whose log ends at 2 s (it left the recording) is not hit afterwards.
  scene.objects[1].future.points.resize(21);
  Result<TrajectoryOutcome> gone = EvaluateOutcome(Line(0.0, kLane2, 10.0, 0.0, 51), scene, road, kMetrics);
  ASSERT_TRUE(gone.ok());
  EXPECT_FALSE(gone->collision);
}

TEST(MetricsTest, KnownOffRoadCase) {
  const RoadModel road = StraightRoad();
  const Scene scene = EgoScene(0.0, kLane3, 10.0);
  // Crab right at 1 m/s: the right side (y - 0.9) passes y = -11.1 after 0.95 s.
  Trajectory t;
  for (int i = 0; i <= 50; ++i) t.points.push_back({0.1 * i, 1.0 * i, kLane3 - 0.1 * i, 0.0, 10.0});
  Result<TrajectoryOutcome> o = EvaluateOutcome(t, scene, road, kMetrics);
  ASSERT_TRUE(o.ok());
  EXPECT_TRUE(o->off_road);
  EXPECT_EQ(o->off_road_index, 10);
  EXPECT_NEAR(o->off_road_time_s, 1.0, 1e-9);
  EXPECT_NEAR(o->min_edge_clearance_m, -(5.0 - 0.95), 1e-6);
  EXPECT_FALSE(o->collision);
  // Rotated boxes: a car turned 90 degrees at the lane-1 centre sticks out by 2.25 - 1.85.
  Trajectory turned{{{0.0, 0.0, kLane1, std::numbers::pi / 2, 0.0}}};
  Result<TrajectoryOutcome> r = EvaluateOutcome(turned, scene, road, kMetrics);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->off_road);
  EXPECT_NEAR(r->min_edge_clearance_m, -0.4, 1e-6);
}

TEST(MetricsTest, MalformedInputsAreErrors) {
  const RoadModel road = StraightRoad();
  const Scene scene = EgoScene(0.0, kLane2, 10.0);
  EXPECT_EQ(EvaluateOutcome(Trajectory{}, scene, road, kMetrics).status().code(), StatusCode::kInvalidArgument);
  Trajectory nan = Line(0.0, kLane2, 10.0, 0.0, 5);
  nan.points[3].yaw_rad = std::nan("");
  const Status s = EvaluateOutcome(nan, scene, road, kMetrics).status();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("point 3"), std::string::npos) << s.message();
}

TEST(DisplacementErrorsTest, KnownOffsets) {
  const Trajectory planned = Line(0.0, kLane2, 10.0, 0.0, 51);
  // The human 1 m to the left at 0.5 s steps: ADE = FDE = 1.
  const Trajectory beside = Line(0.0, kLane2 + 1.0, 10.0, 0.0, 11, 0.5);
  Result<DisplacementErrors> e = ComputeDisplacementErrors(planned, beside);
  ASSERT_TRUE(e.ok()) << e.status().ToString();
  EXPECT_NEAR(e->ade_m, 1.0, 1e-9);
  EXPECT_NEAR(e->fde_m, 1.0, 1e-9);
  EXPECT_EQ(e->num_points, 10);  // t = 0 is not compared
  // The human 2 m/s faster: errors 2 t at t = 0.5 .. 5, mean 5.5, final 10.
  const Trajectory faster = Line(0.0, kLane2, 12.0, 0.0, 11, 0.5);
  Result<DisplacementErrors> f = ComputeDisplacementErrors(planned, faster);
  ASSERT_TRUE(f.ok());
  EXPECT_NEAR(f->ade_m, 5.5, 1e-9);
  EXPECT_NEAR(f->fde_m, 10.0, 1e-9);
  // Reference times between planned points are interpolated: t = 0.25, 0.35 s.
  Trajectory between{{{0.25, 2.5, kLane2, 0.0, 10.0}, {0.35, 3.5, kLane2 + 0.5, 0.0, 10.0}}};
  Result<DisplacementErrors> g = ComputeDisplacementErrors(planned, between);
  ASSERT_TRUE(g.ok());
  EXPECT_NEAR(g->ade_m, 0.25, 1e-9);
  EXPECT_NEAR(g->fde_m, 0.5, 1e-9);
  // Nothing to compare, or malformed input: errors.
  Trajectory later{{{6.0, 60.0, kLane2, 0.0, 10.0}}};
  EXPECT_EQ(ComputeDisplacementErrors(planned, later).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputeDisplacementErrors(Trajectory{}, beside).status().code(), StatusCode::kInvalidArgument);
}

TEST(MetricsAccumulatorTest, PercentagesOfAllInstances) {
  MetricsAccumulator acc;
  EXPECT_EQ(acc.Summary().n, 0);
  EXPECT_EQ(acc.Summary().collision_pct, 0.0);
  TrajectoryOutcome crash;
  crash.collision = true;
  TrajectoryOutcome off;
  off.off_road = true;
  TrajectoryOutcome clean;
  acc.AddSolved(crash, DisplacementErrors{2.0, 4.0, 10});
  acc.AddSolved(off, DisplacementErrors{1.0, 2.0, 10});
  for (int i = 0; i < 5; ++i) acc.AddSolved(clean, std::nullopt);
  MetricsAccumulator more;
  more.AddNoSolution();
  more.AddSolved(clean, DisplacementErrors{3.0, 6.0, 10});
  more.AddSolved(crash, std::nullopt);
  acc.Merge(more);
  const EvalSummary s = acc.Summary();
  EXPECT_EQ(s.n, 10);
  EXPECT_EQ(s.num_solved, 9);
  EXPECT_EQ(s.num_no_solution, 1);
  EXPECT_EQ(s.num_collisions, 2);
  EXPECT_EQ(s.num_off_road, 1);
  EXPECT_DOUBLE_EQ(s.collision_pct, 20.0);
  EXPECT_DOUBLE_EQ(s.offroad_pct, 10.0);
  EXPECT_DOUBLE_EQ(s.no_solution_pct, 10.0);
  EXPECT_DOUBLE_EQ(s.ade_m, 2.0);
  EXPECT_DOUBLE_EQ(s.fde_m, 4.0);
}

}  // namespace
}  // namespace curb
