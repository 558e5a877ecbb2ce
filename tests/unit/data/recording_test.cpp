#include "curb/data/recording.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "test_data.hpp"

namespace curb {
namespace {

using test::DataDir;
using test::ReadFile;
using test::TempDir;
using test::Windows;

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * (v.size() - 1))];
}

TEST(WindowsIndex, ListsTheBundledWindows) {
  const std::vector<WindowInfo>& w = Windows();
  ASSERT_EQ(w.size(), 22u);
  EXPECT_EQ(w[0].file, "us101_crwin_02.csv");
  EXPECT_EQ(w[0].source_xml, "USA_US101-2_1_T-1.xml");
  EXPECT_EQ(w[0].rows, 2759);
  EXPECT_EQ(w[0].vehicles, 40);
  EXPECT_EQ(w[0].frame_max, 105);
  int rows = 0;
  int vehicles = 0;
  for (const WindowInfo& x : w) {
    rows += x.rows;
    vehicles += x.vehicles;
  }
  EXPECT_EQ(rows, 50263);
  EXPECT_EQ(vehicles, 792);
}

// Every bundled window parses in both formats with the counts of windows.csv, and the two
// formats agree on every (vehicle, frame): same samples, Frenet positions within decimetres,
// the same lanes.
TEST(Recording, EveryWindowParsesInBothFormatsAndTheyAgree) {
  for (const WindowInfo& w : Windows()) {
    SCOPED_TRACE(w.file);
    auto csv = LoadRecording(DataDir() + w.file);
    ASSERT_TRUE(csv.ok()) << csv.status().ToString();
    auto xml = LoadRecording(DataDir() + w.source_xml);
    ASSERT_TRUE(xml.ok()) << xml.status().ToString();
    for (const Recording* r : {&*csv, &*xml}) {
      EXPECT_EQ(r->num_rows, static_cast<std::size_t>(w.rows));
      EXPECT_EQ(r->tracks.size(), static_cast<std::size_t>(w.vehicles));
      EXPECT_EQ(r->num_frames, w.frame_max - w.frame_min + 1);
      EXPECT_NEAR(r->dt_s, 0.1, 1e-12);
      EXPECT_EQ(r->tracks.front().vehicle_id, w.vehicle_id_min);
      EXPECT_EQ(r->tracks.back().vehicle_id, w.vehicle_id_max);
      std::size_t samples = 0;
      for (const Track& t : r->tracks) {
        samples += t.samples.size();
        EXPECT_EQ(t.first_frame(), 0);  // only vehicles present at frame 1 (data quirk 1)
        for (std::size_t i = 1; i < t.samples.size(); ++i) ASSERT_EQ(t.samples[i].frame, t.samples[i - 1].frame + 1);
      }
      EXPECT_EQ(samples, static_cast<std::size_t>(w.rows));
      ASSERT_TRUE(r->missing_ego.has_value());
    }
    EXPECT_EQ(csv->window_name, w.file.substr(0, w.file.size() - 4));
    EXPECT_EQ(csv->format, RecordingFormat::kNgsimText);
    EXPECT_EQ(xml->format, RecordingFormat::kCommonRoadXml);
    EXPECT_EQ(csv->missing_ego->lane_id, w.missing_ego_lane_id);
    EXPECT_EQ(xml->missing_ego->lane_id, w.missing_ego_lane_id);
    std::vector<double> ds;
    std::vector<double> dd;
    std::vector<double> dv;
    int same_lane = 0;
    for (const Track& tc : csv->tracks) {
      const Track* tx = xml->FindTrack(tc.vehicle_id);
      ASSERT_NE(tx, nullptr);
      ASSERT_EQ(tx->samples.size(), tc.samples.size());
      EXPECT_NEAR(tx->length_m, tc.length_m, 0.03);  // CSV sizes are rounded to 0.1 ft
      EXPECT_NEAR(tx->width_m, tc.width_m, 0.03);
      for (const TrackSample& a : tc.samples) {
        const TrackSample* b = tx->At(a.frame);
        ASSERT_NE(b, nullptr);
        ds.push_back(std::abs(a.s_m - b->s_m));
        dd.push_back(std::abs(a.d_m - b->d_m));
        dv.push_back(std::abs(a.speed_mps - b->speed_mps));  // CSV speed is smoothed
        same_lane += a.lane_id == b->lane_id;
      }
    }
    // The CSV positions are the XML ones projected onto the raw lane-1 polyline and moved to
    // the front; the CSV heading is derived from motion. Both explain the tails.
    EXPECT_LT(Percentile(ds, 0.5), 0.1);
    EXPECT_LT(Percentile(dd, 0.5), 0.1);
    EXPECT_LT(Percentile(ds, 0.99), 1.0);
    EXPECT_LT(Percentile(dd, 0.99), 1.0);
    EXPECT_LT(Percentile(dv, 0.5), 0.3);
    EXPECT_GE(same_lane, static_cast<int>(0.99 * ds.size()));
    // The missing ego: the XML's planning problem sits at the CommonRoad origin.
    EXPECT_NEAR(xml->missing_ego->center_m.norm(), 0.0, 1e-9);
    EXPECT_NEAR(csv->missing_ego->speed_mps, xml->missing_ego->speed_mps, 0.01);
    const FrenetPoint ego_xml = xml->road.reference().ToFrenet(xml->missing_ego->center_m);
    EXPECT_NEAR(ego_xml.s_m, csv->missing_ego->center_m.x(), 1.0);
    EXPECT_NEAR(ego_xml.d_m, csv->missing_ego->center_m.y(), 1.0);
  }
}

