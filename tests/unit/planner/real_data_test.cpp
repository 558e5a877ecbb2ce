// The planner on real NGSIM data: every demonstration of one bundled window, planned with
// the unconstrained and the rule-based oracle, evaluated against the replayed log.
#include <gtest/gtest.h>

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

}  // namespace
}  // namespace curb
