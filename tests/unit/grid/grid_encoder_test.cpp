#include "curb/grid/grid_encoder.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

namespace curb::grid {
namespace {

constexpr int kRows = 32;
constexpr int kCols = 128;
constexpr std::size_t kPlane = kRows * kCols;

// Continuous pixel coordinates (cell centres at integers) of an offset from the grid centre.
double PixelX(double s_rel_m) { return s_rel_m / 0.5 + 63.5; }
double PixelY(double d_rel_m) { return 15.5 - d_rel_m / 0.5; }

FrenetAgentState Agent(std::int64_t id, double s, double d, double heading, double vs, double vd, double length,
                       double width) {
  FrenetAgentState a;
  a.id = id;
  a.s_m = s;
  a.d_m = d;
  a.heading_rad = heading;
  a.vs_mps = vs;
  a.vd_mps = vd;
  a.length_m = length;
  a.width_m = width;
  return a;
}

struct Blob {
  int count = 0;
  double cx = 0.0;
  double cy = 0.0;
};

Blob Occupied(const float* plane) {
  Blob b;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      if (plane[r * kCols + c] > 0.5f) {
        ++b.count;
        b.cx += c;
        b.cy += r;
      }
    }
  }
  if (b.count > 0) {
    b.cx /= b.count;
    b.cy /= b.count;
  }
  return b;
}

// A straight three-lane road along +x from x = -100 m (s = x + 100): road edges at
// y = +-5.55 m, dividers at y = +-1.85 m.
RoadModel ThreeLaneRoad() {
  RoadGeometry g;
  g.reference_line_m = {Vec2(-100, 0), Vec2(400, 0)};
  g.left_edge_m = {Vec2(-100, 5.55), Vec2(400, 5.55)};
  g.right_edge_m = {Vec2(-100, -5.55), Vec2(400, -5.55)};
  g.markings.push_back({{Vec2(-100, 1.85), Vec2(400, 1.85)}, MarkingType::kDashed});
  g.markings.push_back({{Vec2(-100, -1.85), Vec2(400, -1.85)}, MarkingType::kDashed});
  g.speed_limit_mps = 29.0;
  auto road = RoadModel::Create(g);
  EXPECT_TRUE(road.ok()) << road.status().ToString();
  return *road;
}

TEST(GridEncoderTest, SizesFollowTheSpec) {
  const GridEncoder encoder;
  EXPECT_EQ(encoder.floats_per_channel(), kPlane);
  EXPECT_EQ(encoder.floats_per_grid(), 7u * kPlane);
  EXPECT_EQ(encoder.floats_per_sequence(), 11u * 7u * kPlane);
}

