// The planner on real NGSIM data: every demonstration of one bundled window, planned with
// the unconstrained and the rule-based oracle, evaluated against the replayed log.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/planner/unconstrained_oracle.hpp"

namespace curb {
namespace {

const std::string kSource = CURB_SOURCE_DIR;

void PrintSummary(const char* name, const EvalSummary& s) {
  std::printf("  %-14s n=%d collision %.1f%%  off-road %.1f%%  no solution %.1f%%  ADE %.2f m  FDE %.2f m\n", name,
              s.n, s.collision_pct, s.offroad_pct, s.no_solution_pct, s.ade_m, s.fde_m);
}

TEST(PlannerRealDataTest, RuleBasedOracleCollidesFarLessThanUnconstrained) {
  const std::string path = kSource + "/data/ngsim/us101_crwin_02.csv";
  Result<Recording> recording = LoadRecording(path);
  ASSERT_TRUE(recording.ok()) << recording.status().ToString();
  const std::vector<Demonstration> demos = BuildDemonstrations(*recording, DemonstrationConfig{});
  ASSERT_GT(demos.size(), 100u) << path;

  Result<PlannerConfig> planner_config = LoadPlannerConfig(kSource + "/config/planner.yaml");
  Result<RuleBasedConfig> rule_config = LoadRuleBasedConfig(kSource + "/config/rule_based.yaml");
  ASSERT_TRUE(planner_config.ok() && rule_config.ok());
  Result<FrenetPlanner> planner = FrenetPlanner::Create(*planner_config);
  Result<RuleBasedOracle> rules = RuleBasedOracle::Create(*rule_config);
  ASSERT_TRUE(planner.ok() && rules.ok());
  UnconstrainedOracle free_oracle;

  MetricsAccumulator free_metrics, rule_metrics, human_metrics;
  for (const Demonstration& demo : demos) {
    const RoadModel& road = recording->road;
    // The human's own trajectory, for reference (NGSIM boxes are noisy: a few overlaps).
    Result<TrajectoryOutcome> human = EvaluateOutcome(demo.expert, demo.scene, road, planner_config->metrics);
    ASSERT_TRUE(human.ok()) << human.status().ToString();
    human_metrics.AddSolved(*human, std::nullopt);
    for (auto [oracle, metrics] : {std::pair<ConstraintOracle*, MetricsAccumulator*>{&free_oracle, &free_metrics},
                                   {&*rules, &rule_metrics}}) {
      Result<PlanResult> plan = planner->Plan(demo.scene, road, *oracle);
      ASSERT_TRUE(plan.ok()) << demo.ego_id << "@" << demo.frame << ": " << plan.status().ToString();
      if (!plan->has_solution) {
        metrics->AddNoSolution();
        continue;
      }
      Result<TrajectoryOutcome> outcome =
          EvaluateOutcome(plan->chosen().trajectory, demo.scene, road, planner_config->metrics);
      ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
      Result<DisplacementErrors> errors = ComputeDisplacementErrors(plan->chosen().trajectory, demo.expert);
      ASSERT_TRUE(errors.ok()) << errors.status().ToString();
      metrics->AddSolved(*outcome, *errors);
    }
  }
  const EvalSummary free_summary = free_metrics.Summary();
  const EvalSummary rule_summary = rule_metrics.Summary();
  std::printf("%s: %zu demonstrations\n", path.c_str(), demos.size());
  const EvalSummary human_summary = human_metrics.Summary();
  std::printf("  %-14s n=%d collision %.1f%%  off-road %.1f%%\n", "human", human_summary.n,
              human_summary.collision_pct, human_summary.offroad_pct);
  PrintSummary("unconstrained", free_summary);
  PrintSummary("rule_based", rule_summary);

  // Driving at the speed limit in the ego lane hits the traffic of a congested freeway often.
  EXPECT_GT(free_summary.collision_pct, 5.0);
  EXPECT_EQ(free_summary.no_solution_pct, 0.0);
  // The rules remove nearly all of it, and mostly still find a plan.
  EXPECT_LT(rule_summary.collision_pct, 0.2 * free_summary.collision_pct);
  EXPECT_LE(rule_summary.offroad_pct, free_summary.offroad_pct);
  EXPECT_LT(rule_summary.no_solution_pct, 10.0);
  // Plans that react to the traffic stay closer to what the human did.
  EXPECT_LT(rule_summary.ade_m, free_summary.ade_m);
}

// Window 15's vehicle 494 stands in the queue of lane 1 for the whole window, 0.77 m from the
// left road edge. The paper's time-based lateral profiles slide a standing ego sideways and
// turn its box across the lane, so no candidate was clean (the lane-keeping one left the road
// within 0.5 s); the low-speed mode keeps it in place, as the human stayed.
TEST(PlannerRealDataTest, StandingEgoInAQueueHasACleanCandidate) {
  const std::string path = kSource + "/data/ngsim/us101_crwin_15.csv";
  Result<Recording> recording = LoadRecording(path);
  ASSERT_TRUE(recording.ok()) << recording.status().ToString();
  const std::vector<Demonstration> demos = BuildDemonstrations(*recording, DemonstrationConfig{});
  const auto demo = std::find_if(demos.begin(), demos.end(),
                                 [](const Demonstration& d) { return d.ego_id == 494 && d.frame == 10; });
  ASSERT_NE(demo, demos.end());
  ASSERT_LT(demo->scene.ego.velocity_mps.norm(), 0.1);
  Result<PlannerConfig> shipped = LoadPlannerConfig(kSource + "/config/planner.yaml");
  ASSERT_TRUE(shipped.ok()) << shipped.status().ToString();
  PlannerConfig paper = *shipped;
  paper.low_speed_threshold_mps = 0.0;

  Result<TrajectoryOutcome> human = EvaluateOutcome(demo->expert, demo->scene, recording->road, shipped->metrics);
  ASSERT_TRUE(human.ok());
  EXPECT_FALSE(human->collision || human->off_road);

  const auto outcomes = [&](const PlannerConfig& config) {
    std::vector<TrajectoryOutcome> out;
    Result<FrenetPlanner> planner = FrenetPlanner::Create(config);
    EXPECT_TRUE(planner.ok());
    Result<std::vector<Candidate>> candidates = planner->Candidates(demo->scene, recording->road);
    EXPECT_TRUE(candidates.ok()) << candidates.status().ToString();
    for (const Candidate& c : *candidates) {
      Result<TrajectoryOutcome> o = EvaluateOutcome(PlannedFuture(c.trajectory), demo->scene, recording->road,
                                                    config.metrics);
      EXPECT_TRUE(o.ok()) << o.status().ToString();
      out.push_back(*o);
    }
    return out;
  };
  const std::vector<TrajectoryOutcome> with = outcomes(*shipped), without = outcomes(paper);
  ASSERT_EQ(with.size(), 91u);
  ASSERT_EQ(without.size(), 91u);
  // Without the low-speed mode no candidate is clean, and standing in the lane leaves the road.
  for (const TrajectoryOutcome& o : without) EXPECT_TRUE(o.collision || o.off_road);
  EXPECT_TRUE(without[3 * 13 + 0].off_road);
  EXPECT_LT(without[3 * 13 + 0].off_road_time_s, 0.5);
  // Standing still in the ego lane (target speed 0) is clean, as the logged future is.
  const TrajectoryOutcome& stand = with[3 * 13 + 0];
  EXPECT_FALSE(stand.collision);
  EXPECT_FALSE(stand.off_road);
  EXPECT_NEAR(stand.min_edge_clearance_m, human->min_edge_clearance_m, 0.05);
}


// Counts the trajectories it is asked about, then asks `inner`.
class CountingOracle final : public ConstraintOracle {
 public:
  explicit CountingOracle(ConstraintOracle& inner) : inner_(inner) {}
  std::string name() const override { return inner_.name(); }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                              const std::vector<Trajectory>& trajectories,
                                              const CheckOptions& options) override {
    checked += static_cast<long>(trajectories.size());
    ++calls;
    return inner_.Check(scene, road, trajectories, options);
  }
  Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) override {
    return inner_.DrivableArea(scene, road);
  }
  long checked = 0;
  long calls = 0;

