// `curb eval`'s engine (RunEvaluation) with the shipped model on a held-out window: every
// method plans the same demonstrations, the human's own trajectory has zero displacement
// error, the valid-start table counts the logged start states that already leave the road or
// collide, and the JSON carries both tables.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "curb/learning/eval_bootstrap.hpp"
#include "curb/learning/eval_details_csv.hpp"
#include "curb/learning/eval_pooling.hpp"
#include "curb/learning/eval_report_writers.hpp"
#include "curb/learning/evaluation.hpp"

namespace curb {
namespace {

TEST(EvaluationTest, HeldOutWindowGivesEveryMethodAndTheValidStartTable) {
  learning::EvalOptions options;
  options.model_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  options.data_paths = {std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_05.csv"};
  options.frame_stride = 5;
  options.max_demos = 40;
  options.details_csv_path = (std::filesystem::temp_directory_path() / "curb_eval_details_test.csv").string();
  options.log = [](const std::string&) {};
  auto report = learning::RunEvaluation(options);
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  EXPECT_EQ(report->demonstrations, 40);
  for (const char* name : {"learned", "learned_dense", "rule_based", "unconstrained", "hindsight", "human"}) {
    const auto* all = learning::FindMethod(report->methods, name);
    const auto* valid = learning::FindMethod(report->methods_valid_start, name);
    ASSERT_NE(all, nullptr) << name;
    ASSERT_NE(valid, nullptr) << name;
    EXPECT_EQ(all->summary.n, 40) << name;
    EXPECT_EQ(valid->summary.n, 40 - report->start_off_road - report->start_collision) << name;
  }
  // The paper's planner beside each learned one (relaxed_fallback in the model's planner
  // config): the same solutions and failures where the strict check allowed a candidate, so
  // at least as many no-solutions, and the relaxed check turns some of them into plans.
  for (const char* name : {"learned", "learned_dense"}) {
    const auto* relaxed = learning::FindMethod(report->methods, name);
    const auto* strict = learning::FindMethod(report->methods, std::string(name) + "_strict");
    ASSERT_NE(strict, nullptr) << name;
    EXPECT_EQ(strict->summary.n, 40) << name;
    EXPECT_GE(strict->summary.num_no_solution, relaxed->summary.num_no_solution) << name;
    EXPECT_LE(strict->summary.num_collisions, relaxed->summary.num_collisions) << name;
    EXPECT_LE(strict->summary.num_off_road, relaxed->summary.num_off_road) << name;
  }
  const auto* human = learning::FindMethod(report->methods, "human");
  EXPECT_DOUBLE_EQ(human->summary.ade_m, 0.0);
  EXPECT_EQ(human->summary.num_no_solution, 0);
  // Window 05 has lane-1 vehicles whose logged box is over the left edge at their start: the
  // human "leaves the road" in at least those demonstrations.
  EXPECT_GE(human->summary.num_off_road, report->start_off_road);
  // Without constraints the planner drives into the traffic far more often than with any.
  const auto* unconstrained = learning::FindMethod(report->methods_valid_start, "unconstrained");
  for (const char* name : {"learned", "rule_based"}) {
    EXPECT_LT(learning::FindMethod(report->methods_valid_start, name)->summary.collision_pct, unconstrained->summary.collision_pct)
        << name;
  }
  // The consistent demonstrations: the valid starts minus those whose logged future collides
  // or leaves the road; the human row is clean there by construction, the same n for all.
  const auto* human_valid = learning::FindMethod(report->methods_valid_start, "human");
  const auto* human_consistent = learning::FindMethod(report->methods_consistent, "human");
  ASSERT_NE(human_consistent, nullptr);
  EXPECT_EQ(human_valid->summary.num_off_road, report->future_off_road);
  EXPECT_EQ(human_valid->summary.num_collisions, report->future_collision);
  EXPECT_GT(report->future_off_road, 0);  // lane-1 vehicles of window 05 brush the left edge
  EXPECT_GE(human_consistent->summary.n,
            human_valid->summary.n - report->future_off_road - report->future_collision);
  EXPECT_LE(human_consistent->summary.n, human_valid->summary.n - report->future_off_road);
  EXPECT_EQ(human_consistent->summary.num_off_road + human_consistent->summary.num_collisions, 0);
  for (const char* name : {"learned", "learned_dense", "rule_based", "unconstrained", "hindsight"}) {
    const auto* consistent = learning::FindMethod(report->methods_consistent, name);
    ASSERT_NE(consistent, nullptr) << name;
    EXPECT_EQ(consistent->summary.n, human_consistent->summary.n) << name;
  }
  const std::string json = learning::EvalJson(*report);
  EXPECT_NE(json.find("\"consistent\": {\"future_off_road\": " + std::to_string(report->future_off_road)),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("{\"methods\": {\"learned\": {\"collision_pct\": "), std::string::npos) << json;
  EXPECT_NE(json.find("\"valid_start\": {\"start_off_road\": " + std::to_string(report->start_off_road)),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"vehicles\": "), std::string::npos) << json;
  EXPECT_NE(json.find("\"ci95\": {\"collision_pct\": ["), std::string::npos) << json;
  std::ifstream details(options.details_csv_path);
  std::string line;
  int rows = 0;
  std::set<std::string> vehicles;
  std::getline(details, line);
  EXPECT_EQ(line.rfind("window,ego_id,frame,method,solved,", 0), 0u) << line;
  while (std::getline(details, line)) {
    ++rows;
    const std::size_t second_comma = line.find(',', line.find(',') + 1);
    vehicles.insert(line.substr(0, second_comma));
  }
  // models/default: seven methods (g, dense, the distilled student, rule-based, unconstrained,
  // hindsight, human) and the three learned ones' strict rows.
  EXPECT_EQ(rows, 40 * 10);
  std::remove(options.details_csv_path.c_str());
  // Every row counts the distinct vehicles of its demonstrations and brackets its rates with
  // the bootstrap interval over them.
  ASSERT_GT(vehicles.size(), 1u);
  for (const auto* table : {&report->methods, &report->methods_valid_start, &report->methods_consistent}) {
    for (const learning::MethodResult& m : *table) {
      if (table == &report->methods) {
        EXPECT_EQ(m.vehicles, static_cast<int>(vehicles.size())) << m.name;
      }
      EXPECT_GT(m.vehicles, 0) << m.name;
      EXPECT_LE(m.vehicles, static_cast<int>(vehicles.size())) << m.name;
      const struct {
        double pct;
        learning::RateInterval ci;
      } rates[] = {{m.summary.collision_pct, m.ci95.collision},
                   {m.summary.offroad_pct, m.ci95.off_road},
                   {m.summary.no_solution_pct, m.ci95.no_solution}};
      for (const auto& r : rates) {
        EXPECT_LE(r.ci.lo_pct, r.ci.hi_pct) << m.name;
        EXPECT_GE(r.ci.lo_pct, 0.0) << m.name;
        EXPECT_LE(r.ci.hi_pct, 100.0) << m.name;
        // The pooled rate of the sample itself lies within its central 95 % (40 demonstrations
        // of a few vehicles: not a theorem, but far from the edges here).
        if (r.pct > 0.0) {
          EXPECT_LT(r.ci.lo_pct, r.pct + 1e-9) << m.name;
        }
        EXPECT_GT(r.ci.hi_pct, r.pct - 1e-9) << m.name;
      }
    }
  }
  EXPECT_EQ(human->ci95.no_solution.hi_pct, 0.0);
  EXPECT_NE(learning::EvalConsistentMarkdown(*report).find("vehicles"), std::string::npos);
}

// `curb pool`: the details CSVs of two evaluations (windows 05 and 27, 20 demonstrations each)
// read back give the same tables as the runs themselves, pooled their counts add up, and bad
// input (the same file twice, a malformed field, another header) is an error naming where.
// RunEvaluation of the shipped model on 20 demonstrations of window `window` (every 7th
// frame), its details CSV written to `details_csv_path`.
Result<learning::EvalReport> EvaluateTwentyDemos(const std::string& window, const std::string& details_csv_path) {
  learning::EvalOptions options;
  options.model_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  options.data_paths = {std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_" + window + ".csv"};
  options.frame_stride = 7;
  options.max_demos = 20;
  options.details_csv_path = details_csv_path;
  options.log = [](const std::string&) {};
  return learning::RunEvaluation(options);
}

TEST(EvaluationTest, PoolingDetailsCsvsAddsUpTheRuns) {
  const auto tmp = std::filesystem::temp_directory_path();
  std::vector<std::string> paths;
  std::vector<learning::EvalReport> reports;
  for (const char* window : {"05", "27"}) {
    const std::string path = (tmp / ("curb_pool_test_" + std::string(window) + ".csv")).string();
    auto report = EvaluateTwentyDemos(window, path);
    ASSERT_TRUE(report.ok()) << report.status().ToString();
    paths.push_back(path);
    reports.push_back(*report);
    // One file read back: the run's own tables.
    auto alone = learning::PoolEvalDetails(std::vector<std::string>{path});
    ASSERT_TRUE(alone.ok()) << alone.status().ToString();
    ASSERT_EQ(alone->methods_consistent.size(), report->methods_consistent.size());
    for (std::size_t m = 0; m < report->methods_consistent.size(); ++m) {
      const auto& a = alone->methods_consistent[m];
      const auto& b = report->methods_consistent[m];
      EXPECT_EQ(a.name, b.name);
      EXPECT_EQ(a.summary.n, b.summary.n) << a.name;
      EXPECT_EQ(a.summary.num_collisions, b.summary.num_collisions) << a.name;
      EXPECT_EQ(a.summary.num_off_road, b.summary.num_off_road) << a.name;
      EXPECT_EQ(a.summary.num_no_solution, b.summary.num_no_solution) << a.name;
      EXPECT_NEAR(a.summary.ade_m, b.summary.ade_m, 1e-3) << a.name;
      EXPECT_EQ(a.vehicles, b.vehicles) << a.name;
      EXPECT_DOUBLE_EQ(a.ci95.off_road.hi_pct, b.ci95.off_road.hi_pct) << a.name;
    }
    EXPECT_EQ(alone->start_off_road, report->start_off_road);
    EXPECT_EQ(alone->future_collision, report->future_collision);
  }
  auto pooled = learning::PoolEvalDetails(paths);
  ASSERT_TRUE(pooled.ok()) << pooled.status().ToString();
  EXPECT_EQ(pooled->demonstrations, 40);
  EXPECT_EQ(pooled->windows, (std::vector<std::string>{"us101_crwin_05", "us101_crwin_27"}));
  for (const char* name : {"learned", "rule_based", "hindsight", "human"}) {
    const auto* p = learning::FindMethod(pooled->methods_valid_start, name);
    const auto* a = learning::FindMethod(reports[0].methods_valid_start, name);
    const auto* b = learning::FindMethod(reports[1].methods_valid_start, name);
    ASSERT_TRUE(p && a && b) << name;
    EXPECT_EQ(p->summary.n, a->summary.n + b->summary.n) << name;
    EXPECT_EQ(p->summary.num_no_solution, a->summary.num_no_solution + b->summary.num_no_solution) << name;
    EXPECT_EQ(p->vehicles, a->vehicles + b->vehicles) << name;
  }

  // The intervals do not depend on the order of the files (vehicles are drawn in (window, id)
  // order).
  auto reversed = learning::PoolEvalDetails(std::vector<std::string>{paths[1], paths[0]});
  ASSERT_TRUE(reversed.ok()) << reversed.status().ToString();
  for (std::size_t m = 0; m < pooled->methods_valid_start.size(); ++m) {
    EXPECT_EQ(reversed->methods_valid_start[m].ci95.off_road.hi_pct, pooled->methods_valid_start[m].ci95.off_road.hi_pct);
    EXPECT_EQ(reversed->methods_valid_start[m].ci95.no_solution.lo_pct,
              pooled->methods_valid_start[m].ci95.no_solution.lo_pct);
  }

  auto twice = learning::PoolEvalDetails(std::vector<std::string>{paths[0], paths[0]});
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.status().message().find("appears twice"), std::string::npos) << twice.status().ToString();

  const std::string bad = (tmp / "curb_pool_test_bad.csv").string();
  {
    std::ifstream in(paths[0]);
    std::ofstream out(bad);
    std::string line;
    for (int i = 0; std::getline(in, line); ++i) {
      if (i == 3) line.replace(line.find(",1,") == std::string::npos ? line.find(",0,") : line.find(",1,"), 3, ",x,");
      out << line << '\n';
    }
  }
  auto malformed = learning::ReadEvalDetails(bad);
  ASSERT_FALSE(malformed.ok());
  EXPECT_EQ(malformed.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(malformed.status().message().find(bad + ":4: column"), std::string::npos) << malformed.status().ToString();
  {
    std::ofstream out(bad);
    out << "window,ego_id,frame\nus101_crwin_05,1,0\n";
  }
  auto header = learning::ReadEvalDetails(bad);
  ASSERT_FALSE(header.ok());
  EXPECT_NE(header.status().message().find(":1: not a details CSV"), std::string::npos) << header.status().ToString();
  EXPECT_EQ(learning::ReadEvalDetails((tmp / "curb_pool_test_missing.csv").string()).status().code(),
            StatusCode::kNotFound);
  std::remove(bad.c_str());
  for (const auto& p : paths) std::remove(p.c_str());
}

// `curb pool --baseline`: a real run of window 05 against itself differs by nothing; against
// the same rows with one more collision of g in one consistent demonstration, g's collision
// difference is exactly minus one demonstration's share, with an interval of that sign, and
// every other rate unchanged; against another window's run it names a demonstration.
TEST(EvaluationTest, PairedComparisonOfTwoRunsOverTheSameDemonstrations) {
  const auto tmp = std::filesystem::temp_directory_path();
  const auto run_window = [&](const char* window) {
    const std::string path = (tmp / ("curb_paired_test_" + std::string(window) + ".csv")).string();
    auto report = EvaluateTwentyDemos(window, path);
    EXPECT_TRUE(report.ok()) << report.status().ToString();
    return path;
  };
  const std::string run = run_window("05");
  const std::vector<std::string> runs{run};
  auto pooled = learning::PoolEvalDetails(runs);
  ASSERT_TRUE(pooled.ok()) << pooled.status().ToString();
  const auto* consistent_g = learning::FindMethod(pooled->methods_consistent, "learned");
  ASSERT_NE(consistent_g, nullptr);
  ASSERT_GT(consistent_g->summary.n, 0);

  auto same = learning::ComparePooledRuns(runs, runs);
  ASSERT_TRUE(same.ok()) << same.status().ToString();
  ASSERT_FALSE(same->empty());
  EXPECT_EQ(same->front().name, "learned") << "the run's order";
  for (const learning::MethodDifference& d : *same) {
    EXPECT_EQ(d.n, consistent_g->summary.n) << d.name;
    EXPECT_EQ(d.vehicles, consistent_g->vehicles) << d.name;
    for (double v : {d.collision_pts, d.off_road_pts, d.no_solution_pts, d.sum_pts, d.collision.lo_pct,
                     d.collision.hi_pct, d.sum.lo_pct, d.sum.hi_pct}) {
      EXPECT_EQ(v, 0.0) << d.name;
    }
  }

  // The baseline: the same rows, one consistent demonstration's clean g plan made a collision.
  auto rows = learning::ReadEvalDetails(run);
  ASSERT_TRUE(rows.ok()) << rows.status().ToString();
  std::set<std::tuple<std::string, std::int64_t, int>> consistent;
  for (const auto& r : *rows) {
    if (r.method == "human" && !r.start_off_road && !r.start_collision && r.solved && !r.off_road && !r.collision) {
      consistent.emplace(r.window, r.ego_id, r.frame);
    }
  }
  bool changed = false;
  for (auto& r : *rows) {
    if (!changed && r.method == "learned" && r.solved && !r.collision && !r.off_road &&
        consistent.count({r.window, r.ego_id, r.frame})) {
      r.collision = true;
      changed = true;
    }
  }
  ASSERT_TRUE(changed) << "no clean plan of g in a consistent demonstration of window 05";
  const std::string baseline = (tmp / "curb_paired_test_baseline.csv").string();
  {
    std::ofstream out(baseline);
    learning::WriteEvalDetails(*rows, out);
  }
  auto differ = learning::ComparePooledRuns(runs, std::vector<std::string>{baseline});
  ASSERT_TRUE(differ.ok()) << differ.status().ToString();
  for (const learning::MethodDifference& d : *differ) {
    if (d.name == "learned") {
      const double share = -100.0 / d.n;
      EXPECT_DOUBLE_EQ(d.collision_pts, share);
      EXPECT_DOUBLE_EQ(d.sum_pts, share);
      EXPECT_LE(d.collision.lo_pct, share);
      EXPECT_LE(d.collision.hi_pct, 0.0);
      EXPECT_EQ(d.off_road_pts, 0.0);
      EXPECT_EQ(d.no_solution_pts, 0.0);
    } else {
      EXPECT_EQ(d.sum_pts, 0.0) << d.name;
      EXPECT_EQ(d.sum.lo_pct, 0.0) << d.name;
    }
  }
  EXPECT_NE(learning::MethodDifferencesMarkdown(*differ).find("| learned | "), std::string::npos);

  const std::string other = run_window("27");
  auto mismatch = learning::ComparePooledRuns(runs, std::vector<std::string>{other});
  ASSERT_FALSE(mismatch.ok());
  EXPECT_EQ(mismatch.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(mismatch.status().message().find("not in the baseline"), std::string::npos)
      << mismatch.status().ToString();
  for (const auto& p : {run, baseline, other}) std::remove(p.c_str());
}

// The bootstrap over vehicles on hand-made counts: identical vehicles give a zero-width
// interval; failures concentrated in one vehicle of twenty give a wide one reaching 0 (a
// resample misses that vehicle with probability (19/20)^20 = 36 %); the seed fixes the result.
// A method's failures count as avoidable exactly where the hindsight row found a clean
// candidate: hand-made rows of four consistent demonstrations.
TEST(EvaluationTest, AvoidableFailuresAreThoseWhereACleanCandidateExisted) {
  std::vector<learning::EvalRow> rows;
  const auto add = [&](int frame, const std::string& method, bool solved, bool collision, bool off_road) {
    learning::EvalRow r;
    r.window = "w";
    r.ego_id = 1 + frame % 2;
    r.frame = frame;
    r.method = method;
    r.solved = solved;
    r.collision = collision;
    r.off_road = off_road;
    rows.push_back(r);
  };
  // frame 0: a clean candidate existed, learned collides (avoidable collision);
  // frame 1: none existed, learned leaves the road (unavoidable);
  // frame 2: one existed, learned finds none (avoidable no solution);
  // frame 3: one existed, learned is clean.
  const bool hindsight_solved[] = {true, false, true, true};
  const bool learned_solved[] = {true, true, false, true};
  const bool learned_collides[] = {true, false, false, false};
  const bool learned_off_road[] = {false, true, false, false};
  for (int f = 0; f < 4; ++f) {
    add(f, "learned", learned_solved[f], learned_collides[f], learned_off_road[f]);
    add(f, "hindsight", hindsight_solved[f], false, false);
    add(f, "human", true, false, false);
  }
  auto report = learning::ReportFromRows(rows, {});
  ASSERT_TRUE(report.ok()) << report.status().ToString();
  const learning::MethodResult* learned = learning::FindMethod(report->methods_consistent, "learned");
  ASSERT_NE(learned, nullptr);
  ASSERT_TRUE(learned->avoidable.has_value());
  EXPECT_EQ(learned->avoidable->collisions, 1);
  EXPECT_EQ(learned->avoidable->off_road, 0);
  EXPECT_EQ(learned->avoidable->no_solution, 1);
  EXPECT_EQ(learned->summary.num_off_road, 1);
  const learning::MethodResult* hindsight = learning::FindMethod(report->methods_consistent, "hindsight");
  ASSERT_NE(hindsight, nullptr);
  EXPECT_EQ(hindsight->avoidable->no_solution, 0);
  const std::string table = learning::EvalAvoidableMarkdown(*report);
  EXPECT_NE(table.find("1 of the 4 consistent demonstrations (25.00 %)"), std::string::npos) << table;
  EXPECT_NE(table.find("| learned | 25.00 | 0.00 | 25.00 | 50.00 | 75.00 |"), std::string::npos) << table;
  EXPECT_NE(learning::EvalJson(*report).find("\"avoidable\": {\"collision_pct\": 25.0000"), std::string::npos);
  // Without a hindsight row there is nothing to compare with.
  std::vector<learning::EvalRow> without;
  for (const auto& r : rows) {
    if (r.method != "hindsight") without.push_back(r);
  }
  auto plain = learning::ReportFromRows(without, {});
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_FALSE(learning::FindMethod(plain->methods_consistent, "learned")->avoidable.has_value());
  EXPECT_EQ(learning::EvalAvoidableMarkdown(*plain), "");
}

TEST(EvaluationTest, VehicleBootstrapIntervals) {
  const std::vector<learning::VehicleCounts> same(12, learning::VehicleCounts{10, 1, 2, 0});
  const learning::RateIntervals flat = learning::VehicleBootstrapIntervals(same, 500, 7);
  EXPECT_DOUBLE_EQ(flat.collision.lo_pct, 10.0);
  EXPECT_DOUBLE_EQ(flat.collision.hi_pct, 10.0);
  EXPECT_DOUBLE_EQ(flat.off_road.lo_pct, 20.0);
  EXPECT_DOUBLE_EQ(flat.off_road.hi_pct, 20.0);
  EXPECT_DOUBLE_EQ(flat.no_solution.hi_pct, 0.0);

  std::vector<learning::VehicleCounts> one_bad(20, learning::VehicleCounts{30, 0, 0, 0});
  one_bad[3] = {30, 0, 0, 15};  // 15 of 600 demonstrations: 2.5 %
  const learning::RateIntervals wide = learning::VehicleBootstrapIntervals(one_bad, 2000, 7);
  EXPECT_DOUBLE_EQ(wide.no_solution.lo_pct, 0.0);
  EXPECT_GT(wide.no_solution.hi_pct, 5.0);
  EXPECT_LT(wide.no_solution.hi_pct, 10.0);
  EXPECT_DOUBLE_EQ(wide.collision.hi_pct, 0.0);

  const learning::RateIntervals again = learning::VehicleBootstrapIntervals(one_bad, 2000, 7);
  EXPECT_EQ(again.no_solution.hi_pct, wide.no_solution.hi_pct);
  const learning::RateIntervals empty = learning::VehicleBootstrapIntervals({}, 2000, 7);
  EXPECT_EQ(empty.collision.hi_pct, 0.0);
}

TEST(EvaluationTest, MissingModelIsAnErrorNamingTheDirectory) {
  learning::EvalOptions options;
  options.model_dir = "/nonexistent/curb_model";
  options.data_paths = {std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_05.csv"};
  auto report = learning::RunEvaluation(options);
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.status().message().find("/nonexistent/curb_model"), std::string::npos)
      << report.status().ToString();
}

}  // namespace
}  // namespace curb
