#include "curb/road/road_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace curb {
namespace {

// A straight 3-lane road along +x, lane width 3.5 m, reference line on the left edge.
RoadGeometry ThreeLanes() {
  RoadGeometry g;
  g.reference_line_m = {Vec2(0, 0), Vec2(200, 0)};
  g.left_edge_m = {Vec2(0, 0), Vec2(200, 0)};
  g.right_edge_m = {Vec2(0, -10.5), Vec2(200, -10.5)};
  g.markings.push_back({{Vec2(0, -3.5), Vec2(200, -3.5)}, MarkingType::kDashed});
  g.markings.push_back({{Vec2(0, -7.0), Vec2(200, -7.0)}, MarkingType::kDashed});
  g.speed_limit_mps = 29.0;
  return g;
}

TEST(RoadModel, EdgesAndMarkingsInFrenet) {
  auto road = RoadModel::Create(ThreeLanes());
  ASSERT_TRUE(road.ok()) << road.status().ToString();
  EXPECT_NEAR(road->LeftEdgeD(50.0), 0.0, 1e-6);
  EXPECT_NEAR(road->RightEdgeD(50.0), -10.5, 1e-6);
  EXPECT_NEAR(road->RightEdgeD(-30.0), -10.5, 1e-6);  // clamped
  ASSERT_EQ(road->markings_frenet().size(), 2u);
  const FrenetPolyline& m = road->markings_frenet()[0];
  EXPECT_NEAR(m.front().s_m, 0.0, 1e-6);
  EXPECT_NEAR(m.back().s_m, 200.0, 1e-6);
  EXPECT_EQ(m.size(), 201u);  // every 1 m
  EXPECT_NEAR(*InterpolateD(m, 123.4), -3.5, 1e-6);
  EXPECT_EQ(road->speed_limit_mps(), 29.0);
  // No lanes given: centres from boundaries.
  const auto centers = road->LaneCentersD(100.0);
  ASSERT_EQ(centers.size(), 3u);
  EXPECT_NEAR(centers[0], -1.75, 1e-6);
  EXPECT_NEAR(centers[2], -8.75, 1e-6);
  EXPECT_EQ(road->LaneIndexAt(100.0, -4.0), 1);
  EXPECT_EQ(road->LaneIndexAt(100.0, -20.0), 2);
  EXPECT_EQ(road->LaneIdAt(100.0, -4.0), 0);  // no lanes
}

TEST(RoadModel, LanesWithPartialCoverage) {
  RoadGeometry g = ThreeLanes();
  std::vector<Lane> lanes;
  for (int i = 0; i < 3; ++i) {
    Lane lane;
    lane.lane_id = i + 1;
    lane.left_bound_m = {Vec2(0, -3.5 * i), Vec2(200, -3.5 * i)};
    lane.right_bound_m = {Vec2(0, -3.5 * (i + 1)), Vec2(200, -3.5 * (i + 1))};
    lanes.push_back(lane);
  }
  Lane aux;  // an auxiliary lane from s = 120 to 200
  aux.lane_id = 6;
  aux.left_bound_m = {Vec2(120, -10.5), Vec2(200, -10.5)};
  aux.right_bound_m = {Vec2(120, -14.0), Vec2(200, -14.0)};
  lanes.push_back(aux);
  auto road = RoadModel::Create(g, lanes);
  ASSERT_TRUE(road.ok()) << road.status().ToString();
  EXPECT_EQ(road->LaneCentersD(50.0).size(), 3u);
  const auto c = road->LaneCentersD(150.0);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_NEAR(c[3], -12.25, 1e-6);
  EXPECT_EQ(road->LaneIdAt(150.0, -12.0), 6);
  EXPECT_EQ(road->LaneIdAt(50.0, -12.0), 3);   // nearest lane where the aux lane is absent
  EXPECT_EQ(road->LaneIdAt(150.0, -5.0), 2);
  EXPECT_EQ(road->LaneIdAt(-40.0, -1.0), 1);   // clamped to the road's start
  ASSERT_EQ(road->lanes_frenet().size(), 4u);
  EXPECT_NEAR(road->lanes_frenet()[3].s_begin_m, 120.0, 1e-6);
}

TEST(RoadModel, RejectsBadGeometry) {
  RoadGeometry g = ThreeLanes();
  g.markings[1].points_m[1].y() = std::nan("");
  auto bad = RoadModel::Create(g);
  ASSERT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("marking 1"), std::string::npos) << bad.status().message();
  RoadGeometry empty;
  EXPECT_EQ(RoadModel::Create(empty).status().code(), StatusCode::kInvalidArgument);
  Lane half;
  half.left_bound_m = {Vec2(0, 0), Vec2(1, 0)};
  EXPECT_EQ(RoadModel::Create(ThreeLanes(), {half}).status().code(), StatusCode::kInvalidArgument);
}

TEST(RoadModel, DefaultIsEmpty) {
  RoadModel road;
  EXPECT_TRUE(std::isinf(road.LeftEdgeD(0.0)));
  EXPECT_TRUE(road.LaneCentersD(0.0).empty());
  EXPECT_EQ(road.LaneIndexAt(0.0, 0.0), -1);
}

TEST(InterpolateD, ClampsAndInterpolates) {
  EXPECT_FALSE(InterpolateD({}, 1.0).has_value());
  const FrenetPolyline line = {{0.0, 1.0}, {10.0, 3.0}};
  EXPECT_NEAR(*InterpolateD(line, 5.0), 2.0, 1e-12);
  EXPECT_NEAR(*InterpolateD(line, -5.0), 1.0, 1e-12);
  EXPECT_NEAR(*InterpolateD(line, 50.0), 3.0, 1e-12);
}

TEST(ToFrenetPolyline, CurvedMarkingFollowsTheRoad) {
  Polyline ref;
  Polyline offset;
  for (int i = 0; i <= 50; ++i) {
    const double a = 0.01 * i;  // R = 300 m arc
    ref.emplace_back(300.0 * std::sin(a), 300.0 - 300.0 * std::cos(a));
    offset.emplace_back(303.5 * std::sin(a), 300.0 - 303.5 * std::cos(a));  // 3.5 m to the right
  }
  auto path = ReferencePath::Create(ref);
  ASSERT_TRUE(path.ok());
  const FrenetPolyline f = ToFrenetPolyline(*path, offset);
  ASSERT_GT(f.size(), 100u);
  // The smoothed reference moves towards the centre of curvature by about w^2 / (3 R)
  // (w = 5 m smoothing half-window): ~3 cm here.
  for (const FrenetPoint& p : f) EXPECT_NEAR(p.d_m, -3.5, 0.04) << p.s_m;
  const Polyline back = ToCartesianPolyline(*path, f);
  EXPECT_LT((back.front() - offset.front()).norm(), 0.01);
  EXPECT_LT((back.back() - offset.back()).norm(), 0.01);
}

}  // namespace
}  // namespace curb
