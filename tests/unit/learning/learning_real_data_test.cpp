// Training steps and the learned oracles on real NGSIM US-101 grids (data/ngsim).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "curb/learning/demo_store.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "../support/small_model_metadata.hpp"

namespace curb::learning {
namespace {

std::string DataPath(const std::string& name) { return std::string(CURB_SOURCE_DIR) + "/data/ngsim/" + name; }

// Networks a little larger than the defaults of SmallModelMetadata: a few steps must learn.
model::ModelMetadata SmallMetadata() {
  curb::testing::SmallModelSizes sizes;
  sizes.vae_channels = {16, 32};
  sizes.classifier_hidden = {16};
  sizes.dense_channels = {8, 16};
  return curb::testing::SmallModelMetadata(sizes);
}

class LearningRealDataTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    DemonstrationConfig dc;
    dc.frame_stride = 10;
    auto s = LoadDemoStore({DataPath("us101_crwin_02.csv")}, dc, grid::GridConfig{});
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    store_ = new DemoStore(std::move(*s));
  }
  static void TearDownTestSuite() {
    delete store_;
    store_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(store_, nullptr);
    model::ConfigureTorchThreads(1);
    torch::manual_seed(11);
    auto m = model::CreateModel(SmallMetadata());
    ASSERT_TRUE(m.ok());
    model_ = *m;
  }
  torch::Tensor Encode(const std::vector<LabelledPair>& pairs) {
    buffer_.resize(pairs.size() * encoder_.floats_per_grid());
    EXPECT_TRUE(EncodePairs(*store_, encoder_, pairs, buffer_.data()).ok());
    return torch::from_blob(buffer_.data(), {static_cast<long>(pairs.size()), 7, 32, 128}).clone();
  }

  static DemoStore* store_;
  grid::GridEncoder encoder_;
  std::shared_ptr<model::LearnedModel> model_;
  std::vector<float> buffer_;
};
DemoStore* LearningRealDataTest::store_ = nullptr;

TEST_F(LearningRealDataTest, StoreHoldsSlicedDemonstrations) {
  ASSERT_GT(store_->demos.size(), 20u);
  for (std::size_t d = 0; d < store_->demos.size(); ++d) {
    ASSERT_EQ(store_->expert[d].size(), 11u);
    ASSERT_EQ(store_->others[d].size(), 11u);
    EXPECT_NEAR(store_->expert[d][0].s_m, store_->ego_now[d].s_m, 1e-6);
  }
}

TEST_F(LearningRealDataTest, FewVaeStepsReduceTheLossOnRealGrids) {
  std::vector<int> demos;
  for (int i = 0; i < 8; ++i) demos.push_back(i);
  const std::vector<LabelledPair> pairs = ExpertPairs(*store_, demos);
  const torch::Tensor x = Encode(std::vector<LabelledPair>(pairs.begin(), pairs.begin() + 48));
  torch::optim::Adam opt(model_->density->parameters(), torch::optim::AdamOptions(3e-3));
  const double before = VaeEvaluate(model_->density, x, 0.1, 28672.0).total;
  for (int s = 0; s < 40; ++s) VaeStep(model_->density, opt, x, 0.1, 28672.0);
  const double after = VaeEvaluate(model_->density, x, 0.1, 28672.0).total;
  EXPECT_LT(after, 0.85 * before) << "before " << before << " after " << after;
}

TEST_F(LearningRealDataTest, FewConstraintStepsSeparateExpertsFromObviousViolations) {
  std::vector<int> demos;
  for (int i = 0; i < 8; ++i) demos.push_back(i);
  std::vector<LabelledPair> experts = ExpertPairs(*store_, demos);
  experts.resize(32);
  std::mt19937_64 rng(5);
  std::vector<LabelledPair> bad = ObviousConstrainedPairs(*store_, demos, 4, rng);
  ASSERT_GE(bad.size(), 32u);
  bad.resize(32);
  for (const auto& p : bad) EXPECT_FALSE(p.free);
  const torch::Tensor ex = Encode(experts);
  const torch::Tensor cx = Encode(bad);
  model_->constraint->InitialiseFrom(model_->density);
  torch::optim::Adam opt(model_->constraint->parameters(), torch::optim::AdamOptions(2e-3));
  const ConstraintLossWeights w;
  const double first = ConstraintStep(model_->constraint, opt, ex, cx, w).classification;
  ConstraintLosses last;
  for (int s = 0; s < 30; ++s) last = ConstraintStep(model_->constraint, opt, ex, cx, w);
  EXPECT_LT(last.classification, 0.7 * first) << "first " << first << " last " << last.classification;
  EXPECT_GT(last.expert_free_rate, 0.8);
  EXPECT_GT(last.constrained_caught_rate, 0.8);
}

