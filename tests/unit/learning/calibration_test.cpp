// The data check of logged demonstrations, the planner calibration of the free-logit thresholds, `curb calibrate`.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/learning/calibration.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/model/model_metadata.hpp"
#include "curb/model/networks.hpp"
#include "curb/planner/frenet_planner.hpp"

namespace curb {
namespace {

// Which logged data the metrics can judge: a start over the edge or in a collision is not a
// valid start; a later departure or collision of the logged trajectory makes it inconsistent.
TEST(CalibrationTest, DataCheckFromTheHumanOutcome) {
  TrajectoryOutcome clean;
  EXPECT_TRUE(learning::CheckFromHumanOutcome(clean).consistent());
  TrajectoryOutcome start_off = clean;
  start_off.off_road = true;
  start_off.off_road_index = 0;
  EXPECT_FALSE(learning::CheckFromHumanOutcome(start_off).valid_start());
  TrajectoryOutcome later_off = start_off;
  later_off.off_road_index = 4;
  EXPECT_TRUE(learning::CheckFromHumanOutcome(later_off).valid_start());
  EXPECT_FALSE(learning::CheckFromHumanOutcome(later_off).consistent());
  TrajectoryOutcome start_hit = clean;
  start_hit.collision = true;
  start_hit.collision_index = 0;
  EXPECT_TRUE(learning::CheckFromHumanOutcome(start_hit).start_collision);
  EXPECT_FALSE(learning::CheckFromHumanOutcome(start_hit).valid_start());
  TrajectoryOutcome later_hit = start_hit;
  later_hit.collision_index = 7;
  EXPECT_TRUE(learning::CheckFromHumanOutcome(later_hit).valid_start());
  EXPECT_FALSE(learning::CheckFromHumanOutcome(later_hit).consistent());
}

// The planner calibration on real demonstrations of window 05 (lane-1 vehicles over the edge):
// with consistent_only it sweeps exactly the consistent ones, a cap draws a seeded subset that
// repeats, and the threshold is BestThreshold of the sweep.
TEST(CalibrationTest, SweepsTheConsistentDemonstrationsAndRepeatsWithTheSeed) {
  const std::string dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  auto rec = LoadRecording(std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_05.csv");
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  DemonstrationConfig dc;
  dc.frame_stride = 10;
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, dc);
  ASSERT_GE(demos.size(), 30u);
  std::vector<learning::CalibrationDemo> offered;
  int consistent = 0;
  for (const Demonstration& d : demos) {
    offered.push_back({&d.scene, &rec->road, &d.expert});
    auto check = learning::CheckDemonstrationData(d.expert, d.scene, rec->road, MetricsConfig{});
    ASSERT_TRUE(check.ok()) << check.status().ToString();
    consistent += check->consistent() ? 1 : 0;
  }
  ASSERT_GT(consistent, 0);
  ASSERT_LT(consistent, static_cast<int>(offered.size())) << "window 05 has logged data the metrics reject";
  const grid::GridConfig grid;
  auto model = model::LoadModelDirectory(dir, model::ExpectedInputsFor(grid));
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  auto planner = FrenetPlanner::Create(PlannerConfig{});
  ASSERT_TRUE(planner.ok());
  auto oracle = model::MakeLearnedOracle(*model, "learned", grid);
  ASSERT_TRUE(oracle.ok());
  const double own = (*model)->metadata.free_logit_threshold;
  learning::CalibrationConfig cc;
  cc.max_demos = 100000;
  cc.consistent_only = true;
  cc.min_logit = -2.0;
  cc.max_logit = 1.0;
  cc.step = 1.0;
  auto all = learning::CalibrateFreeLogitThreshold(*planner, **oracle, own, offered, cc, 11, MetricsConfig{});
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  EXPECT_EQ(all->offered, static_cast<int>(offered.size()));
  EXPECT_EQ(all->consistent, consistent);
  EXPECT_EQ(all->used, consistent);
  ASSERT_EQ(all->rates.size(), 4u);
  for (const auto& r : all->rates) EXPECT_EQ(r.summary.n, consistent) << r.threshold;
  EXPECT_EQ(all->threshold, learning::BestThreshold(all->rates, cc.max_collision_pct));
  ASSERT_NE(all->chosen(), nullptr);
  EXPECT_EQ(all->chosen()->threshold, all->threshold);
  // A cap of 8: a seeded subset of the consistent demonstrations, the same for the same seed.
  cc.max_demos = 8;
  auto a = learning::CalibrateFreeLogitThreshold(*planner, **oracle, own, offered, cc, 11, MetricsConfig{});
  auto b = learning::CalibrateFreeLogitThreshold(*planner, **oracle, own, offered, cc, 11, MetricsConfig{});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->used, std::min(8, consistent));
  for (std::size_t k = 0; k < a->rates.size(); ++k) {
    EXPECT_EQ(a->rates[k].summary.num_no_solution, b->rates[k].summary.num_no_solution);
    EXPECT_EQ(a->rates[k].summary.num_collisions, b->rates[k].summary.num_collisions);
    EXPECT_EQ(a->rates[k].summary.num_off_road, b->rates[k].summary.num_off_road);
  }
  EXPECT_EQ(a->threshold, b->threshold);
  // The fallback calibration sweeps the consistent demonstrations whatever consistent_only
  // says, from min_logit up to the strict threshold, and keeps BestFallbackThreshold.
  learning::CalibrationConfig fc = cc;
  fc.max_demos = 100000;
  fc.consistent_only = false;
  fc.min_logit = -4.0;
  auto fb = learning::CalibrateFallbackThreshold(*planner, **oracle, own, offered, all->threshold, fc, 11,
                                                 MetricsConfig{});
  ASSERT_TRUE(fb.ok()) << fb.status().ToString();
  EXPECT_EQ(fb->used, consistent);
  ASSERT_FALSE(fb->rates.empty());
  EXPECT_DOUBLE_EQ(fb->rates.front().threshold, -4.0);
  EXPECT_DOUBLE_EQ(fb->rates.back().threshold, all->threshold);
  for (const auto& r : fb->rates) EXPECT_EQ(r.summary.n, consistent) << r.threshold;
  EXPECT_LE(fb->threshold, all->threshold);
  EXPECT_EQ(fb->threshold,
            learning::BestFallbackThreshold(fb->rates, all->threshold, fc.fallback_max_added_collision_pct));
  // At the strict threshold the fallback sweep is the strict sweep on the same demonstrations.
  const auto strict_entry = std::find_if(all->rates.begin(), all->rates.end(),
                                         [&](const auto& r) { return r.threshold == all->threshold; });
  ASSERT_NE(strict_entry, all->rates.end());
  EXPECT_EQ(fb->rates.back().summary.num_no_solution, strict_entry->summary.num_no_solution);
  EXPECT_EQ(fb->rates.back().summary.num_collisions, strict_entry->summary.num_collisions);
  fc.fallback_max_added_collision_pct = -1.0;
  EXPECT_EQ(learning::CalibrateFallbackThreshold(*planner, **oracle, own, offered, all->threshold, fc, 11,
                                                 MetricsConfig{})
                .status()
                .code(),
            StatusCode::kInvalidArgument);
  // Without the filter every demonstration is a candidate for the subset.
  cc.consistent_only = false;
  cc.max_demos = 100000;
  auto every = learning::CalibrateFreeLogitThreshold(*planner, **oracle, own, offered, cc, 11, MetricsConfig{});
  ASSERT_TRUE(every.ok());
  EXPECT_EQ(every->used, static_cast<int>(offered.size()));
  // Nothing to sweep, a malformed range or a demonstration without its trajectory are errors.
  cc.consistent_only = true;
  auto none = learning::CalibrateFreeLogitThreshold(*planner, **oracle, own, {}, cc, 11, MetricsConfig{});
  EXPECT_EQ(none.status().code(), StatusCode::kInvalidArgument);
  learning::CalibrationConfig reversed = cc;
  reversed.min_logit = 2.0;
  reversed.max_logit = -2.0;
  auto bad_range = learning::CalibrateFreeLogitThreshold(*planner, **oracle, own, offered, reversed, 11, MetricsConfig{});
  EXPECT_EQ(bad_range.status().code(), StatusCode::kInvalidArgument);
  std::vector<learning::CalibrationDemo> broken = {{offered[0].scene, offered[0].road, nullptr}};
  auto no_expert = learning::CalibrateFreeLogitThreshold(*planner, **oracle, own, broken, cc, 11, MetricsConfig{});
  EXPECT_EQ(no_expert.status().code(), StatusCode::kInvalidArgument);
}

// `curb calibrate` on a copy of the shipped model: model.yaml gets the new thresholds, their
// rates and the record of the data, the weights stay as they were (the model still loads, with
// the same checksums), and the thresholds are those of CalibrateFreeLogitThreshold.
TEST(CalibrationTest, RecalibrateModelRewritesTheThresholdsOnly) {
  namespace fs = std::filesystem;
  const fs::path copy = fs::temp_directory_path() / ("curb_recalibrate_test_" + std::to_string(::getpid()));
  fs::remove_all(copy);
  fs::copy(std::string(CURB_SOURCE_DIR) + "/models/default", copy, fs::copy_options::recursive);
  const std::string data = std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_20.csv";
  auto before = model::ReadModelMetadata(copy.string());
  ASSERT_TRUE(before.ok()) << before.status().ToString();
  learning::RecalibrationOptions options;
  options.model_dir = copy.string();
  options.data_paths = {data};
  options.max_demos = 12;
  options.consistent_only = true;
  std::string logged;
  options.log = [&](const std::string& s) { logged += s; };
  auto result = learning::RecalibrateModel(options);
  ASSERT_TRUE(result.ok()) << result.status().ToString();
  ASSERT_EQ(result->size(), 3u);  // models/default has a distilled student
  EXPECT_EQ((*result)[0].variant, "learned");
  EXPECT_EQ((*result)[1].variant, "learned_dense");
  EXPECT_EQ((*result)[2].variant, "learned_distilled");
  EXPECT_EQ((*result)[0].result.used, 12);
  EXPECT_DOUBLE_EQ((*result)[0].threshold_before, before->free_logit_threshold);
  EXPECT_NE(logged.find("learned: free-logit threshold"), std::string::npos) << logged;
  auto after = model::ReadModelMetadata(copy.string());
  ASSERT_TRUE(after.ok()) << after.status().ToString();
  EXPECT_DOUBLE_EQ(after->free_logit_threshold, (*result)[0].result.threshold);
  EXPECT_DOUBLE_EQ(after->dense_free_logit_threshold, (*result)[1].result.threshold);
  EXPECT_DOUBLE_EQ(after->distilled_free_logit_threshold, (*result)[2].result.threshold);
  EXPECT_DOUBLE_EQ(after->reports.at("g_free_logit_threshold"), (*result)[0].result.threshold);
  EXPECT_DOUBLE_EQ(after->reports.at("g_calibration_demos"), 12.0);
  EXPECT_EQ(after->weight_checksums, before->weight_checksums);
  EXPECT_EQ(after->training_config, before->training_config);
  EXPECT_EQ(after->data_fingerprint, before->data_fingerprint);
  ASSERT_TRUE(after->recalibration.has_value());
  ASSERT_EQ(after->recalibration->data_files.size(), 1u);
  EXPECT_EQ(after->recalibration->data_files[0].name, "us101_crwin_20.csv");
  EXPECT_TRUE(after->recalibration->consistent_only);
  EXPECT_EQ(after->recalibration->demos, 12);
  EXPECT_TRUE(model::LoadLearnedOracle(copy.string(), "learned").ok());
  // The same thresholds as the calibration itself on the same demonstrations.
  auto rec = LoadRecording(data);
  ASSERT_TRUE(rec.ok());
  auto train = learning::ParseTrainConfig(before->training_config, "training_config");
  ASSERT_TRUE(train.ok()) << train.status().ToString();
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, learning::MakeDemonstrationConfig(*train));
  std::vector<learning::CalibrationDemo> offered;
  for (const Demonstration& d : demos) offered.push_back({&d.scene, &rec->road, &d.expert});
  learning::CalibrationConfig cc = train->constraint.planner_calibration;
  cc.max_demos = 12;
  cc.consistent_only = true;
  auto planner = FrenetPlanner::Create(train->planner);
  ASSERT_TRUE(planner.ok());
  auto oracle = model::LoadLearnedOracle(std::string(CURB_SOURCE_DIR) + "/models/default", "learned");
  ASSERT_TRUE(oracle.ok());
  auto direct = learning::CalibrateFreeLogitThreshold(*planner, **oracle, before->free_logit_threshold, offered, cc,
                                                     learning::PlannerCalibrationSeed(train->seed, model::LearnedVariant::kG),
                                                     train->planner.metrics);
  ASSERT_TRUE(direct.ok()) << direct.status().ToString();
  EXPECT_DOUBLE_EQ(direct->threshold, after->free_logit_threshold);
  // The shipped training config calibrates the fallback thresholds as well, after the strict ones.
  ASSERT_TRUE(cc.fallback);
  ASSERT_TRUE((*result)[0].fallback.has_value());
  EXPECT_DOUBLE_EQ(after->fallback_free_logit_threshold, (*result)[0].fallback->threshold);
  EXPECT_DOUBLE_EQ(after->dense_fallback_free_logit_threshold, (*result)[1].fallback->threshold);
  EXPECT_LE(after->fallback_free_logit_threshold, after->free_logit_threshold);
  EXPECT_DOUBLE_EQ(after->reports.at("g_fallback_free_logit_threshold"), after->fallback_free_logit_threshold);
  auto direct_fallback = learning::CalibrateFallbackThreshold(
      *planner, **oracle, before->free_logit_threshold, offered, direct->threshold, cc,
      learning::PlannerCalibrationSeed(train->seed, model::LearnedVariant::kG), train->planner.metrics);
  ASSERT_TRUE(direct_fallback.ok()) << direct_fallback.status().ToString();
  EXPECT_DOUBLE_EQ(direct_fallback->threshold, after->fallback_free_logit_threshold);
  // No data, or a missing model, are errors naming what is wrong; model.yaml stays as written.
  options.data_paths.clear();
  EXPECT_EQ(learning::RecalibrateModel(options).status().code(), StatusCode::kInvalidArgument);
  options.data_paths = {data};
  options.model_dir = copy.string() + "_missing";
  auto missing = learning::RecalibrateModel(options);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("_missing"), std::string::npos) << missing.status().message();
  fs::remove_all(copy);
}

}  // namespace
}  // namespace curb
