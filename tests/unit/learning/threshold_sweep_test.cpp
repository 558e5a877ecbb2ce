// The planner's threshold sweeps (strict and fallback) against planning with each threshold, and the fallback rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/model/networks.hpp"
#include "curb/planner/frenet_planner.hpp"

namespace curb {
namespace {

// The planner's rates over `instances` with `oracle`, planned one by one; adds to
// `relaxed_solutions` (when given) the plans the relaxed check solved.
EvalSummary Replanned(const FrenetPlanner& planner, ConstraintOracle& oracle,
                      const std::vector<learning::SweepInstance>& instances, int* relaxed_solutions = nullptr) {
  MetricsAccumulator acc;
  for (const auto& in : instances) {
    auto plan = planner.Plan(*in.scene, *in.road, oracle);
    EXPECT_TRUE(plan.ok()) << plan.status().ToString();
    if (!plan.ok()) continue;
    if (relaxed_solutions) *relaxed_solutions += plan->relaxed_check && plan->has_solution;
    if (!plan->has_solution) {
      acc.AddNoSolution();
      continue;
    }
    auto o = EvaluateOutcome(plan->chosen().trajectory, *in.scene, *in.road, MetricsConfig{});
    EXPECT_TRUE(o.ok());
    if (o.ok()) acc.AddSolved(*o, std::nullopt);
  }
  return acc.Summary();
}

// 16 demonstrations of window 27 (every 20th frame) and the shipped model, loaded afresh
// for each test (the tests change its thresholds).
class ThresholdSweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto loaded = LoadRecording(std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_27.csv");
    ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
    rec.emplace(std::move(loaded).value());
    DemonstrationConfig dc;
    dc.frame_stride = 20;
    demos = BuildDemonstrations(*rec, dc);
    ASSERT_GE(demos.size(), 10u);
    for (std::size_t i = 0; i < demos.size() && i < 16; ++i) instances.push_back({&demos[i].scene, &rec->road});
    auto m = model::LoadModelDirectory(std::string(CURB_SOURCE_DIR) + "/models/default",
                                       model::ExpectedInputsFor(grid));
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    loaded_model = *m;
  }
  std::optional<Recording> rec;
  std::vector<Demonstration> demos;
  std::vector<learning::SweepInstance> instances;
  const grid::GridConfig grid;
  std::optional<std::shared_ptr<model::LearnedModel>> loaded_model;
};

// The sweep must give, at every threshold, exactly what the planner gets from a model whose
// threshold is that value.
TEST_F(ThresholdSweepTest, EachThresholdMatchesPlanningWithThatThreshold) {
  auto planner = FrenetPlanner::Create(PlannerConfig{});
  ASSERT_TRUE(planner.ok());
  const std::vector<double> thresholds = {-3.0, 0.0, 2.0};
  auto oracle = model::MakeLearnedOracle(*loaded_model, "learned", grid);
  ASSERT_TRUE(oracle.ok());
  auto rates = learning::SweepFreeLogitThreshold(*planner, **oracle, (*loaded_model)->metadata.free_logit_threshold,
                                                 instances, thresholds, MetricsConfig{});
  ASSERT_TRUE(rates.ok()) << rates.status().ToString();
  ASSERT_EQ(rates->size(), 3u);
  int previous_no_solution = -1;
  for (std::size_t k = 0; k < thresholds.size(); ++k) {
    (*loaded_model)->metadata.free_logit_threshold = thresholds[k];
    (*loaded_model)->metadata.fallback_free_logit_threshold = thresholds[k];  // no relaxation
    auto at = model::MakeLearnedOracle(*loaded_model, "learned", grid);
    ASSERT_TRUE(at.ok());
    const EvalSummary want = Replanned(*planner, **at, instances);
    const EvalSummary& got = (*rates)[k].summary;
    EXPECT_EQ(got.n, want.n) << thresholds[k];
    EXPECT_EQ(got.num_no_solution, want.num_no_solution) << thresholds[k];
    EXPECT_EQ(got.num_collisions, want.num_collisions) << thresholds[k];
    EXPECT_EQ(got.num_off_road, want.num_off_road) << thresholds[k];
    EXPECT_GE(got.num_no_solution, previous_no_solution) << "a stricter threshold never adds solutions";
    previous_no_solution = got.num_no_solution;
  }
  // Safety first: the chosen threshold has the fewest off-road + no-solution among those within
  // the collision cap (the largest collision rate of the sweep always admits some).
  double cap = 0.0;
  for (const auto& r : *rates) cap = std::max(cap, r.summary.collision_pct);
  const double best = learning::BestThreshold(*rates, cap);
  const auto rest = [](const learning::ThresholdRates& r) { return r.summary.offroad_pct + r.summary.no_solution_pct; };
  const auto chosen = std::find_if(rates->begin(), rates->end(), [&](const auto& r) { return r.threshold == best; });
  ASSERT_NE(chosen, rates->end());
  for (const auto& r : *rates) EXPECT_LE(rest(*chosen), rest(r)) << r.threshold;
  // A cap below every rate: the fewest collisions of the sweep, then the fewest off-road +
  // no-solution among those.
  const double fallback = learning::BestThreshold(*rates, -1.0);
  double fewest = std::numeric_limits<double>::infinity();
  for (const auto& r : *rates) fewest = std::min(fewest, r.summary.collision_pct);
  const auto pick = std::find_if(rates->begin(), rates->end(), [&](const auto& r) { return r.threshold == fallback; });
  ASSERT_NE(pick, rates->end());
  EXPECT_DOUBLE_EQ(pick->summary.collision_pct, fewest);
  for (const auto& r : *rates) {
    if (r.summary.collision_pct == fewest) {
      EXPECT_LE(rest(*pick), rest(r)) << r.threshold;
    }
  }
}

// The fallback sweep must give, at every fallback threshold, exactly what the planner with
// relaxed_fallback gets from a model with that strict and fallback threshold.
TEST_F(ThresholdSweepTest, EachFallbackThresholdMatchesPlanningWithTheRelaxedCheck) {
  PlannerConfig pc;
  ASSERT_TRUE(pc.relaxed_fallback);
  auto planner = FrenetPlanner::Create(pc);
  ASSERT_TRUE(planner.ok());
  const double strict = 3.0;  // strict enough that some demonstrations need the relaxed check
  const std::vector<double> fallbacks = {-4.0, -1.0, 1.0, strict};
  auto oracle = model::MakeLearnedOracle(*loaded_model, "learned", grid);
  ASSERT_TRUE(oracle.ok());
  auto rates = learning::SweepFallbackThreshold(*planner, **oracle, (*loaded_model)->metadata.free_logit_threshold,
                                                instances, strict, fallbacks, MetricsConfig{});
  ASSERT_TRUE(rates.ok()) << rates.status().ToString();
  ASSERT_EQ(rates->size(), fallbacks.size());
  int relaxed_plans = 0;
  int previous_no_solution = 0;
  for (std::size_t k = 0; k < fallbacks.size(); ++k) {
    (*loaded_model)->metadata.free_logit_threshold = strict;
    (*loaded_model)->metadata.fallback_free_logit_threshold = fallbacks[k];
    auto at = model::MakeLearnedOracle(*loaded_model, "learned", grid);
    ASSERT_TRUE(at.ok());
    const EvalSummary want = Replanned(*planner, **at, instances, &relaxed_plans);
    const EvalSummary& got = (*rates)[k].summary;
    EXPECT_EQ(got.n, want.n) << fallbacks[k];
    EXPECT_EQ(got.num_no_solution, want.num_no_solution) << fallbacks[k];
    EXPECT_EQ(got.num_collisions, want.num_collisions) << fallbacks[k];
    EXPECT_EQ(got.num_off_road, want.num_off_road) << fallbacks[k];
    if (k > 0) {
      EXPECT_GE(got.num_no_solution, previous_no_solution) << "a higher fallback never adds solutions";
    }
    previous_no_solution = got.num_no_solution;
  }
  EXPECT_GT(relaxed_plans, 0) << "no demonstration needed the relaxed check: the test proves nothing";
  // At the strict threshold itself the fallback sweep is the strict sweep.
  const std::vector<double> one = {strict};
  auto strict_rates = learning::SweepFreeLogitThreshold(*planner, **oracle, (*loaded_model)->metadata.free_logit_threshold,
                                                        instances, one, MetricsConfig{});
  ASSERT_TRUE(strict_rates.ok());
  EXPECT_EQ((*strict_rates)[0].summary.num_no_solution, rates->back().summary.num_no_solution);
  EXPECT_EQ((*strict_rates)[0].summary.num_collisions, rates->back().summary.num_collisions);
  // A fallback above the strict threshold is refused.
  const std::vector<double> above = {strict + 1.0};
  EXPECT_EQ(learning::SweepFallbackThreshold(*planner, **oracle, 0.0, instances, strict, above, MetricsConfig{})
                .status()
                .code(),
            StatusCode::kInvalidArgument);
}

// BestFallbackThreshold: the fewest off-road + no-solution within the collision allowance over
// the strict threshold's own rate; ties go to the higher threshold; nothing better: the strict one.
TEST(FallbackThresholdRuleTest, KeepsTheCollisionAllowance) {
  const auto rates_at = [](double t, double c, double o, double ns) {
    learning::ThresholdRates r;
    r.threshold = t;
    r.summary.collision_pct = c;
    r.summary.offroad_pct = o;
    r.summary.no_solution_pct = ns;
    return r;
  };
  const std::vector<learning::ThresholdRates> rates = {
      rates_at(-3.0, 1.00, 0.0, 0.5), rates_at(-2.0, 0.40, 0.1, 1.0), rates_at(-1.0, 0.40, 0.0, 1.1),
      rates_at(0.0, 0.30, 0.0, 2.0), rates_at(1.0, 0.20, 0.0, 4.0)};
  EXPECT_DOUBLE_EQ(learning::BestFallbackThreshold(rates, 1.0, 0.25), -1.0);  // -2 and -1 tie at 1.1
  EXPECT_DOUBLE_EQ(learning::BestFallbackThreshold(rates, 1.0, 1.0), -3.0);
  EXPECT_DOUBLE_EQ(learning::BestFallbackThreshold(rates, 1.0, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(learning::BestFallbackThreshold(rates, 0.0, 0.15), -1.0);  // 1.0 is above the strict one
  EXPECT_DOUBLE_EQ(learning::BestFallbackThreshold(rates, 0.5, 10.0), 0.5);  // no entry for the strict one
}

}  // namespace
}  // namespace curb