TEST_F(LearningRealDataTest, ContactPairsTouchALoggedOtherByTheStatedOverlap) {
  std::vector<int> demos;
  for (int i = 0; i < static_cast<int>(store_->demos.size()); ++i) demos.push_back(i);
  std::mt19937_64 rng(5);
  const std::vector<LabelledPair> pairs = ContactConstrainedPairs(*store_, demos, 3, 0.25, 1.5, rng);
  ASSERT_GE(pairs.size(), demos.size());
  std::set<int> sides;
  for (const LabelledPair& p : pairs) {
    EXPECT_FALSE(p.free);
    ASSERT_GE(p.slice, 1);
    const auto d = static_cast<std::size_t>(p.demo);
    const FrenetAgentState& ex = store_->expert[d][static_cast<std::size_t>(p.slice)];
    EXPECT_EQ(p.ego.vs_mps, ex.vs_mps);
    EXPECT_EQ(p.ego.length_m, ex.length_m);
    // Some logged other of that slice is touched: the footprints (along the road) overlap by
    // 0.25-1.5 m across one side and reach into each other along the other axis.
    bool touched = false;
    for (const auto& o : store_->others[d][static_cast<std::size_t>(p.slice)]) {
      const double ds = 0.5 * (o.length_m + p.ego.length_m) - std::abs(o.s_m - p.ego.s_m);
      const double dd = 0.5 * (o.width_m + p.ego.width_m) - std::abs(o.d_m - p.ego.d_m);
      const bool longitudinal = ds >= 0.25 - 1e-9 && ds <= 1.5 + 1e-9 && std::abs(o.d_m - p.ego.d_m) <= 0.4 * o.width_m + 1e-9;
      const bool lateral = dd >= 0.25 - 1e-9 && dd <= 1.5 + 1e-9 && std::abs(o.s_m - p.ego.s_m) <= 0.4 * o.length_m + 1e-9;
      if (longitudinal || lateral) {
        touched = true;
        sides.insert((longitudinal ? 0 : 2) + (longitudinal ? p.ego.s_m > o.s_m : p.ego.d_m > o.d_m));
      }
    }
    EXPECT_TRUE(touched) << "demo " << p.demo << " slice " << p.slice;
  }
  EXPECT_EQ(sides.size(), 4u) << "behind, in front of, right and left of the other";
  // In the grid the two footprints share cells (channel 0: others' occupancy, 4: the ego's).
  const torch::Tensor x = Encode(pairs);
  const torch::Tensor shared = (x.select(1, 0) > 0.5).logical_and(x.select(1, 4) > 0.5).flatten(1).any(1);
  EXPECT_GE(shared.to(torch::kFloat).mean().item<double>(), 0.9);
  // Seeded: the same stream gives the same pairs.
  std::mt19937_64 again(5);
  const std::vector<LabelledPair> repeat = ContactConstrainedPairs(*store_, demos, 3, 0.25, 1.5, again);
  ASSERT_EQ(repeat.size(), pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(repeat[i].ego.s_m, pairs[i].ego.s_m);
    EXPECT_EQ(repeat[i].ego.d_m, pairs[i].ego.d_m);
  }
}

