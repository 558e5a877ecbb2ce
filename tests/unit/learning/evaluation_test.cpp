// `curb eval`'s engine (RunEvaluation) with the shipped model on a held-out window: every
// method plans the same demonstrations, the human's own trajectory has zero displacement
// error, the valid-start table counts the logged start states that already leave the road or
// collide, and the JSON carries both tables.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "curb/learning/evaluation.hpp"

namespace curb {
namespace {

const learning::MethodResult* Find(const std::vector<learning::MethodResult>& methods, const std::string& name) {
  for (const auto& m : methods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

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
  for (const char* name : {"learned", "learned_dense", "rule_based", "unconstrained", "human"}) {
    const auto* all = Find(report->methods, name);
    const auto* valid = Find(report->methods_valid_start, name);
    ASSERT_NE(all, nullptr) << name;
    ASSERT_NE(valid, nullptr) << name;
    EXPECT_EQ(all->summary.n, 40) << name;
    EXPECT_EQ(valid->summary.n, 40 - report->start_off_road - report->start_collision) << name;
  }
  const auto* human = Find(report->methods, "human");
  EXPECT_DOUBLE_EQ(human->summary.ade_m, 0.0);
  EXPECT_EQ(human->summary.num_no_solution, 0);
  // Window 05 has lane-1 vehicles whose logged box is over the left edge at their start: the
  // human "leaves the road" in at least those demonstrations.
  EXPECT_GE(human->summary.num_off_road, report->start_off_road);
  // Without constraints the planner drives into the traffic far more often than with any.
  const auto* unconstrained = Find(report->methods_valid_start, "unconstrained");
  for (const char* name : {"learned", "rule_based"}) {
    EXPECT_LT(Find(report->methods_valid_start, name)->summary.collision_pct, unconstrained->summary.collision_pct)
        << name;
  }
  const std::string json = learning::EvalJson(*report);
  EXPECT_NE(json.find("{\"methods\": {\"learned\": {\"collision_pct\": "), std::string::npos) << json;
  EXPECT_NE(json.find("\"valid_start\": {\"start_off_road\": " + std::to_string(report->start_off_road)),
            std::string::npos)
      << json;
  std::ifstream details(options.details_csv_path);
  std::string line;
  int rows = 0;
  std::getline(details, line);
  EXPECT_EQ(line.rfind("window,ego_id,frame,method,solved,", 0), 0u) << line;
  while (std::getline(details, line)) ++rows;
  EXPECT_EQ(rows, 40 * 5);
  std::remove(options.details_csv_path.c_str());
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
