// RoadModelCache: a repeated road (bit for bit) is served from the cache, anything else is built
// by RoadModel::Create; errors are returned and not cached; least recently used roads go first.
#include "curb/dds/road_cache.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace curb::dds {
namespace {

RoadGeometry MakeRoad(double curvature) {
  RoadGeometry g;
  for (int k = 0; k < 60; ++k) g.reference_line_m.push_back(Vec2(2.0 * k, curvature * k * k));
  g.markings.push_back({{Vec2(0, 1.85), Vec2(120, 1.85)}, MarkingType::kDashed});
  g.left_edge_m = {Vec2(0, 5.55), Vec2(120, 5.55)};
  g.right_edge_m = {Vec2(0, -5.55), Vec2(120, -5.55)};
  g.speed_limit_mps = 29.0;
  return g;
}

// The road as curbd receives it: wire form and its domain conversion.
struct Received {
  msgs::wire::Scene wire;
  Scene scene;
};

Received Receive(const RoadGeometry& road) {
  Scene s;
  s.frame_id = "map";
  s.ego.length_m = 4.5;
  s.ego.width_m = 1.8;
  s.road = road;
  Received r;
  msgs::ToWire(s, &r.wire);
  EXPECT_TRUE(msgs::FromWire(r.wire, msgs::WireLimits{}, "scene", &r.scene).ok());
  return r;
}

TEST(RoadModelCache, RepeatedRoadIsServedFromTheCacheAndEqualsAFreshModel) {
  RoadModelCache cache(2);
  const Received a = Receive(MakeRoad(0.01));
  auto first = cache.Get(a.wire.road(), a.scene.road);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  auto again = cache.Get(a.wire.road(), a.scene.road);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(first->get(), again->get());
  EXPECT_EQ(cache.hits(), 1u);
  EXPECT_EQ(cache.misses(), 1u);
  auto fresh = RoadModel::Create(a.scene.road);
  ASSERT_TRUE(fresh.ok());
  for (double x : {3.0, 40.5, 97.0}) {
    const Vec2 p(x, 1.0);
    const auto got = (*again)->reference().ToFrenet(p);
    const auto want = fresh->reference().ToFrenet(p);
    EXPECT_DOUBLE_EQ(got.s_m, want.s_m);
    EXPECT_DOUBLE_EQ(got.d_m, want.d_m);
  }
}

TEST(RoadModelCache, AnyDifferenceIsAMissAndTheOldestRoadIsEvicted) {
  RoadModelCache cache(2);
  const Received a = Receive(MakeRoad(0.01));
  const Received b = Receive(MakeRoad(0.02));
  RoadGeometry c_road = MakeRoad(0.01);
  c_road.speed_limit_mps = 30.0;  // one field differs
  const Received c = Receive(c_road);
  RoadGeometry z_road = MakeRoad(0.01);
  z_road.reference_line_m[0] = Vec2(-0.0, 0.0);  // equal as numbers, different bits
  const Received z = Receive(z_road);
  ASSERT_TRUE(cache.Get(a.wire.road(), a.scene.road).ok());
  ASSERT_TRUE(cache.Get(b.wire.road(), b.scene.road).ok());
  ASSERT_TRUE(cache.Get(c.wire.road(), c.scene.road).ok());  // evicts a
  EXPECT_EQ(cache.misses(), 3u);
  auto c_model = cache.Get(c.wire.road(), c.scene.road);
  ASSERT_TRUE(c_model.ok());
  EXPECT_DOUBLE_EQ((*c_model)->geometry().speed_limit_mps, 30.0);
  EXPECT_EQ(cache.hits(), 1u);
  ASSERT_TRUE(cache.Get(a.wire.road(), a.scene.road).ok());  // a was evicted: built again
  EXPECT_EQ(cache.misses(), 4u);
  ASSERT_TRUE(cache.Get(z.wire.road(), z.scene.road).ok());
  EXPECT_EQ(cache.misses(), 5u);
}

TEST(RoadModelCache, ErrorsAreReturnedAndNotCached) {
  RoadModelCache cache;
  RoadGeometry bad = MakeRoad(0.0);
  bad.reference_line_m = {Vec2(1, 1), Vec2(1, 1)};  // degenerate: no direction
  const Received r = Receive(bad);
  auto first = cache.Get(r.wire.road(), r.scene.road);
  EXPECT_FALSE(first.ok());
  EXPECT_EQ(first.status().code(), StatusCode::kInvalidArgument) << first.status().ToString();
  auto second = cache.Get(r.wire.road(), r.scene.road);
  EXPECT_FALSE(second.ok());
  EXPECT_EQ(cache.misses(), 2u);
  EXPECT_EQ(cache.hits(), 0u);
}

}  // namespace
}  // namespace curb::dds
