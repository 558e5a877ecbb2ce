#include "curb/road/frenet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace curb {
namespace {

Polyline Arc(double radius_m, double angle_rad, int n) {
  Polyline pts;
  for (int i = 0; i <= n; ++i) {
    const double a = angle_rad * i / n - std::numbers::pi / 2;
    pts.emplace_back(radius_m * std::cos(a), radius_m + radius_m * std::sin(a));
  }
  return pts;
}

// Round trips on a grid of (s, d) including 20 m beyond both ends: Cartesian -> Frenet ->
// Cartesian (always) and, with `check_frenet`, also Frenet -> Cartesian -> Frenet (only
// meaningful where the foot point is unique). Returns the max error, m.
double MaxRoundTripError(const ReferencePath& path, double max_d, bool check_frenet = true) {
  double worst = 0.0;
  for (double s = -20.0; s <= path.length_m() + 20.0; s += 0.37) {
    for (double d = -max_d; d <= max_d; d += 0.91) {
      const Vec2 p = path.ToCartesian({s, d});
      const FrenetPoint f = path.ToFrenet(p);
      worst = std::max(worst, (path.ToCartesian(f) - p).norm());
      if (check_frenet) worst = std::max(worst, std::hypot(f.s_m - s, f.d_m - d));
    }
  }
  return worst;
}

TEST(ReferencePath, StraightLineIsExact) {
  auto path = ReferencePath::Create({Vec2(0, 0), Vec2(100, 0)});
  ASSERT_TRUE(path.ok()) << path.status().ToString();
  EXPECT_NEAR(path->length_m(), 100.0, 1e-9);
  const FrenetPoint f = path->ToFrenet(Vec2(30.0, 2.5));
  EXPECT_NEAR(f.s_m, 30.0, 1e-9);
  EXPECT_NEAR(f.d_m, 2.5, 1e-9);  // left positive
  const FrenetPoint r = path->ToFrenet(Vec2(40.0, -3.0));
  EXPECT_NEAR(r.d_m, -3.0, 1e-9);
  // Beyond the ends along the end tangents.
  EXPECT_NEAR(path->ToFrenet(Vec2(-12.0, 1.0)).s_m, -12.0, 1e-9);
  EXPECT_NEAR(path->ToFrenet(Vec2(117.0, -1.0)).s_m, 117.0, 1e-9);
  EXPECT_NEAR(path->HeadingAt(50.0), 0.0, 1e-12);
  EXPECT_NEAR(path->CurvatureAt(50.0), 0.0, 1e-12);
  EXPECT_LT(MaxRoundTripError(*path, 30.0), 1e-6);
}

TEST(ReferencePath, CircularArcRoundTripAndCurvature) {
  const double radius = 150.0;
  auto path = ReferencePath::Create(Arc(radius, std::numbers::pi / 2, 60));
  ASSERT_TRUE(path.ok());
  EXPECT_NEAR(path->length_m(), radius * std::numbers::pi / 2, 0.5);
  // Left turn: positive curvature close to 1/R away from the ends.
  for (double s = 20.0; s < path->length_m() - 20.0; s += 5.0) {
    EXPECT_NEAR(path->CurvatureAt(s), 1.0 / radius, 0.05 / radius) << "s=" << s;
  }
  EXPECT_NEAR(path->HeadingAt(0.0), 0.0, 0.02);
  EXPECT_NEAR(path->HeadingAt(path->length_m()), std::numbers::pi / 2, 0.02);
  EXPECT_EQ(path->CurvatureAt(-5.0), 0.0);
  EXPECT_LT(MaxRoundTripError(*path, 30.0), 0.01);
  // The centre of the circle is at d = +R: points at up to R/2 on the inside still map back
  // (beyond the ends their nearest foot may lie on the arc instead of the extension).
  EXPECT_LT(MaxRoundTripError(*path, radius / 2, /*check_frenet=*/false), 0.01);
}

TEST(ReferencePath, SCurveNoisyPolylineRoundTrip) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  Polyline pts;
  for (double x = 0.0; x <= 400.0; x += 3.7) {
    pts.emplace_back(x + noise(rng), 20.0 * std::sin(x / 80.0) + noise(rng));
  }
  auto path = ReferencePath::Create(pts);
  ASSERT_TRUE(path.ok());
  EXPECT_LT(MaxRoundTripError(*path, 30.0), 0.01);
  // Smoothing keeps the path close to the input.
  for (const Vec2& p : pts) EXPECT_LT(std::abs(path->ToFrenet(p).d_m), 0.25);
}

TEST(ReferencePath, IrregularSpacingAndKinks) {
  // Point spacing from 4 cm to 20 m with heading kinks, like CommonRoad lanelet bounds.
  Polyline pts = {Vec2(0, 0), Vec2(0.04, -0.03), Vec2(20, -15), Vec2(20.3, -15.3), Vec2(45, -32),
                  Vec2(45.1, -32.05), Vec2(80, -60), Vec2(100, -74)};
  auto path = ReferencePath::Create(pts);
  ASSERT_TRUE(path.ok());
  EXPECT_LT(MaxRoundTripError(*path, 30.0), 0.01);
  // Hints give the same answer.
  const Vec2 p(50, -30);
  const FrenetPoint a = path->ToFrenet(p);
  const FrenetPoint b = path->ToFrenet(p, a.s_m + 10.0);
  EXPECT_NEAR(a.s_m, b.s_m, 1e-9);
  EXPECT_NEAR(a.d_m, b.d_m, 1e-9);
}

TEST(ReferencePath, TangentFollowsPolylineDirection) {
  auto path = ReferencePath::Create({Vec2(0, 0), Vec2(0, -50)});
  ASSERT_TRUE(path.ok());
  EXPECT_NEAR(path->HeadingAt(10.0), -std::numbers::pi / 2, 1e-9);
  // Travelling towards -y, +x is on the left.
  EXPECT_NEAR(path->ToFrenet(Vec2(2.0, -10.0)).d_m, 2.0, 1e-9);
}

TEST(ReferencePath, RejectsBadInput) {
  auto one = ReferencePath::Create({Vec2(1, 1)});
  EXPECT_EQ(one.status().code(), StatusCode::kInvalidArgument);
  auto dup = ReferencePath::Create({Vec2(1, 1), Vec2(1, 1.0000001)});
  EXPECT_EQ(dup.status().code(), StatusCode::kInvalidArgument);
  auto nan = ReferencePath::Create({Vec2(0, 0), Vec2(std::nan(""), 1), Vec2(2, 2)});
  ASSERT_EQ(nan.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(nan.status().message().find("point 1"), std::string::npos) << nan.status().message();
  auto inf = ReferencePath::Create({Vec2(0, 0), Vec2(1, INFINITY)});
  EXPECT_EQ(inf.status().code(), StatusCode::kInvalidArgument);
  ReferencePathOptions bad;
  bad.knot_spacing_m = 0.0;
  EXPECT_EQ(ReferencePath::Create({Vec2(0, 0), Vec2(1, 0)}, bad).status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace curb