TEST(Recording, RealLaneletGeometryRoundTripsUnderOneCentimetre) {
  for (const WindowInfo& w : Windows()) {
    SCOPED_TRACE(w.source_xml);
    auto xml = LoadRecording(DataDir() + w.source_xml);
    ASSERT_TRUE(xml.ok()) << xml.status().ToString();
    const ReferencePath& path = xml->road.reference();
    double worst = 0.0;
    for (const Track& t : xml->tracks) {
      for (const TrackSample& s : t.samples) {
        worst = std::max(worst, (path.ToCartesian({s.s_m, s.d_m}) - s.center_m).norm());
      }
    }
    for (const LaneMarking& m : xml->road.geometry().markings) {
      for (const Vec2& p : m.points_m) worst = std::max(worst, (path.ToCartesian(path.ToFrenet(p)) - p).norm());
    }
    // Points beyond the ends of the road (extension along the end tangents).
    const Vec2 before = path.ToCartesian({-25.0, -7.0});
    const Vec2 after = path.ToCartesian({path.length_m() + 25.0, -12.0});
    worst = std::max(worst, (path.ToCartesian(path.ToFrenet(before)) - before).norm());
    worst = std::max(worst, (path.ToCartesian(path.ToFrenet(after)) - after).norm());
    EXPECT_NEAR(path.ToFrenet(after).s_m, path.length_m() + 25.0, 1e-6);
    EXPECT_LT(worst, 0.01);
  }
}