// Random oriented boxes (seeded): the centroid of the occupied cells is within 0.5 px of the
// box centre, and the occupied area matches the box area.
TEST(GridEncoderTest, RandomBoxesHaveTheRightCentroidAndArea) {
  const GridEncoder encoder;
  const RoadModel empty_road;
  const FrenetAgentState ego = Agent(1, 500.0, 0.0, 0.0, 20.0, 0.0, 4.0, 1.8);
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<float> grid(encoder.floats_per_grid());
  struct SizeClass {
    double min_side_px;
    double max_side_px;
    bool rotated;
    double sum_rel_error = 0.0;
    double max_centroid_error_px = 0.0;
    int n = 0;
  };
  std::vector<SizeClass> classes = {{2, 4, false}, {2, 4, true}, {4, 8, false},
                                    {4, 8, true},  {8, 20, false}, {8, 20, true}};
  for (SizeClass& cls : classes) {
    for (int i = 0; i < 400; ++i) {
      const double length_px = cls.min_side_px + (cls.max_side_px - cls.min_side_px) * unit(rng);
      const double width_px = cls.min_side_px + (std::min(cls.max_side_px, 10.0) - cls.min_side_px) * unit(rng);
      const double heading = cls.rotated ? std::numbers::pi * (2.0 * unit(rng) - 1.0) : 0.0;
      const double half_diag_m = 0.25 * std::hypot(length_px, width_px);
      const double s_rel = (31.0 - half_diag_m) * (2.0 * unit(rng) - 1.0);
      const double d_rel = (7.5 - half_diag_m) * (2.0 * unit(rng) - 1.0);
      const double vs = 30.0 * unit(rng);
      const FrenetAgentState other =
          Agent(2, ego.s_m + s_rel, ego.d_m + d_rel, heading, vs, -1.0, 0.5 * length_px, 0.5 * width_px);
      ASSERT_TRUE(encoder.Encode(ego, {&other, 1}, empty_road, grid.data()).ok());
      const Blob blob = Occupied(grid.data() + kOthersOccupancy * kPlane);
      const double area_px = length_px * width_px;
      ASSERT_GT(blob.count, 0);
      // Within half a cell along each axis (an axis-aligned box's cells are whole columns and
      // rows, so its centroid can be off by up to 0.5 px per axis, never more).
      EXPECT_LE(std::abs(blob.cx - PixelX(s_rel)), 0.5)
          << "box " << length_px << " x " << width_px << " px at heading " << heading;
      EXPECT_LE(std::abs(blob.cy - PixelY(d_rel)), 0.5)
          << "box " << length_px << " x " << width_px << " px at heading " << heading;
      cls.max_centroid_error_px = std::max(
          {cls.max_centroid_error_px, std::abs(blob.cx - PixelX(s_rel)), std::abs(blob.cy - PixelY(d_rel))});
      // Per box: lattice-point counting misses at most about one cell per unit of perimeter.
      EXPECT_LE(std::abs(blob.count - area_px), (length_px + width_px) + 1.0)
          << "box " << length_px << " x " << width_px << " px at heading " << heading;
      cls.sum_rel_error += (blob.count - area_px) / area_px;
      ++cls.n;
      // Velocities are written exactly over the occupied cells.
      for (std::size_t j = 0; j < kPlane; ++j) {
        const bool occupied = grid[kOthersOccupancy * kPlane + j] > 0.5f;
        ASSERT_FLOAT_EQ(grid[kOthersVs * kPlane + j], occupied ? static_cast<float>(vs / 30.0) : 0.0f);
        ASSERT_FLOAT_EQ(grid[kOthersVd * kPlane + j], occupied ? static_cast<float>(-1.0 / 5.0) : 0.0f);
      }
    }
  }
  for (const SizeClass& cls : classes) {
    std::printf("%s boxes %.0f..%.0f px: mean area error %+.2f %%, max centroid error %.3f px per axis\n",
                cls.rotated ? "rotated     " : "axis-aligned", cls.min_side_px, cls.max_side_px,
                100.0 * cls.sum_rel_error / cls.n, cls.max_centroid_error_px);
    EXPECT_LT(std::abs(cls.sum_rel_error / cls.n), 0.05)
        << "mean area error of " << (cls.rotated ? "rotated" : "axis-aligned") << " boxes of " << cls.min_side_px
        << ".." << cls.max_side_px << " px";
  }
}

// Boxes whose sides lie on cell borders cover exactly their cells.
TEST(GridEncoderTest, CellAlignedBoxIsExact) {
  const GridEncoder encoder;
  const RoadModel empty_road;
  const FrenetAgentState ego = Agent(1, 100.0, 0.0, 0.0, 0.0, 0.0, 4.0, 2.0);
  // Ego: 4 m x 2 m centred on the corner of rows 15/16 and cols 63/64: cols 60..67, rows 14..17.
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.EncodeAction(ego, grid.data()).ok());
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const bool inside = r >= 14 && r <= 17 && c >= 60 && c <= 67;
      ASSERT_EQ(grid[r * kCols + c], inside ? 1.0f : 0.0f) << "row " << r << " col " << c;
    }
  }
}

