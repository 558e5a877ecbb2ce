#include "curb/data/stats.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "test_data.hpp"

namespace curb {
namespace {

using test::DataDir;
using test::TempDir;
using test::Windows;

TEST(Stats, SummarizeComputesPercentiles) {
  std::vector<double> v;
  for (int i = 100; i >= 0; --i) v.push_back(i);
  const Distribution d = Summarize(v);
  EXPECT_EQ(d.count, 101u);
  EXPECT_EQ(d.min, 0.0);
  EXPECT_EQ(d.max, 100.0);
  EXPECT_NEAR(d.p5, 5.0, 1e-12);
  EXPECT_NEAR(d.p50, 50.0, 1e-12);
  EXPECT_NEAR(d.p95, 95.0, 1e-12);
  EXPECT_NEAR(d.mean, 50.0, 1e-12);
  EXPECT_EQ(Summarize({}).count, 0u);
}

TEST(Stats, GapsOnAHandMadeRecording) {
  // Three cars in lane 1 (15 ft long, fronts at 100, 150, 230 ft) and one alone in lane 2.
  const TempDir dir;
  std::ostringstream text;
  const double fronts[] = {100.0, 150.0, 230.0};
  for (int f = 1; f <= 3; ++f) {
    for (int i = 0; i < 3; ++i) {
      text << i + 1 << "," << f << ",3," << f * 100 << ",5.0," << fronts[i] + 4.0 * f
           << ",0,0,15.0,6.0,2,40.0,0.0,1,0,0,0,0\n";
    }
    text << "9," << f << ",3," << f * 100 << ",17.0," << 120.0 + 4.0 * f << ",0,0,15.0,6.0,2,40.0,0.0,2,0,0,0,0\n";
  }
  auto rec = LoadRecording(dir.Write("gaps.txt", text.str()));
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  const WindowStats w = ComputeWindowStats(*rec);
  EXPECT_EQ(w.vehicles, 4u);
  EXPECT_EQ(w.frames, 3);
  EXPECT_EQ(w.samples, 12u);
  EXPECT_NEAR(w.vehicles_per_frame, 4.0, 1e-12);
  EXPECT_EQ(w.demonstrations, 0u);  // 0.3 s of data: no 5 s future
  EXPECT_NEAR(w.speed_mps.p50, 40.0 * 0.3048, 1e-9);
  ASSERT_EQ(w.gap_m.count, 6u);  // two gaps per frame in lane 1
  // Bumper to bumper: front-to-front minus one length.
  EXPECT_NEAR(w.gap_m.min, (50.0 - 15.0) * 0.3048, 1e-6);
  EXPECT_NEAR(w.gap_m.max, (80.0 - 15.0) * 0.3048, 1e-6);
  EXPECT_NEAR(w.gap_m.mean, (65.0 - 15.0) * 0.3048, 1e-6);
}

TEST(Stats, TableOfTheBundledWindows) {
  std::vector<Recording> recordings;
  for (const WindowInfo& w : Windows()) {
    auto rec = LoadRecording(DataDir() + w.file);
    ASSERT_TRUE(rec.ok());
    recordings.push_back(std::move(*rec));
  }
  const StatsTable table = ComputeStatsTable(recordings);
  ASSERT_EQ(table.windows.size(), 22u);
  std::size_t samples = 0;
  for (std::size_t i = 0; i < table.windows.size(); ++i) {
    const WindowStats& w = table.windows[i];
    EXPECT_EQ(w.samples, static_cast<std::size_t>(Windows()[i].rows));
    EXPECT_EQ(w.vehicles, static_cast<std::size_t>(Windows()[i].vehicles));
    EXPECT_NEAR(w.vehicles_per_frame, Windows()[i].veh_per_frame_mean, 0.06);
    EXPECT_GT(w.gap_m.p50, 2.0);
    EXPECT_LT(w.gap_m.p50, 60.0);
    EXPECT_LE(w.speed_mps.max, 95.3 * 0.3048 + 1e-9);  // README: max v_Vel 95.3 ft/s
    samples += w.samples;
  }
  EXPECT_EQ(table.total.samples, 50263u);
  EXPECT_EQ(samples, 50263u);
  EXPECT_EQ(table.total.vehicles, 792u);
  EXPECT_EQ(table.total.frames, 1960);
  EXPECT_EQ(table.total.speed_mps.count, 50263u);
  EXPECT_GE(table.total.speed_mps.min, 0.0);
  const std::string text = FormatStatsTable(table);
  EXPECT_NE(text.find("us101_crwin_02"), std::string::npos);
  EXPECT_NE(text.find("total"), std::string::npos);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 2 + 22 + 1);
}

}  // namespace
}  // namespace curb
