#include "curb/data/demonstrations.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "test_data.hpp"

namespace curb {
namespace {

using test::DataDir;
using test::ReadFile;
using test::Windows;

// Rows per Vehicle_ID counted straight from the CSV text (independent of the loader).
std::map<long, int> RowsPerVehicle(const std::string& csv_path) {
  std::istringstream in(ReadFile(csv_path));
  std::string line;
  std::getline(in, line);  // header
  std::map<long, int> rows;
  while (std::getline(in, line)) {
    if (!line.empty()) ++rows[std::stol(line.substr(0, line.find(',')))];
  }
  return rows;
}

TEST(Demonstrations, CountsMatchTrackLengthsInBothFormats) {
  std::size_t total = 0;
  for (const WindowInfo& w : Windows()) {
    SCOPED_TRACE(w.file);
    std::size_t expected = 0;
    for (const auto& [id, n] : RowsPerVehicle(DataDir() + w.file)) expected += n > 50 ? n - 50 : 0;  // 5 s = 50 frames
    auto csv = LoadRecording(DataDir() + w.file);
    auto xml = LoadRecording(DataDir() + w.source_xml);
    ASSERT_TRUE(csv.ok() && xml.ok());
    const DemonstrationConfig config;
    EXPECT_EQ(CountDemonstrations(*csv, config), expected);
    EXPECT_EQ(CountDemonstrations(*xml, config), expected);
    const std::vector<Demonstration> demos = BuildDemonstrations(*csv, config);
    EXPECT_EQ(demos.size(), expected);
    total += expected;
    DemonstrationConfig strided;
    strided.frame_stride = 5;
    std::size_t expected_strided = 0;
    for (const Track& t : csv->tracks) {
      for (int f = 0; f + 50 <= t.last_frame(); f += 5) ++expected_strided;
    }
    EXPECT_EQ(BuildDemonstrations(*xml, strided).size(), expected_strided);
  }
  EXPECT_GT(total, 10000u);
}

TEST(Demonstrations, ContentOfADemonstration) {
  auto rec = LoadRecording(DataDir() + "us101_crwin_23.csv");
  ASSERT_TRUE(rec.ok());
  const DemonstrationConfig config;
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, config);
  ASSERT_FALSE(demos.empty());
  // Ordered by (vehicle, frame).
  for (std::size_t i = 1; i < demos.size(); ++i) {
    ASSERT_TRUE(demos[i - 1].ego_id < demos[i].ego_id ||
                (demos[i - 1].ego_id == demos[i].ego_id && demos[i - 1].frame < demos[i].frame));
  }
  const Demonstration& d = demos[demos.size() / 2];
  EXPECT_EQ(d.window_name, "us101_crwin_23");
  const Track* ego = rec->FindTrack(d.ego_id);
  ASSERT_NE(ego, nullptr);
  ASSERT_EQ(d.expert.points.size(), 11u);
  for (int k = 0; k <= 10; ++k) {
    const TrackSample* s = ego->At(d.frame + 5 * k);
    ASSERT_NE(s, nullptr);
    EXPECT_NEAR(d.expert.points[k].t_s, 0.5 * k, 1e-12);
    EXPECT_NEAR(d.expert.points[k].x_m, s->center_m.x(), 1e-9);
    EXPECT_NEAR(d.expert.points[k].y_m, s->center_m.y(), 1e-9);
    EXPECT_NEAR(d.expert.points[k].speed_mps, s->speed_mps, 1e-9);
  }
  EXPECT_EQ(d.scene.ego.id, d.ego_id);
  EXPECT_TRUE(d.scene.ego.future.points.empty());
  EXPECT_NEAR(d.scene.stamp_s, d.frame * 0.1, 1e-12);
  EXPECT_FALSE(d.scene.road.markings.empty());
  ASSERT_FALSE(d.scene.objects.empty());
  std::size_t in_radius = 0;
  for (const Track& t : rec->tracks) {
    const TrackSample* s = t.At(d.frame);
    if (&t != ego && s && (s->center_m - d.scene.ego.center_m).norm() <= config.neighbour_radius_m) ++in_radius;
  }
  EXPECT_EQ(d.scene.objects.size(), in_radius);
  for (const AgentState& o : d.scene.objects) {
    EXPECT_NE(o.id, d.ego_id);
    EXPECT_LE((o.center_m - d.scene.ego.center_m).norm(), config.neighbour_radius_m);
    const Track* t = rec->FindTrack(o.id);
    ASSERT_NE(t, nullptr);
    const auto& f = o.future.points;
    ASSERT_FALSE(f.empty());
    EXPECT_EQ(f.size(), static_cast<std::size_t>(std::min(t->last_frame(), d.frame + 50) - d.frame + 1));
    EXPECT_NEAR(f.front().x_m, o.center_m.x(), 1e-12);
    for (std::size_t k = 0; k < f.size(); ++k) {
      EXPECT_NEAR(f[k].t_s, 0.1 * k, 1e-9);
      EXPECT_NEAR(f[k].x_m, t->At(d.frame + static_cast<int>(k))->center_m.x(), 1e-12);
    }
  }
}

TEST(Demonstrations, ExpertIsInterpolatedForOtherSteps) {
  auto rec = LoadRecording(DataDir() + "USA_US101-5_1_T-1.xml");
  ASSERT_TRUE(rec.ok());
  DemonstrationConfig config;
  config.dt_s = 0.25;
  config.horizon_s = 1.0;
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, config);
  ASSERT_FALSE(demos.empty());
  const Demonstration& d = demos.front();
  ASSERT_EQ(d.expert.points.size(), 5u);
  const Track* ego = rec->FindTrack(d.ego_id);
  const Vec2 a = ego->At(d.frame + 2)->center_m;
  const Vec2 b = ego->At(d.frame + 3)->center_m;
  EXPECT_NEAR(d.expert.points[1].x_m, 0.5 * (a.x() + b.x()), 1e-9);
  EXPECT_NEAR(d.expert.points[1].y_m, 0.5 * (a.y() + b.y()), 1e-9);
}