// A hand-built scene: the other's cells, velocities and the lane markings are where the
// conventions put them, and the ego sits at the centre.
TEST(GridEncoderTest, HandBuiltSceneChannels) {
  const GridEncoder encoder;
  const RoadModel road = ThreeLaneRoad();
  // Ego in the middle lane at x = 100 m (s = 200 m), 20 m/s; another car 10 m ahead in the
  // left lane (d = +3.7 m), 25 m/s forward, drifting left at 1 m/s.
  const FrenetAgentState ego = Agent(1, 200.0, 0.0, 0.0, 20.0, 0.5, 4.4, 1.8);
  const FrenetAgentState other = Agent(2, 210.0, 3.7, 0.0, 25.0, 1.0, 4.4, 1.8);
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.Encode(ego, {&other, 1}, road, grid.data()).ok());

  // Other: centre pixel (83.5, 8.1); 8.8 x 3.6 px -> cols 80..87, rows 7..9.
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const std::size_t i = r * kCols + c;
      const bool other_here = r >= 7 && r <= 9 && c >= 80 && c <= 87;
      ASSERT_EQ(grid[kOthersOccupancy * kPlane + i], other_here ? 1.0f : 0.0f) << r << "," << c;
      ASSERT_FLOAT_EQ(grid[kOthersVs * kPlane + i], other_here ? 25.0f / 30.0f : 0.0f);
      ASSERT_FLOAT_EQ(grid[kOthersVd * kPlane + i], other_here ? 1.0f / 5.0f : 0.0f);
      // Ego: centre pixel (63.5, 15.5) -> cols in [59.1, 67.9) = 60..67, rows in [13.7, 17.3) = 14..17.
      const bool ego_here = r >= 14 && r <= 17 && c >= 60 && c <= 67;
      ASSERT_EQ(grid[kEgoOccupancy * kPlane + i], ego_here ? 1.0f : 0.0f) << r << "," << c;
      ASSERT_FLOAT_EQ(grid[kEgoVs * kPlane + i], ego_here ? 20.0f / 30.0f : 0.0f);
      ASSERT_FLOAT_EQ(grid[kEgoVd * kPlane + i], ego_here ? 0.5f / 5.0f : 0.0f);
    }
  }
  // Markings: d_rel = +5.55 (edge) -> y 4.4 -> row 4; +1.85 (divider) -> y 11.8 -> row 12;
  // -1.85 -> y 19.2 -> row 19; -5.55 (edge) -> y 26.6 -> row 27. Each along the whole window.
  const float* markings = grid.data() + kLaneMarkings * kPlane;
  for (int r = 0; r < kRows; ++r) {
    const float expected = (r == 4 || r == 27) ? 1.0f : (r == 12 || r == 19) ? 0.5f : 0.0f;
    for (int c = 0; c < kCols; ++c) ASSERT_EQ(markings[r * kCols + c], expected) << "row " << r << " col " << c;
  }
}

// The grid follows the ego laterally: with the ego 1 m to the left, markings move 2 rows down.
TEST(GridEncoderTest, MarkingsAreRelativeToTheEgo) {
  const GridEncoder encoder;
  const RoadModel road = ThreeLaneRoad();
  const FrenetAgentState ego = Agent(1, 200.0, 1.0, 0.0, 20.0, 0.0, 4.4, 1.8);
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.EncodeState(ego, {}, road, grid.data()).ok());
  const float* markings = grid.data() + kLaneMarkings * kPlane;
  for (int r = 0; r < kRows; ++r) {
    // d_rel = 4.55, 0.85, -2.85, -6.55 -> y = 6.4, 13.8, 21.2, 28.6 -> rows 6, 14, 21, 29.
    const float expected = (r == 6 || r == 29) ? 1.0f : (r == 14 || r == 21) ? 0.5f : 0.0f;
    EXPECT_EQ(markings[r * kCols + 64], expected) << "row " << r;
  }
}

// Only the part of a marking within the window is drawn: a divider that ends 10 m ahead of
// the ego covers the columns up to there.
TEST(GridEncoderTest, MarkingEndingInsideTheWindow) {
  RoadGeometry g;
  g.reference_line_m = {Vec2(0, 0), Vec2(300, 0)};
  g.markings.push_back({{Vec2(0, 1.85), Vec2(110, 1.85)}, MarkingType::kSolid});
  const auto road = RoadModel::Create(g);
  ASSERT_TRUE(road.ok()) << road.status().ToString();
  const GridEncoder encoder;
  const FrenetAgentState ego = Agent(1, 100.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8);
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.EncodeState(ego, {}, *road, grid.data()).ok());
  const float* row12 = grid.data() + kLaneMarkings * kPlane + 12 * kCols;
  // s_rel = +10 m is x = 83.5: cells up to col 83 (rounded end point 84 may be hit).
  for (int c = 0; c <= 83; ++c) EXPECT_EQ(row12[c], 0.5f) << "col " << c;
  for (int c = 85; c < kCols; ++c) EXPECT_EQ(row12[c], 0.0f) << "col " << c;
}