TEST(Recording, CommonRoadRoadModel) {
  // Window 12: lanes 1-5 throughout, the aux lane 6 from s ~ 105 m fed by an on-ramp piece.
  auto rec = LoadRecording(DataDir() + "USA_US101-12_1_T-1.xml");
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  const RoadModel& road = rec->road;
  EXPECT_NEAR(road.reference().length_m(), 182.0, 1.0);
  EXPECT_NEAR(road.LeftEdgeD(50.0), 0.0, 0.05);
  EXPECT_NEAR(road.RightEdgeD(50.0), -17.2, 0.3);    // lane 5's right bound: ramp beyond a gore
  EXPECT_NEAR(road.RightEdgeD(150.0), -20.9, 0.3);   // lane 6 present
  EXPECT_EQ(road.LaneCentersD(50.0).size(), 6u);     // lanes 1-5 and the on-ramp piece (7)
  EXPECT_EQ(road.LaneCentersD(150.0).size(), 6u);    // lanes 1-6
  EXPECT_EQ(road.LaneIdAt(150.0, -19.0), 6);
  EXPECT_EQ(road.LaneIdAt(150.0, -1.7), 1);
  EXPECT_EQ(road.LaneIdAt(50.0, -25.0), 7);
  std::set<int> ids;
  for (const Lane& l : road.lanes()) ids.insert(l.lane_id);
  EXPECT_EQ(ids, (std::set<int>{1, 2, 3, 4, 5, 6, 7}));
  int dashed = 0;
  for (const LaneMarking& m : road.geometry().markings) dashed += m.type == MarkingType::kDashed;
  EXPECT_EQ(dashed, 5);  // dividers 1|2 .. 4|5 and 5|6
  // Window 3: lane 6 ends in an off-ramp piece (8) that diverges.
  auto w3 = LoadRecording(DataDir() + "USA_US101-3_1_T-1.xml");
  ASSERT_TRUE(w3.ok());
  std::set<int> ids3;
  for (const Lane& l : w3->road.lanes()) ids3.insert(l.lane_id);
  EXPECT_EQ(ids3, (std::set<int>{1, 2, 3, 4, 5, 6, 8}));
}

TEST(Recording, NgsimRoadModelFromLaneStatistics) {
  auto rec = LoadRecording(DataDir() + "us101_crwin_12.csv");
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  const RoadModel& road = rec->road;
  // Local_X bands of ~11.3 ft (3.45 m) per lane.
  EXPECT_NEAR(road.LeftEdgeD(100.0), 0.0, 1e-9);
  const auto centers = road.LaneCentersD(150.0);
  ASSERT_EQ(centers.size(), 6u);
  for (std::size_t i = 0; i < centers.size(); ++i) EXPECT_NEAR(centers[i], -(i + 0.5) * 3.45, 0.5) << i;
  EXPECT_NEAR(road.RightEdgeD(150.0), -20.9, 0.6);
  // The aux lane 6 spans the s range of its samples only (it starts at ~105 m in this window).
  ASSERT_EQ(road.lanes_frenet().size(), 6u);
  EXPECT_GT(road.lanes_frenet()[5].s_begin_m, 80.0);
  EXPECT_NEAR(road.RightEdgeD(30.0), -17.2, 0.6);
  EXPECT_EQ(road.LaneCentersD(30.0).size(), 5u);
  EXPECT_EQ(road.geometry().markings.size(), 5u);
  for (const LaneMarking& m : road.geometry().markings) EXPECT_EQ(m.type, MarkingType::kDashed);
  EXPECT_NEAR(road.speed_limit_mps(), 29.06, 0.01);
  // s equals x (Local_Y in metres) in the NGSIM frame.
  const TrackSample& s = rec->tracks[3].samples[5];
  EXPECT_NEAR(s.s_m, s.center_m.x(), 1e-9);
  EXPECT_NEAR(s.d_m, s.center_m.y(), 1e-9);
  EXPECT_EQ(road.LaneIdAt(s.s_m, s.d_m), s.lane_id);
}

