// Planner benchmark: per scene of a real NGSIM window, the time to generate the 91
// candidates (and, as the baseline of the same run, the paper's d(t)-only candidates without
// the low-speed mode), to check them with the rule-based oracle (one Check call), to compute its
// drivable area (11 slices of 32 x 128) and to plan, in thread CPU time. Prints numbers;
// not a test.
//
// usage: curb_bench_planner [WINDOW.csv|WINDOW.xml] [--max-scenes N]
#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/planner/unconstrained_oracle.hpp"

namespace {

// CPU time of this thread: the machine is shared, wall time would count other processes.
struct Clock {
  using time_point = double;
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
  }
};

double MicrosSince(double start_us) { return Clock::now() - start_us; }

// Prints mean, p50, p99 and max of `us`; returns the p50 (0 when empty).
double PrintStats(const char* what, std::vector<double> us) {
  if (us.empty()) return 0.0;
  std::sort(us.begin(), us.end());
  double sum = 0.0;
  for (double v : us) sum += v;
  const auto at = [&](double q) { return us[std::min(us.size() - 1, static_cast<std::size_t>(q * us.size()))]; };
  std::printf("  %-34s mean %8.1f us   p50 %8.1f us   p99 %8.1f us   max %8.1f us\n", what, sum / us.size(), at(0.5),
              at(0.99), us.back());
  return at(0.5);
}