// More markings than the encoder's batch buffer holds (70 zig-zag lines, nothing to merge):
// the channel equals OpenCV's drawing of every line, segment by segment.
TEST(GridEncoderTest, ManyMarkingsMatchADirectDrawing) {
  RoadGeometry g;
  g.reference_line_m = {Vec2(0, 0), Vec2(300, 0)};
  constexpr int kLines = 70;
  for (int m = 0; m < kLines; ++m) {
    LaneMarking marking;
    marking.type = MarkingType::kDashed;
    const double base = -7.5 + 15.0 * m / (kLines - 1);
    for (int x = 0; x <= 300; ++x) marking.points_m.push_back(Vec2(x, base + ((x + m) % 2 == 0 ? 0.3 : -0.3)));
    g.markings.push_back(marking);
  }
  const auto road = RoadModel::Create(g);
  ASSERT_TRUE(road.ok()) << road.status().ToString();
  const GridEncoder encoder;
  const FrenetAgentState ego = Agent(1, 150.25, 0.1, 0.0, 20.0, 0.0, 4.4, 1.8);
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.EncodeState(ego, {}, *road, grid.data()).ok());

  cv::Mat expected(kRows, kCols, CV_32F, cv::Scalar(0));
  const auto fixed = [](double px) {
    const double v = px * 256.0;
    return static_cast<int>(v >= 0.0 ? v + 0.5 : v - 0.5);
  };
  for (const FrenetPolyline& line : road->markings_frenet()) {
    std::vector<cv::Point> pts;
    for (const FrenetPoint& p : line) pts.emplace_back(fixed(PixelX(p.s_m - ego.s_m)), fixed(PixelY(p.d_m - ego.d_m)));
    cv::polylines(expected, pts, false, cv::Scalar(0.5), 1, cv::LINE_8, 8);
  }
  const cv::Mat actual(kRows, kCols, CV_32F, grid.data() + kLaneMarkings * kPlane);
  int differ = 0, marked = 0;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      differ += actual.at<float>(r, c) != expected.at<float>(r, c);
      marked += actual.at<float>(r, c) > 0.0f;
    }
  }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(marked, kCols * kRows / 4);
}

TEST(GridEncoderTest, RotatedVehicleIsTransposed) {
  const GridEncoder encoder;
  const RoadModel empty_road;
  const FrenetAgentState ego = Agent(1, 100.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8);
  // Pointing left (heading +90 deg): 1.8 m along s (3.6 px), 4.4 m across (8.8 px).
  const FrenetAgentState other = Agent(2, 110.1, 0.0, std::numbers::pi / 2, 20.0, 0.0, 4.4, 1.8);
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.Encode(ego, {&other, 1}, empty_road, grid.data()).ok());
  int min_r = kRows, max_r = -1, min_c = kCols, max_c = -1;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      if (grid[r * kCols + c] > 0.5f) {
        min_r = std::min(min_r, r);
        max_r = std::max(max_r, r);
        min_c = std::min(min_c, c);
        max_c = std::max(max_c, c);
      }
    }
  }
  // Centre pixel (83.7, 15.5): cols in (81.9, 85.5) -> 82..85; rows in (11.1, 19.9) -> 12..19.
  EXPECT_EQ(min_c, 82);
  EXPECT_EQ(max_c, 85);
  EXPECT_EQ(min_r, 12);
  EXPECT_EQ(max_r, 19);
}

