// The Nav2 grid (curb/msgs/occupancy_grid.hpp): axis-aligned, origin on the resolution, -1
// outside the mask's footprint, nearest mask cell inside, read back as Nav2's static layer reads
// a map (info.origin.position and row-major data from the origin, nothing else).
#include <gtest/gtest.h>

#include <cmath>

#include "curb/msgs/occupancy_grid.hpp"

namespace curb::msgs {
namespace {

DrivableMask Mask(double yaw) {
  DrivableMask m;
  m.stamp_s = 100.0;
  m.frame_id = "map";
  m.spec = GridSpec{4, 8, 0.5};  // 2 m across, 4 m along
  MaskSlice s;
  s.t_s = 0.5;
  s.origin = {10.3, -2.1, yaw};
  // Free everywhere except the front-left quarter (cols 4..7 of rows 0..1), occupied.
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 8; ++c) s.free_probability.push_back(r < 2 && c >= 4 ? 0 : 255);
  }
  m.slices = {s, s};
  return m;
}

// What Nav2's static layer does with a map: cell (i, j) of the point (x, y).
int ValueAt(const wire::OccupancyGrid& g, double x, double y) {
  const double r = g.info().resolution();
  const long i = static_cast<long>(std::floor((x - g.info().origin().position().x()) / r));
  const long j = static_cast<long>(std::floor((y - g.info().origin().position().y()) / r));
  if (i < 0 || j < 0 || i >= static_cast<long>(g.info().width()) || j >= static_cast<long>(g.info().height())) {
    return -2;  // outside the map
  }
  return g.data()[static_cast<size_t>(j * static_cast<long>(g.info().width()) + i)];
}

TEST(OccupancyGrid, AnAlignedSliceIsItsMaskOnTheResolutionGrid) {
  wire::OccupancyGrid g;
  ASSERT_TRUE(ToOccupancyGrid(Mask(0.0), 1, 0.5, &g).ok());
  EXPECT_EQ(g.header().frame_id(), "map");
  EXPECT_EQ(g.header().stamp().sec(), 100);
  EXPECT_EQ(g.header().stamp().nanosec(), 500000000u);
  EXPECT_DOUBLE_EQ(g.info().origin().orientation().w(), 1.0);
  EXPECT_DOUBLE_EQ(g.info().origin().orientation().z(), 0.0);
  // Footprint x 8.3..12.3, y -3.1..-1.1: origin floored onto 0.5 m, one cell more each way.
  EXPECT_DOUBLE_EQ(g.info().origin().position().x(), 8.0);
  EXPECT_DOUBLE_EQ(g.info().origin().position().y(), -3.5);
  EXPECT_EQ(g.info().width(), 9u);
  EXPECT_EQ(g.info().height(), 5u);
  // Ahead-left of the centre: occupied; behind-right: free; beyond the footprint: unknown.
  EXPECT_EQ(ValueAt(g, 11.5, -1.4), 100);
  EXPECT_EQ(ValueAt(g, 9.0, -2.8), 0);
  EXPECT_EQ(ValueAt(g, 8.1, -3.4), -1);
  for (int8_t v : g.data()) EXPECT_TRUE(v == -1 || v == 0 || v == 100) << int(v);
}

TEST(OccupancyGrid, ARotatedSliceIsResampledIntoTheSceneFrame) {
  // Yaw 90 degrees: "ahead" is +y, "left" is -x.
  wire::OccupancyGrid g;
  ASSERT_TRUE(ToOccupancyGrid(Mask(M_PI / 2), 0, 0.25, &g).ok());
  EXPECT_DOUBLE_EQ(g.info().origin().orientation().w(), 1.0);
  EXPECT_NEAR(std::fmod(g.info().origin().position().x(), 0.25), 0.0, 1e-9);
  EXPECT_NEAR(std::fmod(g.info().origin().position().y(), 0.25), 0.0, 1e-9);
  EXPECT_FLOAT_EQ(g.info().resolution(), 0.25f);
  // 1.5 m ahead (+y) and 0.6 m left (-x) of the centre: the occupied quarter.
  EXPECT_EQ(ValueAt(g, 10.3 - 0.6, -2.1 + 1.5), 100);
  // 1.5 m behind and 0.6 m right: free.
  EXPECT_EQ(ValueAt(g, 10.3 + 0.6, -2.1 - 1.5), 0);
  // 1.15 m to the right, beyond the 1 m half-width but inside the grid: unknown.
  EXPECT_EQ(ValueAt(g, 10.3 + 1.15, -2.1), -1);
}

TEST(OccupancyGrid, BadArgumentsAreErrors) {
  wire::OccupancyGrid g;
  EXPECT_EQ(ToOccupancyGrid(Mask(0.0), 2, 0.5, &g).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ToOccupancyGrid(Mask(0.0), 0, 0.0, &g).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ToOccupancyGrid(Mask(0.0), 0, 0.01, &g, 100).code(), StatusCode::kResourceExhausted);
  DrivableMask bad = Mask(0.0);
  bad.slices[0].free_probability.pop_back();
  EXPECT_EQ(ToOccupancyGrid(bad, 0, 0.5, &g).code(), StatusCode::kInvalidArgument);
  bad = Mask(std::nan(""));
  EXPECT_EQ(ToOccupancyGrid(bad, 0, 0.5, &g).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace curb::msgs
