// The hindsight bound of `curb eval` (HindsightOracle) on real NGSIM demonstrations: it allows
// exactly the candidates the evaluation's metrics find clean, its own plans never collide or
// leave the road from a valid start, and wherever it finds no solution every other method
// fails one way or another.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/learning/eval_details_csv.hpp"
#include "curb/learning/eval_report_writers.hpp"
#include "curb/learning/evaluation.hpp"
#include "curb/learning/hindsight_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/planner/unconstrained_oracle.hpp"
#include "curb/road/frenet_scene.hpp"

namespace curb {
namespace {

bool Clean(const TrajectoryOutcome& o) { return !o.collision && !o.off_road; }

// Window 27's stop-and-go queue: the scenes where candidates run into the others.
TEST(HindsightOracleTest, AllowsExactlyTheCandidatesTheMetricsFindClean) {
  auto rec = LoadRecording(std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_27.csv");
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  DemonstrationConfig dc;
  dc.frame_stride = 20;
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, dc);
  ASSERT_GE(demos.size(), 12u);
  auto planner = FrenetPlanner::Create(PlannerConfig{});
  ASSERT_TRUE(planner.ok());
  const MetricsConfig metrics;
  learning::HindsightOracle hindsight(metrics);
  UnconstrainedOracle unconstrained;
  int allowed = 0, collision = 0, off_road = 0;
  for (std::size_t i = 0; i < 12; ++i) {
    const Demonstration& demo = demos[i];
    auto candidates = planner->Candidates(demo.scene, rec->road);
    ASSERT_TRUE(candidates.ok()) << candidates.status().ToString();
    std::vector<Trajectory> futures;
    for (const Candidate& c : *candidates) futures.push_back(PlannedFuture(c.trajectory));
    auto verdicts = hindsight.Check(demo.scene, rec->road, futures, CheckOptions{});
    ASSERT_TRUE(verdicts.ok()) << verdicts.status().ToString();
    ASSERT_EQ(verdicts->size(), futures.size());
    double cheapest_clean = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < futures.size(); ++k) {
      auto o = EvaluateOutcome(futures[k], demo.scene, rec->road, metrics);
      ASSERT_TRUE(o.ok()) << o.status().ToString();
      const TrajectoryVerdict& v = (*verdicts)[k];
      EXPECT_EQ(v.is_valid, Clean(*o)) << "demo " << i << " candidate " << k;
      EXPECT_DOUBLE_EQ(v.margin, o->min_edge_clearance_m);
      if (v.is_valid) {
        ++allowed;
        EXPECT_EQ(v.first_violation_index, -1);
        cheapest_clean = std::min(cheapest_clean, (*candidates)[k].cost);
      } else if (v.reason == ViolationReason::kCollision) {
        ++collision;
        EXPECT_EQ(v.first_violation_index, o->collision_index);
        EXPECT_DOUBLE_EQ(v.first_violation_time_s, futures[k].points[o->collision_index].t_s);
      } else {
        ASSERT_EQ(v.reason, ViolationReason::kOffRoad);
        ++off_road;
        EXPECT_EQ(v.first_violation_index, o->off_road_index);
        EXPECT_LT(o->off_road_index, o->collision ? o->collision_index : std::numeric_limits<int>::max());
      }
    }
    // Through the planner: the cheapest clean candidate, or no solution when there is none,
    // and then the unconstrained planner's choice collides or leaves the road.
    auto plan = planner->Plan(demo.scene, rec->road, hindsight);
    ASSERT_TRUE(plan.ok()) << plan.status().ToString();
    ASSERT_EQ(plan->has_solution, std::isfinite(cheapest_clean)) << "demo " << i;
    if (plan->has_solution) {
      EXPECT_DOUBLE_EQ(plan->chosen().cost, cheapest_clean);
      auto o = EvaluateOutcome(PlannedFuture(plan->chosen().trajectory), demo.scene, rec->road, metrics);
      ASSERT_TRUE(o.ok());
      EXPECT_TRUE(Clean(*o));
    } else {
      auto free = planner->Plan(demo.scene, rec->road, unconstrained);
      ASSERT_TRUE(free.ok());
      auto o = EvaluateOutcome(free->chosen().trajectory, demo.scene, rec->road, metrics);
      ASSERT_TRUE(o.ok());
      EXPECT_FALSE(Clean(*o)) << "demo " << i;
    }
  }
  // The queue gives both answers.
  EXPECT_GT(allowed, 0);
  EXPECT_GT(collision, 0);
  std::printf("12 demonstrations: %d candidates allowed, %d collide, %d leave the road\n", allowed, collision,
              off_road);
}

TEST(HindsightOracleTest, MalformedTrajectoryAndDrivableArea) {
  auto rec = LoadRecording(std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_05.csv");
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  DemonstrationConfig dc;
  dc.frame_stride = 50;
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, dc);
  ASSERT_FALSE(demos.empty());
  learning::HindsightOracle hindsight{MetricsConfig{}};
  Trajectory bad = demos[0].expert;
  bad.points[2].x_m = std::nan("");
  auto verdicts = hindsight.Check(demos[0].scene, rec->road, {bad, Trajectory{}}, CheckOptions{});
  ASSERT_TRUE(verdicts.ok()) << verdicts.status().ToString();
  ASSERT_EQ(verdicts->size(), 2u);
  EXPECT_EQ((*verdicts)[0].reason, ViolationReason::kInvalidInput);
  EXPECT_EQ((*verdicts)[0].first_violation_index, 2);
  EXPECT_EQ((*verdicts)[1].reason, ViolationReason::kInvalidInput);
  auto mask = hindsight.DrivableArea(demos[0].scene, rec->road);
  ASSERT_FALSE(mask.ok());
  EXPECT_EQ(mask.status().code(), StatusCode::kUnimplemented);
}

// The first 45 demonstrations of held-out window 05 at frame stride 5 hold starts over the
// left edge and lane-1 scenes where none of the 91 candidates is clean.
TEST(HindsightBoundTest, CleanByConstructionAndALowerBoundOfEveryMethodsFailures) {
  learning::EvalOptions options;
  options.model_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  options.data_paths = {std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_05.csv"};
  options.frame_stride = 5;
  options.max_demos = 45;
  options.details_csv_path = (std::filesystem::temp_directory_path() / "curb_hindsight_details_test.csv").string();
  options.log = [](const std::string&) {};
  auto report = learning::RunEvaluation(options);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  ASSERT_EQ(report->demonstrations, 45);
  EXPECT_GT(report->start_off_road + report->start_collision, 0);
  for (const auto* table : {&report->methods, &report->methods_valid_start}) {
    const auto* hindsight = learning::FindMethod(*table, "hindsight");
    ASSERT_NE(hindsight, nullptr);
    for (const auto& m : *table) {
      if (m.name == "human") continue;
      const EvalSummary& s = m.summary;
      EXPECT_GE(s.num_collisions + s.num_off_road + s.num_no_solution, hindsight->summary.num_no_solution) << m.name;
    }
  }
  const EvalSummary& valid = learning::FindMethod(report->methods_valid_start, "hindsight")->summary;
  EXPECT_EQ(valid.num_collisions, 0);
  EXPECT_EQ(valid.num_off_road, 0);
  EXPECT_GT(valid.num_no_solution, 0) << "the bound is not trivial on these demonstrations";
  EXPECT_GT(valid.num_solved, valid.num_no_solution);
  // In the JSON: methods.hindsight, valid_start.methods.hindsight and consistent.methods.hindsight.
  const std::string json = learning::EvalJson(*report);
  const std::string key = "\"hindsight\": {\"collision_pct\": ";
  const std::size_t first = json.find(key);
  ASSERT_NE(first, std::string::npos) << json;
  const std::size_t second = json.find(key, first + 1);
  ASSERT_NE(second, std::string::npos) << json;
  const std::size_t third = json.find(key, second + 1);
  ASSERT_NE(third, std::string::npos) << json;
  EXPECT_LT(first, json.find("\"valid_start\""));
  EXPECT_GT(second, json.find("\"valid_start\"")) << json;
  EXPECT_LT(second, json.find("\"consistent\"")) << json;
  EXPECT_GT(third, json.find("\"consistent\"")) << json;
  EXPECT_EQ(json.find(key, third + 1), std::string::npos) << json;

  // Per demonstration (window, ego, frame): where hindsight has no solution every method fails;
  // where it collides or leaves the road, the logged start already did, at t = 0.
  auto details = learning::ReadEvalDetails(options.details_csv_path);
  ASSERT_TRUE(details.ok()) << details.status().ToString();
  std::remove(options.details_csv_path.c_str());
  std::map<std::tuple<std::string, std::int64_t, int>, std::map<std::string, learning::EvalRow>> rows;
  for (const learning::EvalRow& r : *details) rows[{r.window, r.ego_id, r.frame}][r.method] = r;
  ASSERT_EQ(rows.size(), 45u);
  int unavoidable = 0;
  for (const auto& [demo, methods] : rows) {
    ASSERT_TRUE(methods.count("hindsight"));
    const learning::EvalRow& h = methods.at("hindsight");
    const bool start_invalid = h.start_off_road || h.start_collision;
    if (!h.solved) {
      ++unavoidable;
      for (const auto& [name, r] : methods) {
        if (name == "human") continue;
        EXPECT_TRUE(!r.solved || r.collision || r.off_road) << name << " at " << std::get<1>(demo) << "/"
                                                            << std::get<2>(demo);
      }
    }
    if (h.collision) {
      EXPECT_TRUE(start_invalid);
      EXPECT_EQ(h.collision_time_s, 0.0);
    }
    if (h.off_road) {
      EXPECT_TRUE(start_invalid);
      EXPECT_EQ(h.off_road_time_s, 0.0);
    }
  }
  EXPECT_EQ(unavoidable, learning::FindMethod(report->methods, "hindsight")->summary.num_no_solution);
}

}  // namespace
}  // namespace curb