TEST(Demonstrations, SceneAtErrorsAndConfigValidation) {
  auto rec = LoadRecording(DataDir() + "us101_crwin_04.csv");
  ASSERT_TRUE(rec.ok());
  const Track& t = rec->tracks.front();
  auto ok = SceneAt(*rec, t.vehicle_id, 0, DemonstrationConfig{});
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->ego.id, t.vehicle_id);
  auto late = SceneAt(*rec, t.vehicle_id, t.last_frame() + 1, DemonstrationConfig{});
  EXPECT_EQ(late.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(SceneAt(*rec, 999999, 0, DemonstrationConfig{}).status().code(), StatusCode::kNotFound);
  DemonstrationConfig bad;
  bad.dt_s = 0.0;
  EXPECT_EQ(SceneAt(*rec, t.vehicle_id, 0, bad).status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(BuildDemonstrations(*rec, bad).empty());
  bad = DemonstrationConfig{};
  bad.frame_stride = 0;
  EXPECT_NE(ValidateDemonstrationConfig(bad).message().find("frame_stride"), std::string::npos);
  bad = DemonstrationConfig{};
  bad.horizon_s = std::nan("");
  EXPECT_EQ(ValidateDemonstrationConfig(bad).code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(ValidateDemonstrationConfig(DemonstrationConfig{}).ok());
}

TEST(Demonstrations, BuildingAWindowIsFast) {
  auto rec = LoadRecording(DataDir() + "us101_crwin_23.csv");  // the largest window
  ASSERT_TRUE(rec.ok());
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, DemonstrationConfig{});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("build_ms", std::to_string(ms));
  RecordProperty("demonstrations", std::to_string(demos.size()));
  EXPECT_LT(ms, 2000.0);  // target well under 1 s; generous for a loaded shared machine
}

TEST(SplitWindows, NeverPutsAWindowInBothSetsAndIsDeterministic) {
  std::vector<std::string> names;
  for (const WindowInfo& w : Windows()) names.push_back(w.file.substr(0, w.file.size() - 4));
  for (std::uint64_t seed : {0ull, 1ull, 42ull, 12345678901ull}) {
    const auto [train, val] = SplitWindows(names, 0.2, seed);
    EXPECT_EQ(val.size(), 4u);  // round(0.2 * 22)
    EXPECT_EQ(train.size() + val.size(), names.size());
    std::set<std::string> a(train.begin(), train.end());
    for (const std::string& v : val) EXPECT_EQ(a.count(v), 0u) << v;
    a.insert(val.begin(), val.end());
    EXPECT_EQ(a, std::set<std::string>(names.begin(), names.end()));
    // Input order and duplicates do not matter.
    std::vector<std::string> shuffled(names.rbegin(), names.rend());
    shuffled.push_back(names[3]);
    const auto again = SplitWindows(shuffled, 0.2, seed);
    EXPECT_EQ(again.first, train);
    EXPECT_EQ(again.second, val);
  }
  EXPECT_NE(SplitWindows(names, 0.2, 1).second, SplitWindows(names, 0.2, 2).second);
  // Demonstrations of one window all land in the same set.
  const auto [train, val] = SplitWindows(names, 0.3, 7);
  const std::set<std::string> val_set(val.begin(), val.end());
  for (const char* file : {"us101_crwin_04.csv", "us101_crwin_26.csv"}) {
    auto rec = LoadRecording(DataDir() + file);
    ASSERT_TRUE(rec.ok());
    std::set<bool> sides;
    for (const Demonstration& d : BuildDemonstrations(*rec, DemonstrationConfig{})) sides.insert(val_set.count(d.window_name) > 0);
    EXPECT_EQ(sides.size(), 1u);
  }
  // Small cases.
  EXPECT_EQ(SplitWindows({"a", "b"}, 0.01, 3).second.size(), 1u);
  EXPECT_EQ(SplitWindows({"a", "b", "c"}, 1.0, 3).first.size(), 1u);
  EXPECT_EQ(SplitWindows({"a"}, 0.5, 3).second.size(), 0u);
  EXPECT_EQ(SplitWindows({"a", "b", "c"}, 0.0, 3).second.size(), 0u);
}

}  // namespace
}  // namespace curb