 private:
  ConstraintOracle& inner_;
};

// check_batch_candidates: checking in order of cost and stopping at the first batch with an
// allowed candidate chooses what one check of all 91 chooses, on every demonstration of a real
// window, with fewer trajectories checked; the verdicts it has are the full check's.
TEST(PlannerRealDataTest, CheckingInCostOrderChoosesWhatOneCheckOfAllChooses) {
  Result<Recording> recording = LoadRecording(kSource + "/data/ngsim/us101_crwin_02.csv");
  ASSERT_TRUE(recording.ok()) << recording.status().ToString();
  DemonstrationConfig dc;
  dc.frame_stride = 4;
  const std::vector<Demonstration> demos = BuildDemonstrations(*recording, dc);
  ASSERT_GT(demos.size(), 50u);
  Result<PlannerConfig> planner_config = LoadPlannerConfig(kSource + "/config/planner.yaml");
  Result<RuleBasedConfig> rule_config = LoadRuleBasedConfig(kSource + "/config/rule_based.yaml");
  ASSERT_TRUE(planner_config.ok() && rule_config.ok());
  ASSERT_EQ(planner_config->check_batch_candidates, 0) << "config/planner.yaml checks every candidate at once";
  Result<RuleBasedOracle> rules = RuleBasedOracle::Create(*rule_config);
  ASSERT_TRUE(rules.ok());
  Result<FrenetPlanner> all = FrenetPlanner::Create(*planner_config);
  ASSERT_TRUE(all.ok());
  for (int batch : {1, 8, 13, 91}) {
    PlannerConfig c = *planner_config;
    c.check_batch_candidates = batch;
    Result<FrenetPlanner> batched = FrenetPlanner::Create(c);
    ASSERT_TRUE(batched.ok());
    CountingOracle counting_all(*rules), counting_batched(*rules);
    int solved = 0, unsolved = 0;
    for (const Demonstration& demo : demos) {
      Result<PlanResult> want = all->Plan(demo.scene, recording->road, counting_all);
      Result<PlanResult> got = batched->Plan(demo.scene, recording->road, counting_batched);
      ASSERT_TRUE(want.ok() && got.ok());
      ASSERT_EQ(got->chosen_index, want->chosen_index) << "batch " << batch << " " << demo.ego_id << "@" << demo.frame;
      EXPECT_EQ(got->relaxed_check, want->relaxed_check);
      ASSERT_EQ(got->checked.size(), want->verdicts.size());
      for (std::size_t i = 0; i < got->verdicts.size(); ++i) {
        EXPECT_TRUE(want->checked[i]);
        if (!got->checked[i]) {
          EXPECT_FALSE(got->verdicts[i].is_valid);
          EXPECT_GE(got->candidates[i].cost, got->chosen().cost) << "an unchecked candidate is never cheaper";
          continue;
        }
        EXPECT_EQ(got->verdicts[i].is_valid, want->verdicts[i].is_valid) << "candidate " << i;
        EXPECT_EQ(got->verdicts[i].first_violation_index, want->verdicts[i].first_violation_index) << "candidate " << i;
        EXPECT_EQ(got->verdicts[i].reason, want->verdicts[i].reason) << "candidate " << i;
      }
      (got->has_solution ? solved : unsolved) += 1;
    }
    EXPECT_GT(solved, 0);
    if (batch < 91) {
      EXPECT_LT(counting_batched.checked, counting_all.checked) << "batch " << batch;
    } else {
      EXPECT_EQ(counting_batched.checked, counting_all.checked);
    }
    std::printf("  batch %2d: %ld of %ld trajectories checked (%ld calls), %d solved, %d without solution\n", batch,
                counting_batched.checked, counting_all.checked, counting_batched.calls, solved, unsolved);
  }
}

}  // namespace
}  // namespace curb