TEST(GridEncoderTest, AgentsOutsideTheWindowAreClippedWithoutError) {
  const GridEncoder encoder;
  const RoadModel road = ThreeLaneRoad();
  const FrenetAgentState ego = Agent(1, 200.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8);
  const std::vector<FrenetAgentState> others = {
      Agent(2, 200.0 + 100.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8),    // far ahead
      Agent(3, 200.0 - 40.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8),     // behind
      Agent(4, 200.0, 50.0, 0.3, 20.0, 0.0, 4.4, 1.8),           // far to the left
      Agent(5, 1e12, -1e12, 1.0, 20.0, 0.0, 4.4, 1.8),           // absurdly far
      Agent(6, 200.0, 0.0, 0.0, 20.0, 0.0, 1e9, 1.8),            // absurdly long, covers the lane
      Agent(7, 200.0 + 31.0, 3.7, 0.0, 20.0, 0.0, 4.4, 1.8),     // straddles the front border
  };
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.Encode(ego, others, road, grid.data()).ok());
  const float* occ = grid.data() + kOthersOccupancy * kPlane;
  // Agent 6: rows 14..17 across every column.
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const bool long_one = r >= 14 && r <= 17;
      // Agent 7: centre x = 125.5, half-length 4.4 px -> cols 122..127 (clipped), rows 6.3..9.9 -> 7..9.
      const bool straddling = r >= 7 && r <= 9 && c >= 122;
      ASSERT_EQ(occ[r * kCols + c], (long_one || straddling) ? 1.0f : 0.0f) << r << "," << c;
    }
  }
}

TEST(GridEncoderTest, LaterOthersWinWhereFootprintsOverlap) {
  const GridEncoder encoder;
  const RoadModel empty_road;
  const FrenetAgentState ego = Agent(1, 100.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8);
  const std::vector<FrenetAgentState> others = {Agent(2, 110.0, 0.0, 0.0, 15.0, 0.0, 4.4, 1.8),
                                                Agent(3, 111.0, 0.0, 0.0, 27.0, 0.0, 4.4, 1.8)};
  std::vector<float> grid(encoder.floats_per_grid());
  ASSERT_TRUE(encoder.Encode(ego, others, empty_road, grid.data()).ok());
  const std::size_t overlap = 15 * kCols + 84;  // inside both boxes
  const std::size_t only_first = 15 * kCols + 80;
  EXPECT_FLOAT_EQ(grid[kOthersVs * kPlane + overlap], 27.0f / 30.0f);
  EXPECT_FLOAT_EQ(grid[kOthersVs * kPlane + only_first], 15.0f / 30.0f);
}

TEST(GridEncoderTest, NonFiniteOrEmptyFootprintsAreRejected) {
  const GridEncoder encoder;
  const RoadModel empty_road;
  const FrenetAgentState ego = Agent(1, 100.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8);
  std::vector<float> grid(encoder.floats_per_grid());
  std::vector<FrenetAgentState> others = {Agent(2, 110.0, 0.0, 0.0, 15.0, 0.0, 4.4, 1.8),
                                          Agent(42, 120.0, 0.0, 0.0, 15.0, 0.0, 4.4, 1.8)};
  others[1].vs_mps = std::numeric_limits<double>::quiet_NaN();
  Status st = encoder.Encode(ego, others, empty_road, grid.data());
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("others[1] (id 42)"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("vs_mps"), std::string::npos) << st.message();

  others[1].vs_mps = 15.0;
  others[0].width_m = 0.0;
  st = encoder.Encode(ego, others, empty_road, grid.data());
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("others[0] (id 2)"), std::string::npos) << st.message();

  FrenetAgentState bad_ego = ego;
  bad_ego.d_m = std::numeric_limits<double>::infinity();
  st = encoder.EncodeAction(bad_ego, grid.data());
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("ego (id 1): d_m"), std::string::npos) << st.message();
}

TEST(GridEncoderTest, EncodeOverwritesEverything) {
  const GridEncoder encoder;
  const RoadModel empty_road;
  const FrenetAgentState ego = Agent(1, 100.0, 0.0, 0.0, 20.0, 0.0, 4.4, 1.8);
  std::vector<float> grid(encoder.floats_per_grid(), 7.0f);
  ASSERT_TRUE(encoder.Encode(ego, {}, empty_road, grid.data()).ok());
  double sum = 0.0;
  for (float v : grid) sum += v;
  // Only the ego: 8 x 4 cells of occupancy 1 and vs 20/30.
  EXPECT_NEAR(sum, 32.0 * (1.0 + 20.0 / 30.0), 1e-3);
}