// A small hand-made NGSIM file: feet -> metres, front -> centre, speed and heading.
TEST(Recording, NgsimUnitsAndFrontToCentre) {
  const TempDir dir;
  std::ostringstream text;
  for (int f = 1; f <= 20; ++f) {
    // 50 ft/s straight ahead in lane 2 (Local_X 17 ft), 15 ft long; a second car in lane 1.
    text << "7," << f << ",20," << f * 100 << ",17.0," << 100.0 + 5.0 * (f - 1)
         << ",0,0,15.0,6.0,2,50.00,0.00,2,0,0,0.00,0.00\n";
    text << "9," << f << ",20," << f * 100 << ",5.5," << 180.0 + 4.0 * (f - 1)
         << ",0,0,14.0,6.0,3,40.00,0.00,1,0,0,0.00,0.00\n";
  }
  const std::string path = dir.Write("small.txt", text.str());
  auto rec = LoadRecording(path);
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  EXPECT_EQ(rec->window_name, "small");
  EXPECT_EQ(rec->num_frames, 20);
  EXPECT_EQ(rec->first_file_frame, 1);
  ASSERT_EQ(rec->tracks.size(), 2u);
  const Track& t = rec->tracks[0];
  EXPECT_EQ(t.vehicle_id, 7);
  EXPECT_NEAR(t.length_m, 15.0 * 0.3048, 1e-12);
  EXPECT_NEAR(t.width_m, 6.0 * 0.3048, 1e-12);
  EXPECT_EQ(t.object_class, ObjectClass::kCar);
  EXPECT_EQ(rec->tracks[1].object_class, ObjectClass::kTruck);
  const TrackSample& s = t.samples[3];
  EXPECT_EQ(s.frame, 3);
  EXPECT_NEAR(s.yaw_rad, 0.0, 1e-12);
  EXPECT_NEAR(s.center_m.x(), (115.0 - 7.5) * 0.3048, 1e-9);  // front minus half the length
  EXPECT_NEAR(s.center_m.y(), -17.0 * 0.3048, 1e-9);          // y = -Local_X
  EXPECT_NEAR(s.speed_mps, 50.0 * 0.3048, 1e-9);
  EXPECT_NEAR(s.velocity_mps.x(), 50.0 * 0.3048, 1e-9);
  EXPECT_NEAR(s.accel_mps2, 0.0, 1e-9);
  EXPECT_EQ(s.lane_id, 2);
  const AgentState a = rec->StateAt(t, s);
  EXPECT_EQ(a.id, 7);
  EXPECT_TRUE(a.future.points.empty());
  EXPECT_NEAR(a.length_m, t.length_m, 1e-12);
  EXPECT_EQ(rec->FindTrack(9), &rec->tracks[1]);
  EXPECT_EQ(rec->FindTrack(8), nullptr);
  EXPECT_EQ(t.At(25), nullptr);
  EXPECT_FALSE(rec->missing_ego.has_value());  // no windows.csv beside it
}

TEST(Recording, NgsimHeadingFromMotionAndRecomputedAcceleration) {
  const TempDir dir;
  std::ostringstream text;
  text << "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,Global_X,Global_Y,v_Length,"
          "v_Width,v_Class,v_Vel,v_Acc,Lane_ID,Preceding,Following,Space_Headway,Time_Headway\n";
  // Drifting left at 3 ft/s while driving 40 ft/s: heading atan2(3, 40) left; then a stop
  // (the heading is kept). Speed rises by 2 ft/s per frame = 20 ft/s^2, but v_Acc says 11.2.
  double y = 100.0;
  double x = 20.0;
  for (int f = 1; f <= 30; ++f) {
    const double v = f <= 15 ? 20.0 + 2.0 * f : 0.0;
    text << "3," << f << ",30," << f * 100 << "," << x << "," << y << ",0,0,16.0,6.0,2," << v
         << ",11.20,2,0,0,0.00,0.00\n";
    if (f < 15) {
      y += 0.1 * (20.0 + 2.0 * (f + 1));
      x -= 0.3;
    }
  }
  auto rec = LoadRecording(dir.Write("drift.csv", text.str()));
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  const Track& t = rec->tracks[0];
  const TrackSample& moving = t.samples[7];
  // Local_X decreasing = moving left = positive yaw in the recording frame.
  const double expected_yaw = std::atan2(0.3, 0.1 * (20.0 + 2.0 * 8));
  EXPECT_NEAR(moving.yaw_rad, expected_yaw, 0.02);
  EXPECT_NEAR(moving.accel_mps2, 20.0 * 0.3048, 0.05);  // recomputed, not the clipped 11.2 ft/s^2
  const TrackSample& stopped = t.samples[25];
  EXPECT_NEAR(stopped.speed_mps, 0.0, 1e-12);
  EXPECT_GT(stopped.yaw_rad, 0.02);  // the last valid heading, not 0
}