TEST_F(LearningRealDataTest, PlannerFreePairsJoinTheFreeSideOfTheClassifier) {
  std::vector<int> demos, later;
  for (int i = 0; i < 8; ++i) demos.push_back(i);
  for (int i = 8; i < 16; ++i) later.push_back(i);
  std::vector<LabelledPair> experts = ExpertPairs(*store_, demos);
  experts.resize(24);
  std::vector<LabelledPair> extra_free = ExpertPairs(*store_, later);
  extra_free.resize(16);
  std::mt19937_64 rng(5);
  std::vector<LabelledPair> bad = ObviousConstrainedPairs(*store_, demos, 4, rng);
  bad.resize(32);
  const torch::Tensor ex = Encode(experts);
  const torch::Tensor cx = Encode(bad);
  const torch::Tensor fx = Encode(extra_free);
  const auto train = [&](bool with_free) {
    torch::manual_seed(3);
    auto m = model::CreateModel(SmallMetadata());
    EXPECT_TRUE(m.ok());
    auto g = (*m)->constraint;
    g->InitialiseFrom(model_->density);
    torch::optim::Adam opt(g->parameters(), torch::optim::AdamOptions(2e-3));
    const ConstraintLossWeights w;
    for (int s = 0; s < 25; ++s) ConstraintStep(g, opt, ex, cx, w, with_free ? fx : torch::Tensor());
    torch::NoGradGuard no_grad;
    return g->FreeLogit(fx).mean().item<double>();
  };
  const double without = train(false);
  const double with = train(true);
  EXPECT_GT(with, without) << "mean free logit of the extra free pairs: with " << with << ", without " << without;
}

TEST_F(LearningRealDataTest, TooCloseMovesTheNearestOtherInFrontOfTheEgo) {
  std::vector<FrenetAgentState> others;
  ASSERT_TRUE(TooCloseOthers(*store_, 0, 0, 1.0, others));
  const FrenetAgentState& ego = store_->expert[0][0];
  int in_front = 0;
  for (const auto& o : others) {
    if (std::abs(o.d_m - ego.d_m) < 1e-9 &&
        std::abs(o.s_m - (ego.s_m + 0.5 * ego.length_m + 1.0 + 0.5 * o.length_m)) < 1e-9) {
      ++in_front;
    }
  }
  EXPECT_EQ(in_front, 1);
  EXPECT_EQ(others.size(), store_->others[0][0].size());
}

TEST_F(LearningRealDataTest, OracleVerdictsHaveTheRightShapeOnARealScene) {
  auto planner = FrenetPlanner::Create(PlannerConfig{});
  ASSERT_TRUE(planner.ok());
  const Demonstration& demo = store_->demos[0];
  const RoadModel& road = store_->road(0);
  auto cands = planner->Candidates(demo.scene, road);
  ASSERT_TRUE(cands.ok()) << cands.status().ToString();
  ASSERT_EQ(cands->size(), 91u);
  std::vector<Trajectory> trajectories;
  for (const auto& c : *cands) trajectories.push_back(c.trajectory);
  trajectories.push_back(demo.expert);
  Trajectory nan_traj = demo.expert;
  nan_traj.points[3].x_m = std::nan("");
  trajectories.push_back(nan_traj);
  trajectories.push_back(Trajectory{});
  Trajectory short_traj;
  short_traj.points = {{0.1, demo.scene.ego.center_m.x(), demo.scene.ego.center_m.y(), 0.0, 10.0},
                       {0.3, demo.scene.ego.center_m.x() + 2, demo.scene.ego.center_m.y(), 0.0, 10.0}};
  trajectories.push_back(short_traj);
  for (const char* variant : {"learned", "learned_dense"}) {
    auto oracle = model::MakeLearnedOracle(model_, variant, grid::GridConfig{});
    ASSERT_TRUE(oracle.ok()) << oracle.status().ToString();
    EXPECT_EQ((*oracle)->name(), variant);
    for (bool stop : {true, false}) {
      auto verdicts = (*oracle)->Check(demo.scene, road, trajectories, CheckOptions{stop});
      ASSERT_TRUE(verdicts.ok()) << verdicts.status().ToString();
      ASSERT_EQ(verdicts->size(), trajectories.size());
      for (std::size_t i = 0; i < 92; ++i) {
        const TrajectoryVerdict& v = (*verdicts)[i];
        if (v.is_valid) {
          EXPECT_EQ(v.reason, ViolationReason::kNone);
          EXPECT_EQ(v.first_violation_index, -1);
          EXPECT_GE(v.margin, 0.0);
        } else {
          EXPECT_TRUE(v.reason == ViolationReason::kLearnedConstraint || v.reason == ViolationReason::kOutsideGrid)
              << ViolationReasonName(v.reason);
          ASSERT_GE(v.first_violation_index, 0);
          ASSERT_LT(v.first_violation_index, static_cast<int>(trajectories[i].points.size()));
          const double t = v.first_violation_time_s;
          EXPECT_DOUBLE_EQ(t, trajectories[i].points[static_cast<std::size_t>(v.first_violation_index)].t_s);
          EXPECT_NEAR(t / 0.5, std::round(t / 0.5), 1e-6) << "violations are found at slice times";
          if (v.reason == ViolationReason::kLearnedConstraint) {
            EXPECT_LT(v.margin, 0.0);
          }
        }
      }
      EXPECT_EQ((*verdicts)[92].reason, ViolationReason::kInvalidInput);
      EXPECT_EQ((*verdicts)[93].reason, ViolationReason::kInvalidInput);
      EXPECT_EQ((*verdicts)[94].reason, ViolationReason::kOutsideGrid);
      EXPECT_FALSE((*verdicts)[92].is_valid);
    }
    auto mask = (*oracle)->DrivableArea(demo.scene, road);
    ASSERT_TRUE(mask.ok()) << mask.status().ToString();
    ASSERT_EQ(mask->slices.size(), 11u);
    for (std::size_t k = 0; k < 11; ++k) {
      EXPECT_DOUBLE_EQ(mask->slices[k].t_s, 0.5 * k);
      EXPECT_EQ(mask->slices[k].free_probability.size(), 32u * 128u);
    }
    EXPECT_TRUE(std::isfinite(mask->ood_score));
    EXPECT_GT(mask->ood_score, 0.0);
    EXPECT_EQ(mask->out_of_distribution, mask->ood_score > 0.05);
  }
}

