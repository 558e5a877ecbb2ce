#include "curb/road/frenet_scene.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace curb {
namespace {

RoadModel StraightRoad() {
  RoadGeometry g;
  g.reference_line_m = {Vec2(0, 0), Vec2(300, 0)};
  g.left_edge_m = g.reference_line_m;
  g.right_edge_m = {Vec2(0, -7), Vec2(300, -7)};
  return *RoadModel::Create(g);
}

AgentState Car(double x, double y, double vx) {
  AgentState a;
  a.id = 7;
  a.center_m = Vec2(x, y);
  a.velocity_mps = Vec2(vx, 0.0);
  a.length_m = 4.5;
  a.width_m = 1.8;
  return a;
}

TEST(FrenetScene, ToFrenetOnStraightAndRotatedRoads) {
  const RoadModel road = StraightRoad();
  AgentState a = Car(50.0, -2.0, 20.0);
  a.velocity_mps = Vec2(20.0, 1.0);
  a.yaw_rad = 0.05;
  const FrenetAgentState f = ToFrenet(a, road);
  EXPECT_NEAR(f.s_m, 50.0, 1e-9);
  EXPECT_NEAR(f.d_m, -2.0, 1e-9);
  EXPECT_NEAR(f.vs_mps, 20.0, 1e-9);
  EXPECT_NEAR(f.vd_mps, 1.0, 1e-9);
  EXPECT_NEAR(f.heading_rad, 0.05, 1e-9);
  EXPECT_EQ(f.length_m, 4.5);

  RoadGeometry g;  // a road heading south (-y): +x is to the right of travel
  g.reference_line_m = {Vec2(0, 0), Vec2(0, -300)};
  const RoadModel south = *RoadModel::Create(g);
  AgentState b = Car(-3.0, -40.0, 0.0);
  b.velocity_mps = Vec2(0.0, -15.0);
  b.yaw_rad = -std::numbers::pi / 2;
  const FrenetAgentState fb = ToFrenet(b, south);
  EXPECT_NEAR(fb.s_m, 40.0, 1e-9);
  EXPECT_NEAR(fb.d_m, -3.0, 1e-9);
  EXPECT_NEAR(fb.vs_mps, 15.0, 1e-9);
  EXPECT_NEAR(fb.heading_rad, 0.0, 1e-9);
}

TEST(FrenetScene, AgentAtInterpolatesTheFuture) {
  AgentState a = Car(0.0, 0.0, 10.0);
  for (int k = 0; k <= 10; ++k) {
    // Accelerating and drifting left.
    a.future.points.push_back({0.1 * k, 10.0 * 0.1 * k + 0.5 * k * k * 0.01, 0.05 * k, 0.1, 10.0 + 0.1 * k});
  }
  const auto mid = AgentAt(a, 0.55, 0.5);
  ASSERT_TRUE(mid.has_value());
  const double x5 = 5.0 + 0.5 * 25 * 0.01;
  const double x6 = 6.0 + 0.5 * 36 * 0.01;
  EXPECT_NEAR(mid->center_m.x(), 0.5 * (x5 + x6), 1e-9);
  EXPECT_NEAR(mid->center_m.y(), 0.275, 1e-9);
  EXPECT_NEAR(mid->velocity_mps.norm(), 10.55, 1e-9);
  EXPECT_NEAR(mid->yaw_rad, 0.1, 1e-9);
  EXPECT_TRUE(mid->future.points.empty());
  // Beyond the future: constant velocity up to max_extrapolation_s, then gone.
  const auto after = AgentAt(a, 1.3, 0.5);
  ASSERT_TRUE(after.has_value());
  EXPECT_NEAR(after->center_m.x(), 10.5 + 0.3 * 11.0 * std::cos(0.1), 1e-9);
  EXPECT_FALSE(AgentAt(a, 1.6, 0.5).has_value());
  // Without a future: constant velocity from the current state.
  const auto cv = AgentAt(Car(5.0, 1.0, 8.0), 2.0, 0.0);
  ASSERT_TRUE(cv.has_value());
  EXPECT_NEAR(cv->center_m.x(), 21.0, 1e-12);
  EXPECT_NEAR(cv->center_m.y(), 1.0, 1e-12);
}

TEST(FrenetScene, AgentAtYawInterpolationAcrossPi) {
  AgentState a = Car(0, 0, -10);
  a.future.points.push_back({0.0, 0.0, 0.0, std::numbers::pi - 0.1, 10.0});
  a.future.points.push_back({1.0, -10.0, 0.0, -std::numbers::pi + 0.1, 10.0});
  const auto mid = AgentAt(a, 0.5, 0.5);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(std::abs(mid->yaw_rad), std::numbers::pi, 1e-9);
}

TEST(FrenetScene, OthersAtDropsTracksThatLeft) {
  const RoadModel road = StraightRoad();
  Scene scene;
  AgentState stays = Car(10, -1.75, 20);
  stays.id = 1;
  AgentState leaves = Car(100, -5.25, 20);
  leaves.id = 2;
  for (int k = 0; k <= 5; ++k) {
    leaves.future.points.push_back({0.1 * k, 100.0 + 2.0 * k, -5.25, 0.0, 20.0});
  }
  scene.objects = {stays, leaves};
  const auto at0 = OthersAt(scene, road, 0.2);
  ASSERT_EQ(at0.size(), 2u);
  EXPECT_NEAR(at0[0].s_m, 14.0, 1e-9);
  EXPECT_NEAR(at0[1].s_m, 104.0, 1e-9);
  EXPECT_NEAR(at0[1].d_m, -5.25, 1e-9);
  const auto at2 = OthersAt(scene, road, 2.0);
  ASSERT_EQ(at2.size(), 1u);
  EXPECT_EQ(at2[0].id, 1);
}

}  // namespace
}  // namespace curb