TEST(Recording, WhitespaceNoHeaderVariantParsesToTheSameRecording) {
  const std::string csv_path = DataDir() + "us101_crwin_23.csv";
  const std::string content = ReadFile(csv_path);
  std::string ws;
  std::istringstream in(content);
  std::string line;
  std::getline(in, line);  // drop the header, as in the official trajectories-*.txt
  int k = 0;
  while (std::getline(in, line)) {
    for (char& c : line) {
      if (c == ',') c = (k++ % 3 == 0) ? '\t' : ' ';
    }
    ws += "  " + line + "   \r\n";  // padding and CRLF like the original text files
  }
  const TempDir dir;
  LoadOptions opt;
  opt.read_windows_index = false;
  auto a = LoadRecording(csv_path, opt);
  auto b = LoadRecording(dir.Write("us101_crwin_23.txt", ws), opt);
  ASSERT_TRUE(a.ok());
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  EXPECT_EQ(a->num_rows, b->num_rows);
  EXPECT_EQ(a->num_frames, b->num_frames);
  EXPECT_EQ(b->window_name, "us101_crwin_23");
  ASSERT_EQ(a->tracks.size(), b->tracks.size());
  for (std::size_t i = 0; i < a->tracks.size(); ++i) {
    const Track& ta = a->tracks[i];
    const Track& tb = b->tracks[i];
    ASSERT_EQ(ta.vehicle_id, tb.vehicle_id);
    ASSERT_EQ(ta.samples.size(), tb.samples.size());
    EXPECT_EQ(ta.length_m, tb.length_m);
    for (std::size_t j = 0; j < ta.samples.size(); ++j) {
      EXPECT_EQ(ta.samples[j].center_m, tb.samples[j].center_m);
      EXPECT_EQ(ta.samples[j].yaw_rad, tb.samples[j].yaw_rad);
      EXPECT_EQ(ta.samples[j].speed_mps, tb.samples[j].speed_mps);
      EXPECT_EQ(ta.samples[j].lane_id, tb.samples[j].lane_id);
    }
  }
  EXPECT_EQ(a->road.LaneCentersD(100.0), b->road.LaneCentersD(100.0));
}

TEST(Recording, ReusedVehicleIdsBecomeSeparateTracks) {
  const TempDir dir;
  std::ostringstream text;
  const auto row = [&](int id, int f, double len, int total) {
    text << id << " " << f << " " << total << " " << f * 100 << " 6.0 " << 50.0 + 5.0 * f
         << " 0 0 " << len << " 6.0 2 50.0 0.0 1 0 0 0.0 0.0\n";
  };
  for (int f = 1; f <= 10; ++f) row(5, f, 15.0, 10);   // the first vehicle 5
  for (int f = 40; f <= 49; ++f) row(5, f, 17.0, 10);  // a later vehicle reusing id 5 (gap)
  for (int f = 50; f <= 55; ++f) row(5, f, 13.0, 6);   // and another (size change, no gap)
  for (int f = 1; f <= 55; ++f) row(6, f, 14.0, 55);
  auto rec = LoadRecording(dir.Write("reuse.txt", text.str()));
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  ASSERT_EQ(rec->tracks.size(), 4u);
  EXPECT_EQ(rec->tracks[0].vehicle_id, 5);
  EXPECT_EQ(rec->tracks[1].vehicle_id, 6);
  EXPECT_EQ(rec->tracks[2].vehicle_id, 5 + kReusedIdStride);
  EXPECT_EQ(rec->tracks[3].vehicle_id, 5 + 2 * kReusedIdStride);
  EXPECT_EQ(rec->tracks[2].source_vehicle_id, 5);
  EXPECT_EQ(rec->tracks[2].first_frame(), 39);
  EXPECT_EQ(rec->tracks[2].samples.size(), 10u);
  EXPECT_NEAR(rec->tracks[3].length_m, 13.0 * 0.3048, 1e-12);
}

struct BadCase {
  const char* name;
  std::string content;
  const char* expected;  // substring of the error message
};

std::string GoodRow(int id, int frame) {
  std::ostringstream o;
  o << id << "," << frame << ",3," << frame * 100 << ",6.0," << 100 + 5 * frame
    << ",0,0,15.0,6.0,2,50.00,0.00,1,0,0,0.00,0.00\n";
  return o.str();
}

