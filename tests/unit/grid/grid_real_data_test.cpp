// Smoke test on the bundled real NGSIM US-101 windows: the grids of real demonstrations have
// the ego at the centre, lane markings and road edges, and plausible velocities.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/grid/grid_encoder.hpp"

namespace curb::grid {
namespace {

constexpr int kRows = 32;
constexpr int kCols = 128;
constexpr std::size_t kPlane = kRows * kCols;

std::string DataPath(const std::string& name) { return std::string(CURB_SOURCE_DIR) + "/data/ngsim/" + name; }

// Every lane divider of the road crosses column c at the row of its lateral offset there
// (within one row: 8-connected lines step between rows where they slope).
void CheckDividerPlacement(const float* markings, const FrenetAgentState& ego, const RoadModel& road,
                           const std::string& what, int& checked, int& exact) {
  for (const FrenetPolyline& line : road.markings_frenet()) {
    if (line.size() < 2) continue;
    for (int c = 0; c < kCols; ++c) {
      const double s = ego.s_m - 32.0 + (c + 0.5) * 0.5;
      if (s < line.front().s_m + 0.5 || s > line.back().s_m - 0.5) continue;
      const double y = 15.5 - (*InterpolateD(line, s) - ego.d_m) / 0.5;
      const int r = static_cast<int>(std::lround(y));
      if (r < 1 || r > kRows - 2) continue;
      ++checked;
      exact += markings[r * kCols + c] > 0.0f;
      const bool near = markings[(r - 1) * kCols + c] > 0.0f || markings[r * kCols + c] > 0.0f ||
                        markings[(r + 1) * kCols + c] > 0.0f;
      ASSERT_TRUE(near) << what << ": divider at row " << y << " col " << c << " not drawn";
    }
  }
}

void CheckSequence(const GridEncoder& encoder, const std::vector<float>& grids, const std::vector<FrenetAgentState>& ego,
                   const RoadModel& road, const std::string& what) {
  int slices_with_others = 0;
  int checked = 0, exact = 0;
  for (int k = 0; k < encoder.config().num_slices; ++k) {
    const float* g = grids.data() + k * encoder.floats_per_grid();
    CheckDividerPlacement(g + kLaneMarkings * kPlane, ego[k], road, what, checked, exact);
    double ego_c = 0.0, ego_r = 0.0;
    int ego_cells = 0, others_cells = 0, edge_cells = 0, divider_cells = 0;
    for (int r = 0; r < kRows; ++r) {
      for (int c = 0; c < kCols; ++c) {
        const std::size_t i = static_cast<std::size_t>(r) * kCols + c;
        if (g[kEgoOccupancy * kPlane + i] > 0.5f) {
          ++ego_cells;
          ego_c += c;
          ego_r += r;
          ASSERT_GT(g[kEgoVs * kPlane + i], -0.1f) << what;
          ASSERT_LT(g[kEgoVs * kPlane + i], 1.2f) << what;
        }
        if (g[kOthersOccupancy * kPlane + i] > 0.5f) {
          ++others_cells;
          ASSERT_GT(g[kOthersVs * kPlane + i], -0.1f) << what;
          ASSERT_LT(g[kOthersVs * kPlane + i], 1.2f) << what;
          ASSERT_LT(std::abs(g[kOthersVd * kPlane + i]), 1.5f) << what;
        }
        const float m = g[kLaneMarkings * kPlane + i];
        edge_cells += m == 1.0f;
        divider_cells += m == 0.5f;
      }
    }
    // A car of ~4.5 x 1.8 m covers ~32 cells; its centroid is the grid centre (63.5, 15.5).
    ASSERT_GT(ego_cells, 12) << what << " slice " << k;
    EXPECT_NEAR(ego_c / ego_cells, 63.5, 0.5) << what << " slice " << k;
    EXPECT_NEAR(ego_r / ego_cells, 15.5, 0.5) << what << " slice " << k;
    // US-101 lanes are ~3.7 m wide: a 16 m wide grid always shows lane markings.
    EXPECT_GE(divider_cells + edge_cells, kCols / 4) << what << " slice " << k;
    slices_with_others += others_cells > 0;
  }
  EXPECT_GT(slices_with_others, 0) << what;
  EXPECT_GT(checked, kCols) << what;
  EXPECT_GE(exact, 0.95 * checked) << what << ": dividers off their rounded row";
}

void CheckWindow(const std::string& file) {
  const std::string path = DataPath(file);
  ASSERT_TRUE(std::filesystem::exists(path)) << "bundled window missing: " << path;
  const auto recording = LoadRecording(path);
  ASSERT_TRUE(recording.ok()) << recording.status().ToString();
  const std::vector<Demonstration> demos = BuildDemonstrations(*recording, DemonstrationConfig{});
  ASSERT_FALSE(demos.empty()) << file;
  const GridEncoder encoder;
  std::vector<float> grids(encoder.floats_per_sequence());
  for (const std::size_t index : {std::size_t{0}, demos.size() / 2, demos.size() - 1}) {
    const Demonstration& demo = demos[index];
    const std::string what = file + " vehicle " + std::to_string(demo.ego_id) + " frame " + std::to_string(demo.frame);
    const Status st = encoder.EncodeDemonstration(demo, recording->road, grids.data());
    ASSERT_TRUE(st.ok()) << st.ToString();
    const auto ego = EgoAtSlices(demo.scene.ego, demo.expert, recording->road, encoder.config());
    ASSERT_TRUE(ego.ok()) << ego.status().ToString();
    CheckSequence(encoder, grids, *ego, recording->road, what);
  }
}

TEST(GridRealDataTest, NgsimCsvWindow) { CheckWindow("us101_crwin_02.csv"); }

TEST(GridRealDataTest, CommonRoadXmlWindow) { CheckWindow("USA_US101-2_1_T-1.xml"); }

}  // namespace
}  // namespace curb::grid
