// Distillation of g (curb/learning/distillation.hpp) on real NGSIM scenes of window 02 with the
// shipped model's g as the teacher: the teacher pairs are the planner's candidates and the
// expert at t_1..t_10 with g's own logits, and a few epochs bring a fresh student closer to g.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "curb/learning/distillation.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "../support/small_model_metadata.hpp"

namespace curb::learning {
namespace {

std::string SourcePath(const std::string& rel) { return std::string(CURB_SOURCE_DIR) + "/" + rel; }

class DistillationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto cfg = LoadTrainConfig(SourcePath("config/train.yaml"));
    ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
    config_ = new TrainConfig(*cfg);
    DemonstrationConfig dc = MakeDemonstrationConfig(*cfg);
    dc.frame_stride = 20;
    auto s = LoadDemoStore({SourcePath("data/ngsim/us101_crwin_02.csv")}, dc, cfg->grid);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = new DemoStore(std::move(*s));
    auto m = model::LoadModelDirectory(SourcePath("models/default"), model::ExpectedInputsFor(cfg->grid));
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    model_ = new std::shared_ptr<model::LearnedModel>(*m);
  }
  static void TearDownTestSuite() {
    delete store_;
    delete config_;
    delete model_;
  }
  void SetUp() override {
    ASSERT_NE(store_, nullptr);
    model::ConfigureTorchThreads(1);
  }

  static TrainConfig* config_;
  static DemoStore* store_;
  static std::shared_ptr<model::LearnedModel>* model_;
  grid::GridEncoder encoder_;
};
TrainConfig* DistillationTest::config_ = nullptr;
DemoStore* DistillationTest::store_ = nullptr;
std::shared_ptr<model::LearnedModel>* DistillationTest::model_ = nullptr;

TEST_F(DistillationTest, TeacherPairsAreThePlannersCandidatesWithGsOwnLogits) {
  auto planner = FrenetPlanner::Create(config_->planner);
  ASSERT_TRUE(planner.ok());
  const std::vector<int> demos = {0, 1, 2, 3};
  auto set = TeacherPairs((*model_)->constraint, *store_, encoder_, *planner, demos, 128);
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  ASSERT_EQ(set->begin.size(), set->maps.size() + 1);
  ASSERT_LE(set->maps.size(), demos.size() * 10);
  ASSERT_GE(set->maps.size(), demos.size() * 8);
  // Up to 91 candidates and the expert per map, minus those outside the mask.
  EXPECT_EQ(static_cast<int>(set->queries()) + set->outside, static_cast<int>(demos.size() * 10 * 92));
  for (std::size_t m = 0; m < set->maps.size(); ++m) {
    EXPECT_GE(set->maps[m].second, 1);
    EXPECT_LE(set->begin[m + 1] - set->begin[m], 92);
  }
  // g's logit of the first candidate's pose at slice 1 of demonstration 0, recomputed.
  const Scene& scene = store_->demos[0].scene;
  const RoadModel& road = store_->road(0);
  auto cands = planner->Candidates(scene, road);
  ASSERT_TRUE(cands.ok());
  auto states = grid::EgoAtSlices(scene.ego, (*cands)[0].trajectory, road, config_->grid);
  ASSERT_TRUE(states.ok());
  LabelledPair p;
  p.demo = 0;
  p.slice = 1;
  p.ego = (*states)[1];
  auto direct = FreeLogits((*model_)->constraint, *store_, encoder_, std::vector<LabelledPair>{p}, 1);
  ASSERT_TRUE(direct.ok());
  ASSERT_EQ(set->maps[0], std::make_pair(0, 1));
  // Query 0 of map 0 is the expert, query 1 the first candidate.
  EXPECT_NEAR(set->logit[1], (*direct)[0], 1e-4);
  std::set<bool> verdicts;
  for (float l : set->logit) verdicts.insert(l >= (*model_)->metadata.free_logit_threshold);
  EXPECT_EQ(verdicts.size(), 2u) << "g frees some candidates and constrains others";
}

TEST_F(DistillationTest, TrainingBringsAFreshStudentCloserToG) {
  auto planner = FrenetPlanner::Create(config_->planner);
  ASSERT_TRUE(planner.ok());
  std::vector<int> train, held;
  for (int d = 0; d < static_cast<int>(store_->demos.size()) && d < 24; ++d) (d % 4 == 3 ? held : train).push_back(d);
  auto teach = TeacherPairs((*model_)->constraint, *store_, encoder_, *planner, train, 128);
  auto check = TeacherPairs((*model_)->constraint, *store_, encoder_, *planner, held, 128);
  ASSERT_TRUE(teach.ok() && check.ok());
  torch::manual_seed(4);
  model::DenseArchitecture arch = curb::testing::SmallModelMetadata().dense;
  arch.bilinear_position = true;
  model::DenseNet student(arch);
  student->eval();
  const double threshold = (*model_)->metadata.free_logit_threshold;
  auto before = StudentLogits(student, *store_, encoder_, *check, 16);
  ASSERT_TRUE(before.ok());
  const DistillationAgreement a0 = MeasureAgreement(*check, *before, threshold, 8.0);
  DistillConfig dc;
  dc.epochs = 4;
  dc.batch_slices = 8;
  dc.learning_rate = 3e-3;
  ASSERT_TRUE(TrainDistilled(student, *store_, encoder_, *teach, dc, threshold, 9, {}).ok());
  auto after = StudentLogits(student, *store_, encoder_, *check, 16);
  ASSERT_TRUE(after.ok());
  const DistillationAgreement a1 = MeasureAgreement(*check, *after, threshold, 8.0);
  EXPECT_EQ(a1.queries, check->queries());
  EXPECT_LT(a1.mean_abs_error, 0.9 * a0.mean_abs_error) << a0.mean_abs_error << " -> " << a1.mean_abs_error;
  EXPECT_GT(a1.agreement_pct, a0.agreement_pct);
}

TEST(DistillConfigTest, ShippedConfigLoadsAndBadKeysAreNamed) {
  auto shipped = LoadDistillConfig(SourcePath("config/distill.yaml"));
  ASSERT_TRUE(shipped.ok()) << shipped.status().ToString();
  EXPECT_TRUE(shipped->bilinear_position);
  auto unknown = ParseDistillConfig("epochs: 2\nepoch: 3\n", "test.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.status().message().find("epoch"), std::string::npos) << unknown.status().message();
  auto range = ParseDistillConfig("huber_delta: -1\n", "test.yaml");
  ASSERT_FALSE(range.ok());
  EXPECT_NE(range.status().message().find("huber_delta"), std::string::npos) << range.status().message();
  auto missing = LoadDistillConfig("/nonexistent/distill.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace curb::learning