int Fail(const curb::Status& status) {
  std::fprintf(stderr, "curb_bench_planner: %s\n", status.ToString().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string path = std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_02.csv";
  std::size_t max_scenes = 400;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--max-scenes" && i + 1 < argc) {
      max_scenes = static_cast<std::size_t>(std::max(1, std::atoi(argv[++i])));
    } else if (!arg.empty() && arg[0] != '-') {
      path = arg;
    } else {
      std::fprintf(stderr, "usage: curb_bench_planner [WINDOW.csv|WINDOW.xml] [--max-scenes N]\n");
      return 2;
    }
  }
  const std::string config_dir = std::string(CURB_SOURCE_DIR) + "/config/";
  curb::Result<curb::PlannerConfig> planner_config = curb::LoadPlannerConfig(config_dir + "planner.yaml");
  if (!planner_config.ok()) return Fail(planner_config.status());
  curb::Result<curb::RuleBasedConfig> rule_config = curb::LoadRuleBasedConfig(config_dir + "rule_based.yaml");
  if (!rule_config.ok()) return Fail(rule_config.status());
  curb::Result<curb::FrenetPlanner> planner = curb::FrenetPlanner::Create(*planner_config);
  if (!planner.ok()) return Fail(planner.status());
  // Baseline of the same run: the paper's planner, d(t) for every candidate (no low-speed mode).
  curb::PlannerConfig paper_config = *planner_config;
  paper_config.low_speed_threshold_mps = 0.0;
  curb::Result<curb::FrenetPlanner> paper_planner = curb::FrenetPlanner::Create(paper_config);
  if (!paper_planner.ok()) return Fail(paper_planner.status());
  curb::Result<curb::RuleBasedOracle> rules = curb::RuleBasedOracle::Create(*rule_config);
  if (!rules.ok()) return Fail(rules.status());
  curb::UnconstrainedOracle free_oracle;

  curb::Result<curb::Recording> recording = curb::LoadRecording(path);
  if (!recording.ok()) return Fail(recording.status());
  {
    // ToFrenet of the window's reference line (every pose of every check goes through it):
    // 200,000 seeded points from 10 m before its start to 10 m past its end, up to 25 m aside.
    const curb::ReferencePath& ref = recording->road.reference();
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> us(-10.0, ref.length_m() + 10.0);
    std::uniform_real_distribution<double> ud(-25.0, 25.0);
    std::vector<curb::Vec2> pts;
    for (int i = 0; i < 200000; ++i) pts.push_back(ref.ToCartesian({us(rng), ud(rng)}));
    const double t0 = Clock::now();
    double sum = 0.0;
    for (const curb::Vec2& p : pts) sum += ref.ToFrenet(p).s_m;
    std::printf("ToFrenet on the %.0f m reference line: %.3f us per call over %zu points (checksum %.0f)\n",
                ref.length_m(), MicrosSince(t0) / static_cast<double>(pts.size()), pts.size(), sum);
  }
  curb::DemonstrationConfig demo_config;
  std::vector<curb::Demonstration> demos = curb::BuildDemonstrations(*recording, demo_config);
  if (demos.empty()) return Fail(curb::NotFoundError(path + ": no demonstrations"));
  // Spread the scenes over the whole window when capping their number.
  std::vector<const curb::Demonstration*> scenes;
  const std::size_t stride = std::max<std::size_t>(1, demos.size() / max_scenes);
  for (std::size_t i = 0; i < demos.size() && scenes.size() < max_scenes; i += stride) scenes.push_back(&demos[i]);

  std::vector<double> candidates_us, paper_candidates_us, check_us, area_us, plan_rules_us, plan_free_us;
  std::size_t objects = 0, solved = 0, low_speed = 0;
  for (int pass = 0; pass < 2; ++pass) {  // pass 0 warms caches and the allocator
    const bool record = pass == 1;
    for (const curb::Demonstration* demo : scenes) {
      const curb::Scene& scene = demo->scene;
      const curb::RoadModel& road = recording->road;
      auto t0 = Clock::now();
      curb::Result<std::vector<curb::Candidate>> candidates = planner->Candidates(scene, road);
      const double t_candidates = MicrosSince(t0);
      if (!candidates.ok()) return Fail(candidates.status());
      t0 = Clock::now();
      curb::Result<std::vector<curb::Candidate>> paper_candidates = paper_planner->Candidates(scene, road);
      const double t_paper_candidates = MicrosSince(t0);
      if (!paper_candidates.ok()) return Fail(paper_candidates.status());
      std::vector<curb::Trajectory> trajectories;
      for (const curb::Candidate& c : *candidates) trajectories.push_back(c.trajectory);
      t0 = Clock::now();
      curb::Result<std::vector<curb::TrajectoryVerdict>> verdicts = rules->Check(scene, road, trajectories, {});
      const double t_check = MicrosSince(t0);
      if (!verdicts.ok()) return Fail(verdicts.status());
      t0 = Clock::now();
      curb::Result<curb::DrivableMask> mask = rules->DrivableArea(scene, road);
      const double t_area = MicrosSince(t0);
      if (!mask.ok()) return Fail(mask.status());
      t0 = Clock::now();
      curb::Result<curb::PlanResult> plan = planner->Plan(scene, road, *rules);
      const double t_plan_rules = MicrosSince(t0);
      if (!plan.ok()) return Fail(plan.status());
      t0 = Clock::now();
      curb::Result<curb::PlanResult> plan_free = planner->Plan(scene, road, free_oracle);
      const double t_plan_free = MicrosSince(t0);
      if (!plan_free.ok()) return Fail(plan_free.status());
      if (!record) continue;
      candidates_us.push_back(t_candidates);
      paper_candidates_us.push_back(t_paper_candidates);
      for (const curb::Candidate& c : *candidates) low_speed += c.lateral_in_arc_length ? 1 : 0;
      check_us.push_back(t_check);
      area_us.push_back(t_area);
      plan_rules_us.push_back(t_plan_rules);
      plan_free_us.push_back(t_plan_free);
      objects += scene.objects.size();
      solved += plan->has_solution ? 1 : 0;
    }
  }
  std::printf("curb_bench_planner: %s\n", path.c_str());
  std::printf("  %zu scenes (of %zu demonstrations), %.1f others per scene, %zu candidates per scene\n",
              scenes.size(), demos.size(), static_cast<double>(objects) / scenes.size(),
              static_cast<std::size_t>(planner_config->num_lateral_targets * planner_config->num_speed_targets));
  const double candidates_p50_us = PrintStats("Candidates (91 trajectories)", candidates_us);
  const double paper_p50_us = PrintStats("Candidates, paper's d(t) for all", paper_candidates_us);
  std::printf("  low-speed candidates: %.1f per scene; Candidates / paper's (p50): %.2f\n",
              static_cast<double>(low_speed) / scenes.size(), candidates_p50_us / paper_p50_us);
  PrintStats("RuleBasedOracle::Check (91)", check_us);
  PrintStats("RuleBasedOracle::DrivableArea", area_us);
  PrintStats("Plan with rule-based oracle", plan_rules_us);
  PrintStats("Plan with unconstrained oracle", plan_free_us);
  std::printf("  rule-based plans with a solution: %zu of %zu (%.1f%%)\n", solved, scenes.size(),
              100.0 * solved / scenes.size());
  return 0;
}
