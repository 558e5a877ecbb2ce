#include "curb/core/geometry.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace curb {
namespace {

TEST(GeometryTest, CornersOfRotatedBox) {
  const OrientedBox box{Vec2(1.0, 2.0), std::numbers::pi / 2, 4.0, 2.0};
  const auto c = box.Corners();
  EXPECT_NEAR(c[0].x(), 0.0, 1e-12);  // front-left: forward is +y, left is -x
  EXPECT_NEAR(c[0].y(), 4.0, 1e-12);
  EXPECT_NEAR(c[2].x(), 2.0, 1e-12);
  EXPECT_NEAR(c[2].y(), 0.0, 1e-12);
}

TEST(GeometryTest, OverlapSeparatingAxis) {
  const OrientedBox a{Vec2(0, 0), 0.0, 4.0, 2.0};
  EXPECT_TRUE(BoxesOverlap(a, {Vec2(3.9, 0), 0.0, 4.0, 2.0}));
  EXPECT_FALSE(BoxesOverlap(a, {Vec2(4.1, 0), 0.0, 4.0, 2.0}));
  EXPECT_FALSE(BoxesOverlap(a, {Vec2(0, 2.05), 0.0, 4.0, 2.0}));
  // Rotated by 45 degrees: the corner reaches 2 + sqrt(2)*... only the real geometry decides.
  EXPECT_TRUE(BoxesOverlap(a, {Vec2(3.3, 0), std::numbers::pi / 4, 2.0, 2.0}));
  EXPECT_FALSE(BoxesOverlap(a, {Vec2(3.5, 0), std::numbers::pi / 4, 2.0, 2.0}));
}

TEST(GeometryTest, WrapAngle) {
  EXPECT_NEAR(WrapAngle(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(WrapAngle(-std::numbers::pi / 2 - 2 * std::numbers::pi), -std::numbers::pi / 2, 1e-12);
}

}  // namespace
}  // namespace curb