TEST_F(LearningRealDataTest, DenseSamplesPutTheExpertNearTheMaskCentre) {
  const std::vector<LabelledPair> pairs = ExpertPairs(*store_, std::vector<int>{0});
  const std::size_t per = 4u * 32u * 128u;
  std::vector<float> inputs(pairs.size() * per);
  std::vector<int> cells;
  ASSERT_TRUE(EncodeDenseSamples(*store_, encoder_, pairs, inputs.data(), cells).ok());
  // At t = 0 the expert is the mask centre: one of the four cells around the centre corner.
  const int r0 = cells[0] / 128, c0 = cells[0] % 128;
  EXPECT_TRUE((r0 == 15 || r0 == 16) && (c0 == 63 || c0 == 64)) << r0 << "," << c0;
  for (int c : cells) EXPECT_GE(c, 0);
  // The input is the 4 state channels of the slice's mask frame, nothing of the ego.
  for (std::size_t k : {std::size_t{0}, std::size_t{6}}) {
    std::vector<float> state(per);
    const FrenetAgentState centre = model::MaskCentreAt(store_->ego_now[0], 0.5 * static_cast<double>(k));
    ASSERT_TRUE(encoder_.EncodeState(centre, store_->others[0][k], store_->road(0), state.data()).ok());
    EXPECT_TRUE(std::equal(state.begin(), state.end(), inputs.begin() + static_cast<long>(k * per))) << "slice " << k;
  }
}