TEST(Recording, MalformedNgsimInputIsRejectedWithFileLineAndField) {
  const std::string header =
      "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,Local_X,Local_Y,Global_X,Global_Y,v_Length,v_Width,"
      "v_Class,v_Vel,v_Acc,Lane_ID,Preceding,Following,Space_Headway,Time_Headway\n";
  const std::string ok = GoodRow(1, 1) + GoodRow(1, 2);
  const std::vector<BadCase> cases = {
      {"nan", ok + "1,3,3,300,NaN,115,0,0,15.0,6.0,2,50.00,0.00,1,0,0,0.00,0.00\n", "bad.txt:3: field Local_X (column 5): 'NaN' is not finite"},
      {"inf", ok + "1,3,3,300,6.0,inf,0,0,15.0,6.0,2,50.00,0.00,1,0,0,0.00,0.00\n", "bad.txt:3: field Local_Y"},
      {"negative length", ok + "1,3,3,300,6.0,115,0,0,-15.0,6.0,2,50.00,0.00,1,0,0,0.00,0.00\n", "bad.txt:3: field v_Length"},
      {"zero width", ok + "1,3,3,300,6.0,115,0,0,15.0,0,2,50.00,0.00,1,0,0,0.00,0.00\n", "bad.txt:3: field v_Width"},
      {"negative speed", ok + "1,3,3,300,6.0,115,0,0,15.0,6.0,2,-1,0.00,1,0,0,0.00,0.00\n", "bad.txt:3: field v_Vel"},
      {"text in number", ok + "1,3,3,300,6.0,11x5,0,0,15.0,6.0,2,50,0.00,1,0,0,0.00,0.00\n", "'11x5' is not a number"},
      {"fractional id", ok + "1.5,3,3,300,6.0,115,0,0,15.0,6.0,2,50,0.00,1,0,0,0.00,0.00\n", "field Vehicle_ID (column 1): '1.5' is not an integer"},
      {"bad class", ok + "1,3,3,300,6.0,115,0,0,15.0,6.0,7,50,0.00,1,0,0,0.00,0.00\n", "field v_Class"},
      {"empty field", ok + "1,3,3,300,6.0,,0,0,15.0,6.0,2,50,0.00,1,0,0,0.00,0.00\n", "bad.txt:3: field Local_Y (column 6): empty"},
      {"too few columns", ok + "1,3,3,300,6.0,115,0,0,15.0,6.0,2,50,0.00,1,0,0,0.00\n", "bad.txt:3: expected 18 comma-separated columns, found 17"},
      {"too many columns", ok + GoodRow(1, 3).substr(0, GoodRow(1, 3).size() - 1) + ",9\n", "found 19"},
      {"duplicate", ok + GoodRow(1, 2), "bad.txt:3: field Frame_ID: duplicate row for Vehicle_ID 1 at Frame_ID 2 (first at line 2)"},
      {"non-monotonic", GoodRow(1, 2) + GoodRow(1, 1), "bad.txt:2: field Frame_ID: non-monotonic frames for Vehicle_ID 1"},
      {"global time", ok + "1,3,3,350,6.0,115,0,0,15.0,6.0,2,50,0.00,1,0,0,0.00,0.00\n", "bad.txt:3: field Global_Time"},
      {"bad header", "Vehicle_ID,Frame,Total_Frames\n" + ok, "bad.txt:1: expected 18"},
      {"misnamed header", [&] { std::string h = header; h.replace(h.find("Local_X"), 7, "Local_Q"); return h + ok; }(),
       "bad.txt:1: header column 5 is 'Local_Q', expected 'Local_X'"},
      {"header only", header, "no data rows"},
      {"empty", "", "empty file"},
      {"blank", "\n  \n\n", "empty file"},
      {"binary", std::string("1,2,3\0\x01,4", 9) + "\n", "binary data"},
      {"no lanes", "1,1,1,100,6.0,100,0,0,15.0,6.0,2,50,0.00,7,0,0,0.00,0.00\n", "no samples in lanes 1..6"},
  };
  const TempDir dir;
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.Write("bad.txt", c.content);
    auto rec = LoadRecording(path);
    ASSERT_FALSE(rec.ok());
    EXPECT_EQ(rec.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(rec.status().message().find(c.expected), std::string::npos) << rec.status().message();
  }
  EXPECT_EQ(LoadRecording(dir.path() + "/does_not_exist.csv").status().code(), StatusCode::kNotFound);
  LoadOptions bad_options;
  bad_options.smoothing_half_window = -1;
  auto bad = LoadRecording(dir.Write("good.txt", ok), bad_options);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("smoothing_half_window"), std::string::npos);
  EXPECT_TRUE(LoadRecording(dir.path() + "/good.txt").ok());
}

