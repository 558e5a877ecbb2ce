// Hand-built scenes for the planner tests: a straight three-lane road along +x.
#pragma once

#include <gtest/gtest.h>

#include <cmath>

#include "curb/core/scene.hpp"
#include "curb/road/road_model.hpp"

namespace curb::testing {

/// Lane width of the test road, m.
inline constexpr double kLaneWidth = 3.7;
/// Lane centres (d = y) of the test road: lane 1 (left) .. lane 3 (right).
inline constexpr double kLane1 = -1.85, kLane2 = -5.55, kLane3 = -9.25;
/// Road edges.
inline constexpr double kLeftEdge = 0.0, kRightEdge = -11.1;

/// A straight road along +x from x = -200 to 800 m: the left edge at y = 0, dashed markings
/// at -3.7 and -7.4, the right edge at -11.1; speed limit `speed_limit_mps`.
inline RoadGeometry StraightRoadGeometry(double speed_limit_mps = 20.0) {
  RoadGeometry g;
  g.reference_line_m = {Vec2(-200, 0), Vec2(800, 0)};
  g.left_edge_m = {Vec2(-200, kLeftEdge), Vec2(800, kLeftEdge)};
  g.right_edge_m = {Vec2(-200, kRightEdge), Vec2(800, kRightEdge)};
  g.markings = {{{Vec2(-200, -3.7), Vec2(800, -3.7)}, MarkingType::kDashed},
                {{Vec2(-200, -7.4), Vec2(800, -7.4)}, MarkingType::kDashed}};
  g.speed_limit_mps = speed_limit_mps;
  return g;
}

inline RoadModel StraightRoad(double speed_limit_mps = 20.0) {
  Result<RoadModel> road = RoadModel::Create(StraightRoadGeometry(speed_limit_mps));
  EXPECT_TRUE(road.ok()) << road.status().ToString();
  return std::move(road).value();
}

/// A car (4.5 m x 1.8 m) at (x, y) heading +x at `speed_mps`, with an empty future
/// (consumers extrapolate at constant velocity).
inline AgentState Car(std::int64_t id, double x_m, double y_m, double speed_mps, double length_m = 4.5,
                      double width_m = 1.8) {
  AgentState a;
  a.id = id;
  a.center_m = Vec2(x_m, y_m);
  a.yaw_rad = 0.0;
  a.velocity_mps = Vec2(speed_mps, 0.0);
  a.length_m = length_m;
  a.width_m = width_m;
  a.object_class = ObjectClass::kCar;
  return a;
}

/// A scene with the ego at (x, y) driving +x at `speed_mps`.
inline Scene EgoScene(double x_m, double y_m, double speed_mps, double speed_limit_mps = 20.0) {
  Scene scene;
  scene.stamp_s = 100.0;
  scene.ego = Car(1, x_m, y_m, speed_mps);
  scene.road = StraightRoadGeometry(speed_limit_mps);
  return scene;
}

/// A trajectory with points at t = i * dt_s, i = 0..n-1, at (x0 + vx t, y0 + vy t), heading
/// along the velocity.
inline Trajectory Line(double x0, double y0, double vx, double vy, int n, double dt_s = 0.1) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const double ti = i * dt_s;
    t.points.push_back({ti, x0 + vx * ti, y0 + vy * ti, std::atan2(vy, vx), std::hypot(vx, vy)});
  }
  return t;
}

}  // namespace curb::testing