// A pose at a mask cell of slice k moving at the ego's current Frenet velocity gets the same
// free probability from Check (margin = logit - threshold) as that cell of DrivableArea's slice k.
TEST_F(LearningRealDataTest, DenseCheckAndDrivableAreaAgreeAtTheEgosVelocity) {
  auto oracle = model::MakeLearnedOracle(model_, "learned_dense", grid::GridConfig{});
  ASSERT_TRUE(oracle.ok()) << oracle.status().ToString();
  int compared = 0, distinct = 0;
  std::set<int> values;
  for (std::size_t d : {std::size_t{0}, std::size_t{7}}) {
    const Demonstration& demo = store_->demos[d];
    const RoadModel& road = store_->road(d);
    const FrenetAgentState now = store_->ego_now[d];
    auto mask = (*oracle)->DrivableArea(demo.scene, road);
    ASSERT_TRUE(mask.ok()) << mask.status().ToString();
    // (ds, dd) offsets from the mask centre, a quarter cell inside the target cell.
    const std::vector<std::pair<double, double>> offsets = {{0.25, -0.25}, {3.25, 1.75}, {-6.75, -3.25}, {12.25, 0.25}};
    std::vector<Trajectory> trajectories;
    std::vector<std::pair<std::size_t, int>> where;  // (slice, flat cell)
    for (std::size_t k = 0; k < 11; ++k) {
      const FrenetAgentState c = model::MaskCentreAt(now, 0.5 * static_cast<double>(k));
      for (const auto& [ds, dd] : offsets) {
        const double s = c.s_m + ds, lat = c.d_m + dd;
        const Vec2 xy = road.reference().ToCartesian({s, lat});
        const double yaw = road.reference().HeadingAt(s) + std::atan2(now.vd_mps, now.vs_mps);
        Trajectory tr;
        tr.points.push_back({0.5 * static_cast<double>(k), xy.x(), xy.y(), yaw, std::hypot(now.vs_mps, now.vd_mps)});
        trajectories.push_back(tr);
        const auto cell = model::MaskCellOf(GridSpec{}, c, s, lat);
        ASSERT_TRUE(cell.has_value());
        where.emplace_back(k, cell->first * 128 + cell->second);
      }
    }
    auto verdicts = (*oracle)->Check(demo.scene, road, trajectories, CheckOptions{false});
    ASSERT_TRUE(verdicts.ok()) << verdicts.status().ToString();
    for (std::size_t i = 0; i < trajectories.size(); ++i) {
      const TrajectoryVerdict& v = (*verdicts)[i];
      ASSERT_NE(v.reason, ViolationReason::kOutsideGrid) << i;
      const double from_check = 255.0 * (1.0 / (1.0 + std::exp(-v.margin)));
      const int from_mask = mask->slices[where[i].first].free_probability[static_cast<std::size_t>(where[i].second)];
      EXPECT_NEAR(from_check, from_mask, 0.51 + 1e-3) << "slice " << where[i].first << " cell " << where[i].second;
      values.insert(from_mask);
      ++compared;
    }
  }
  distinct = static_cast<int>(values.size());
  EXPECT_EQ(compared, 2 * 11 * 4);
  EXPECT_GT(distinct, 5) << "the comparison must cover different probabilities";
}

TEST_F(LearningRealDataTest, FewDenseStepsReduceTheLossOnRealGrids) {
  std::vector<int> demos;
  for (int i = 0; i < 8; ++i) demos.push_back(i);
  std::vector<LabelledPair> pairs = ExpertPairs(*store_, demos);
  pairs.resize(24);
  std::mt19937_64 rng(5);
  std::vector<LabelledPair> bad = ObviousConstrainedPairs(*store_, demos, 4, rng);
  ASSERT_GE(bad.size(), 8u);
  bad.resize(8);
  pairs.insert(pairs.end(), bad.begin(), bad.end());
  auto batch = MakeDenseBatch(*store_, encoder_, model_->metadata.dense, pairs);
  ASSERT_TRUE(batch.ok()) << batch.status().ToString();
  ASSERT_GE(batch->size(), 28);
  EXPECT_EQ(batch->inputs.size(1), 4);
  torch::optim::Adam opt(model_->dense->parameters(), torch::optim::AdamOptions(3e-3));
  const DenseLosses before = DenseEvaluate(model_->dense, *batch);
  for (int s = 0; s < 30; ++s) DenseStep(model_->dense, opt, *batch);
  const DenseLosses after = DenseEvaluate(model_->dense, *batch);
  EXPECT_LT(after.bce, 0.6 * before.bce) << "before " << before.bce << " after " << after.bce;
  EXPECT_GT(after.accuracy, 0.85);
  // The trained model's interpolated logits of the same pairs (DenseLogits, as Check computes
  // them) classify the batch as the training loss saw it.
  auto logits = DenseLogits(model_->dense, *store_, encoder_, pairs, 16);
  ASSERT_TRUE(logits.ok()) << logits.status().ToString();
  int right = 0, n = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (std::isnan((*logits)[i])) continue;
    ++n;
    right += ((*logits)[i] >= 0.0) == pairs[i].free;
  }
  EXPECT_EQ(n, batch->size());
  EXPECT_NEAR(static_cast<double>(right) / n, after.accuracy, 1.5 / n);
}

}  // namespace
}  // namespace curb::learning