TEST(Recording, MalformedCommonRoadInputIsRejectedWithFileLineAndElement) {
  const std::string real = ReadFile(DataDir() + "USA_US101-8_1_T-1.xml");
  const auto replace_first = [&](const std::string& from, const std::string& to) {
    std::string s = real;
    const std::size_t pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    s.replace(pos, from.size(), to);
    return s;
  };
  // Replaces the text of the first element <tag> at or after `from`.
  const auto set_first_text = [&](const std::string& tag, const std::string& text, std::size_t from = 0) {
    std::string s = real;
    const std::size_t open = s.find("<" + tag + ">", from) + tag.size() + 2;
    const std::size_t close = s.find("</" + tag + ">", open);
    s.replace(open, close - open, text);
    return s;
  };
  // Renames the first element <tag> at or after `from` (its opening and closing tags).
  const auto rename_first = [&](const std::string& tag, const std::string& to, std::size_t from) {
    std::string s = real;
    const std::size_t open = s.find("<" + tag + ">", from);
    const std::size_t close = s.find("</" + tag + ">", open);
    EXPECT_NE(close, std::string::npos) << tag;
    s.replace(close, tag.size() + 3, "</" + to + ">");
    s.replace(open, tag.size() + 2, "<" + to + ">");
    return s;
  };
  const auto line_of = [&](const std::string& needle) {
    const std::size_t pos = real.find(needle);
    return ":" + std::to_string(1 + std::count(real.begin(), real.begin() + pos, '\n')) + ":";
  };
  const std::vector<BadCase> cases = {
      {"truncated", real.substr(0, real.size() / 2), "XML error"},
      {"wrong root", "<?xml version=\"1.0\"?><scenario/>", "root element is <scenario>, expected <commonRoad>"},
      {"wrong version", replace_first("commonRoadVersion=\"2020a\"", "commonRoadVersion=\"2018b\""), "only 2020a is supported"},
      {"no time step", replace_first("timeStepSize=\"0.1\"", "timeStepSize=\"-1\""), "timeStepSize"},
      {"nan coordinate", set_first_text("x", "nan"), "<x> of <point>: 'nan' is not finite"},
      {"inf velocity", set_first_text("exact", "-inf", real.find("<velocity>")), "'-inf' is not finite"},
      {"text coordinate", set_first_text("y", "abc"), "<y> of <point>: 'abc' is not a number"},
      {"empty coordinate", set_first_text("y", ""), "<y> of <point>: '' is not a number"},
      {"missing rightBound", rename_first("rightBound", "rightBoundX", 0), "<lanelet> lacks required <rightBound>"},
      {"missing shape", rename_first("shape", "shapeX", 0), "<dynamicObstacle> lacks required <shape>"},
      {"negative length", replace_first("<length>", "<length>-"), "rectangle length and width must be > 0"},
      {"interval orientation", rename_first("exact", "intervalStart", real.find("<orientation>")),
       "<orientation> lacks required <exact>"},
      {"mismatched tag", replace_first("</rightBound>", "</leftBound>"), "XML error"},
      {"dangling successor", replace_first("<adjacentRight drivingDir=\"same\" ref=\"62\"/>", "<adjacentRight drivingDir=\"same\" ref=\"999\"/>"),
       "references lanelet 999, which does not exist"},
      {"bad drivingDir", replace_first("drivingDir=\"same\"", "drivingDir=\"sideways\""), "drivingDir='sideways'"},
      {"bad marking", replace_first("<lineMarking>dashed</lineMarking>", "<lineMarking>zigzag</lineMarking>"), "unknown <lineMarking> 'zigzag'"},
      {"time gap", replace_first("<exact>1</exact>\n        </time>", "<exact>3</exact>\n        </time>"), "time step gap 0 -> 3"},
      {"time backwards", replace_first("<exact>2</exact>\n        </time>", "<exact>1</exact>\n        </time>"), "non-monotonic time step 1 after 1"},
  };
  const TempDir dir;
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    auto rec = LoadRecording(dir.Write("bad.xml", c.content));
    ASSERT_FALSE(rec.ok());
    EXPECT_EQ(rec.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(rec.status().message().find(c.expected), std::string::npos) << rec.status().message();
    EXPECT_NE(rec.status().message().find("bad.xml"), std::string::npos) << rec.status().message();
  }
  // Element-level errors carry the line of the offending element.
  auto neg = LoadRecording(dir.Write("bad.xml", replace_first("<length>", "<length>-")));
  ASSERT_FALSE(neg.ok());
  EXPECT_NE(neg.status().message().find(line_of("<shape>")), std::string::npos) << neg.status().message();
  // A required element removed entirely (well-formed XML).
  std::string no_pos = real;
  const std::size_t a = no_pos.find("<position>");
  const std::size_t b = no_pos.find("</position>", a) + std::string("</position>").size();
  no_pos.erase(a, b - a);
  auto missing = LoadRecording(dir.Write("bad.xml", no_pos));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("lacks required <position>"), std::string::npos) << missing.status().message();
}