TEST(GridEncoderTest, ConfigValidationAndLoading) {
  GridConfig config;
  EXPECT_TRUE(config.Validate().ok());
  config.spec.rows = 31;
  EXPECT_EQ(GridEncoder::Create(config).status().code(), StatusCode::kInvalidArgument);
  config = GridConfig{};
  config.vs_scale_mps = 0.0;
  EXPECT_NE(config.Validate().message().find("vs_scale_mps"), std::string::npos);

  const std::string path = std::string(CURB_BINARY_DIR) + "/grid_config_test.yaml";
  {
    std::ofstream f(path);
    f << "vs_scale_mps: 40.0\ndivider_value: 0.25\n";
  }
  const auto loaded = LoadGridConfig(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  EXPECT_DOUBLE_EQ(loaded->vs_scale_mps, 40.0);
  EXPECT_DOUBLE_EQ(loaded->divider_value, 0.25);
  EXPECT_EQ(loaded->spec.cols, 128);
  {
    std::ofstream f(path);
    f << "vs_scale: 40.0\n";
  }
  const auto unknown = LoadGridConfig(path);
  EXPECT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("vs_scale"), std::string::npos) << unknown.status().ToString();
  {
    std::ofstream f(path);
    f << "rows: 33\n";
  }
  EXPECT_NE(LoadGridConfig(path).status().message().find("rows"), std::string::npos);
  std::remove(path.c_str());
}

// A hand-built scene with logged futures: slice k of a candidate sequence places the other
// relative to the ego's position at t_k.
TEST(GridEncoderTest, CandidateSequenceFollowsTheEgo) {
  const RoadModel road = ThreeLaneRoad();
  Scene scene;
  scene.ego.id = 1;
  scene.ego.center_m = Vec2(100, 0);
  scene.ego.velocity_mps = Vec2(20, 0);
  scene.ego.length_m = 4.4;
  scene.ego.width_m = 1.8;
  AgentState other;
  other.id = 2;
  other.center_m = Vec2(110, 3.7);
  other.velocity_mps = Vec2(25, 0);
  other.length_m = 4.4;
  other.width_m = 1.8;
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.1 * i;
    other.future.points.push_back({t, 110 + 25 * t, 3.7, 0.0, 25.0});
  }
  scene.objects.push_back(other);

  Trajectory plan;
  for (int i = 0; i <= 10; ++i) {
    const double t = 0.5 * i;
    plan.points.push_back({t, 100 + 20 * t, 0.0, 0.0, 20.0});
  }
  const GridEncoder encoder;
  const auto ego_states = EgoAtSlices(scene.ego, plan, road, encoder.config());
  ASSERT_TRUE(ego_states.ok()) << ego_states.status().ToString();
  std::vector<float> grids(encoder.floats_per_sequence());
  ASSERT_TRUE(encoder.EncodeCandidate(scene, road, *ego_states, grids.data()).ok());
  for (int k = 0; k < 11; ++k) {
    const float* g = grids.data() + k * encoder.floats_per_grid();
    const Blob other_blob = Occupied(g + kOthersOccupancy * kPlane);
    const Blob ego_blob = Occupied(g + kEgoOccupancy * kPlane);
    const double gap_m = 10.0 + 5.0 * 0.5 * k;  // 5 m/s faster
    EXPECT_NEAR(ego_blob.cx, 63.5, 0.5) << "slice " << k;
    EXPECT_NEAR(ego_blob.cy, 15.5, 0.5) << "slice " << k;
    if (gap_m + 2.2 < 32.0) {  // wholly inside the window
      ASSERT_GT(other_blob.count, 0) << "slice " << k;
      EXPECT_NEAR(other_blob.cx, PixelX(gap_m), 0.5) << "slice " << k;
      EXPECT_NEAR(other_blob.cy, PixelY(3.7), 0.5) << "slice " << k;
    } else if (gap_m - 2.2 > 32.0) {  // wholly beyond the front border
      EXPECT_EQ(other_blob.count, 0) << "slice " << k;
    }
  }

  Trajectory short_plan = plan;
  short_plan.points.resize(5);  // ends at 2 s
  const auto too_short = EgoAtSlices(scene.ego, short_plan, road, encoder.config());
  EXPECT_EQ(too_short.status().code(), StatusCode::kOutOfRange);
  EXPECT_NE(too_short.status().message().find("slice 5"), std::string::npos) << too_short.status().message();

  EXPECT_EQ(encoder.EncodeSequence({ego_states->data(), 3}, OthersAtSlices(scene, road, encoder.config()), road,
                                   grids.data())
                .code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace curb::grid