TEST(Recording, MalformedWindowsIndexIsAnError) {
  const TempDir dir;
  dir.Write("w.csv", ReadFile(DataDir() + "us101_crwin_02.csv"));
  std::string index = ReadFile(DataDir() + "windows.csv");
  index.replace(index.find(",1,6.4,284.0,"), 13, ",1,x6.4,284.0,");
  dir.Write("windows.csv", index);
  auto rec = LoadRecording(dir.path() + "/w.csv");
  ASSERT_FALSE(rec.ok());
  EXPECT_NE(rec.status().message().find("windows.csv:2: field missing_ego_Local_X_ft"), std::string::npos)
      << rec.status().message();
}

TEST(Recording, MissingEgoIsExtrapolatedAlongTheRoad) {
  auto rec = LoadRecording(DataDir() + "USA_US101-2_1_T-1.xml");
  ASSERT_TRUE(rec.ok());
  ASSERT_TRUE(rec->missing_ego.has_value());
  EXPECT_EQ(rec->missing_ego->source, "planningProblem");
  EXPECT_NEAR(rec->missing_ego->speed_mps, 16.7853, 1e-9);
  const auto at0 = MissingEgoAt(*rec, 0);
  const auto at10 = MissingEgoAt(*rec, 10);
  ASSERT_TRUE(at0 && at10);
  EXPECT_LT(at0->center_m.norm(), 1e-6);
  EXPECT_NEAR((at10->center_m - at0->center_m).norm(), 16.7853, 0.05);
  EXPECT_EQ(at10->id, -1);
}

TEST(Recording, LoadingAWindowIsFast) {
  // Reported, with a generous bound for a loaded 2-core machine: the target is well under 100 ms.
  for (const char* name : {"us101_crwin_23.csv", "USA_US101-23_1_T-1.xml"}) {
    double best_ms = 1e9;
    for (int i = 0; i < 3; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      auto rec = LoadRecording(DataDir() + name);
      best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      ASSERT_TRUE(rec.ok());
    }
    RecordProperty(std::string("load_ms_") + name, std::to_string(best_ms));
    EXPECT_LT(best_ms, 250.0) << name;
  }
}

}  // namespace
}  // namespace curb
