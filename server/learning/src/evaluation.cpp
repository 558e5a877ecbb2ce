#include "curb/learning/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <utility>

#include "curb/learning/demo_store.hpp"
#include "curb/learning/hindsight_oracle.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/model/model_metadata.hpp"
#include "curb/planner/unconstrained_oracle.hpp"

namespace curb::learning {
namespace {

using Clock = std::chrono::steady_clock;

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.4f", v);
  return buf;
}

// What every evaluation takes from the model directory: its metadata, its training config
// (planner, grid, demonstration cut) and the planner built from it.
struct EvalSetup {
  model::ModelMetadata metadata;
  TrainConfig train;
  FrenetPlanner planner;
};

Result<EvalSetup> LoadEvalSetup(const std::string& model_dir) {
  CURB_ASSIGN_OR_RETURN(model::ModelMetadata md, model::ReadModelMetadata(model_dir));
  CURB_ASSIGN_OR_RETURN(TrainConfig train, ParseTrainConfig(md.training_config, model_dir + "/model.yaml: training_config"));
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(train.planner));
  return EvalSetup{std::move(md), std::move(train), std::move(planner)};
}

}  // namespace

Result<EvalReport> RunEvaluation(const EvalOptions& options) {
  auto log = [&](const std::string& s) {
    if (options.log) {
      options.log(s);
    } else {
      std::printf("%s\n", s.c_str());
      std::fflush(stdout);
    }
  };
  CURB_ASSIGN_OR_RETURN(EvalSetup setup, LoadEvalSetup(options.model_dir));
  const TrainConfig& train = setup.train;
  const FrenetPlanner& planner = setup.planner;
  std::vector<std::pair<std::string, std::shared_ptr<ConstraintOracle>>> oracles;
  for (const char* variant : {"learned", "learned_dense"}) {
    CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> o,
                          model::LoadLearnedOracle(options.model_dir, variant, train.grid));
    oracles.emplace_back(variant, std::move(o));
  }
  CURB_ASSIGN_OR_RETURN(RuleBasedOracle rule, RuleBasedOracle::Create(options.rule_based));
  oracles.emplace_back("rule_based", std::make_unique<RuleBasedOracle>(std::move(rule)));
  oracles.emplace_back("unconstrained", std::make_unique<UnconstrainedOracle>());
  // The planner passes it each demonstration's scene, whose others carry their logged futures:
  // the same scene, road and metrics config the outcomes below are evaluated with.
  oracles.emplace_back("hindsight", std::make_unique<HindsightOracle>(train.planner.metrics));
  for (const auto& extra : options.extra_oracles) oracles.push_back(extra);

  DemonstrationConfig dc = MakeDemonstrationConfig(train);
  dc.frame_stride = options.frame_stride;
  EvalReport report;
  std::vector<MetricsAccumulator> acc(oracles.size() + 1);
  std::vector<MetricsAccumulator> acc_valid(oracles.size() + 1);
  std::vector<MetricsAccumulator> acc_consistent(oracles.size() + 1);
  std::vector<double> seconds(oracles.size() + 1, 0.0);
  // Per table, method (the last: human) and vehicle: the counts of the vehicle bootstrap.
  std::map<std::pair<std::string, std::int64_t>, std::size_t> vehicle_index;
  using VehicleTable = std::vector<std::vector<VehicleCounts>>;
  VehicleTable by_vehicle(oracles.size() + 1), by_vehicle_valid(oracles.size() + 1),
      by_vehicle_consistent(oracles.size() + 1);
  const auto count = [](VehicleTable& table, std::size_t method, std::size_t vehicle, const TrajectoryOutcome* o) {
    std::vector<VehicleCounts>& row = table[method];
    if (row.size() <= vehicle) row.resize(vehicle + 1);
    VehicleCounts& c = row[vehicle];
    ++c.n;
    if (!o) {
      ++c.no_solution;
      return;
    }
    c.collisions += o->collision ? 1 : 0;
    c.off_road += o->off_road ? 1 : 0;
  };
  const auto start = Clock::now();
  int total = 0;
  std::ofstream details;
  if (!options.details_csv_path.empty()) {
    details.open(options.details_csv_path);
    if (!details) return InvalidArgumentError(options.details_csv_path + ": cannot write the details CSV");
    details << "window,ego_id,frame,method,solved,collision,collision_time_s,collision_object_id,off_road,"
               "off_road_time_s,min_edge_clearance_m,start_off_road,start_collision,latest_violation_time_s\n";
  }
  for (const auto& path : options.data_paths) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(path));
    report.windows.push_back(rec.window_name);
    const std::vector<Demonstration> demos = BuildDemonstrations(rec, dc);
    for (const Demonstration& demo : demos) {
      if (options.max_demos > 0 && total >= options.max_demos) break;
      // Plan with every oracle first: a demonstration the planner cannot set up is skipped
      // for all methods alike.
      std::vector<Result<PlanResult>> plans;
      bool skip = false;
      for (std::size_t m = 0; m < oracles.size(); ++m) {
        const auto t0 = Clock::now();
        plans.push_back(planner.Plan(demo.scene, rec.road, *oracles[m].second));
        seconds[m] += std::chrono::duration<double>(Clock::now() - t0).count();
        if (!plans.back().ok()) {
          if (plans.back().status().code() != StatusCode::kFailedPrecondition &&
              plans.back().status().code() != StatusCode::kInvalidArgument) {
            return plans.back().status().WithContext(rec.window_name + " vehicle " + std::to_string(demo.ego_id) +
                                                     " frame " + std::to_string(demo.frame) + ": " +
                                                     oracles[m].first);
          }
          if (report.skipped == 0) report.first_skip_reason = plans.back().status().ToString();
          skip = true;
          break;
        }
      }
      if (skip) {
        ++report.skipped;
        continue;
      }
      CURB_ASSIGN_OR_RETURN(TrajectoryOutcome human,
                            EvaluateOutcome(demo.expert, demo.scene, rec.road, train.planner.metrics));
      const bool start_off_road = human.off_road && human.off_road_index == 0;
      const bool start_collision = human.collision && human.collision_index == 0;
      report.start_off_road += start_off_road ? 1 : 0;
      report.start_collision += start_collision ? 1 : 0;
      const bool valid_start = !start_off_road && !start_collision;
      if (valid_start) {
        report.future_off_road += human.off_road ? 1 : 0;
        report.future_collision += human.collision ? 1 : 0;
      }
      const bool consistent = valid_start && !human.off_road && !human.collision;
      const std::size_t vehicle =
          vehicle_index.emplace(std::make_pair(rec.window_name, demo.ego_id), vehicle_index.size()).first->second;
      const auto count_all = [&](std::size_t method, const TrajectoryOutcome* o) {
        count(by_vehicle, method, vehicle, o);
        if (valid_start) count(by_vehicle_valid, method, vehicle, o);
        if (consistent) count(by_vehicle_consistent, method, vehicle, o);
      };
      const auto write_row = [&](const std::string& method, const TrajectoryOutcome* o, const PlanResult* plan) {
        if (!details.is_open()) return;
        double latest_violation_s = -1.0;  // latest first violation among the candidates
        if (plan) {
          for (const TrajectoryVerdict& v : plan->verdicts) {
            if (!v.is_valid) latest_violation_s = std::max(latest_violation_s, v.first_violation_time_s);
          }
        }
        details << rec.window_name << ',' << demo.ego_id << ',' << demo.frame << ',' << method << ',' << (o ? 1 : 0)
                << ',' << (o && o->collision ? 1 : 0) << ',' << (o && o->collision ? o->collision_time_s : 0.0)
                << ',' << (o && o->collision ? o->collision_object_id : 0) << ',' << (o && o->off_road ? 1 : 0)
                << ',' << (o && o->off_road ? o->off_road_time_s : 0.0) << ',' << (o ? o->min_edge_clearance_m : 0.0)
                << ',' << (start_off_road ? 1 : 0) << ',' << (start_collision ? 1 : 0) << ',' << latest_violation_s
                << '\n';
      };
      for (std::size_t m = 0; m < oracles.size(); ++m) {
        const PlanResult& plan = *plans[m];
        if (!plan.has_solution) {
          acc[m].AddNoSolution();
          if (valid_start) acc_valid[m].AddNoSolution();
          if (consistent) acc_consistent[m].AddNoSolution();
          write_row(oracles[m].first, nullptr, &plan);
          count_all(m, nullptr);
          continue;
        }
        const Trajectory& tr = plan.chosen().trajectory;
        CURB_ASSIGN_OR_RETURN(TrajectoryOutcome outcome, EvaluateOutcome(tr, demo.scene, rec.road, train.planner.metrics));
        auto errors = ComputeDisplacementErrors(tr, demo.expert);
        acc[m].AddSolved(outcome, errors.ok() ? std::optional(*errors) : std::nullopt);
        if (valid_start) acc_valid[m].AddSolved(outcome, errors.ok() ? std::optional(*errors) : std::nullopt);
        if (consistent) acc_consistent[m].AddSolved(outcome, errors.ok() ? std::optional(*errors) : std::nullopt);
        write_row(oracles[m].first, &outcome, &plan);
        count_all(m, &outcome);
      }
      auto errors = ComputeDisplacementErrors(demo.expert, demo.expert);
      acc.back().AddSolved(human, errors.ok() ? std::optional(*errors) : std::nullopt);
      if (valid_start) acc_valid.back().AddSolved(human, errors.ok() ? std::optional(*errors) : std::nullopt);
      if (consistent) acc_consistent.back().AddSolved(human, errors.ok() ? std::optional(*errors) : std::nullopt);
      write_row("human", &human, nullptr);
      count_all(oracles.size(), &human);
      ++total;
      if (total % 200 == 0) {
        const double el = std::chrono::duration<double>(Clock::now() - start).count();
        log("[eval] " + std::to_string(total) + " demonstrations (" + rec.window_name + "), " + Num(total / el) +
            " per s");
      }
    }
  }
  report.demonstrations = total;
  for (std::size_t m = 0; m < oracles.size(); ++m) {
    report.methods.push_back({oracles[m].first, acc[m].Summary(), seconds[m], 0, {}});
    report.methods_valid_start.push_back({oracles[m].first, acc_valid[m].Summary(), seconds[m], 0, {}});
    report.methods_consistent.push_back({oracles[m].first, acc_consistent[m].Summary(), seconds[m], 0, {}});
  }
  report.methods.push_back({"human", acc.back().Summary(), 0.0, 0, {}});
  report.methods_valid_start.push_back({"human", acc_valid.back().Summary(), 0.0, 0, {}});
  report.methods_consistent.push_back({"human", acc_consistent.back().Summary(), 0.0, 0, {}});
  const auto add_intervals = [](std::vector<MethodResult>& rows, const VehicleTable& table) {
    for (std::size_t m = 0; m < rows.size(); ++m) {
      std::vector<VehicleCounts> present;
      for (const VehicleCounts& c : table[m]) {
        if (c.n > 0) present.push_back(c);
      }
      rows[m].vehicles = static_cast<int>(present.size());
      rows[m].ci95 = VehicleBootstrapIntervals(present, kEvalBootstrapResamples, kEvalBootstrapSeed);
    }
  };
  add_intervals(report.methods, by_vehicle);
  add_intervals(report.methods_valid_start, by_vehicle_valid);
  add_intervals(report.methods_consistent, by_vehicle_consistent);
  return report;
}

Result<std::string> RunThresholdSweep(const EvalOptions& options, std::span<const double> thresholds) {
  CURB_ASSIGN_OR_RETURN(EvalSetup setup, LoadEvalSetup(options.model_dir));
  const model::ModelMetadata& md = setup.metadata;
  const TrainConfig& train = setup.train;
  DemonstrationConfig dc = MakeDemonstrationConfig(train);
  dc.frame_stride = options.frame_stride;
  std::vector<Recording> recordings;
  std::vector<std::vector<Demonstration>> demos;
  for (const auto& path : options.data_paths) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(path));
    recordings.push_back(std::move(rec));
  }
  std::vector<SweepInstance> instances;
  for (const Recording& rec : recordings) demos.push_back(BuildDemonstrations(rec, dc));
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    for (const Demonstration& d : demos[r]) {
      if (options.max_demos > 0 && static_cast<int>(instances.size()) >= options.max_demos) break;
      instances.push_back({&d.scene, &recordings[r].road});
    }
  }
  std::string out;
  for (const char* variant : {"learned", "learned_dense"}) {
    CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> oracle,
                          model::LoadLearnedOracle(options.model_dir, variant, train.grid));
    const double own = std::string(variant) == "learned" ? md.free_logit_threshold : md.dense_free_logit_threshold;
    CURB_ASSIGN_OR_RETURN(std::vector<ThresholdRates> rates,
                          SweepFreeLogitThreshold(setup.planner, *oracle, own, instances, thresholds, train.planner.metrics));
    char line[300];
    std::snprintf(line, sizeof(line), "\n%s: model threshold %.3f, best of the sweep (planner_calibration_max_collision_pct of its training config) %.3f (%zu demonstrations)\n\n",
                  variant, own, BestThreshold(rates, train.constraint.planner_calibration_max_collision_pct),
                  instances.size());
    out += line + ThresholdSweepMarkdown(variant, rates);
  }
  return out;
}

namespace {

std::string MethodsMarkdown(const std::vector<MethodResult>& methods) {
  std::ostringstream os;
  os << "| method | collision % [95 % CI] | off-road % [95 % CI] | no solution % [95 % CI] | ADE m | FDE m | n | "
        "vehicles | planning s |\n";
  os << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& m : methods) {
    char buf[384];
    std::snprintf(buf, sizeof(buf),
                  "| %s | %.2f [%.2f, %.2f] | %.2f [%.2f, %.2f] | %.2f [%.2f, %.2f] | %.2f | %.2f | %d | %d | %.1f |\n",
                  m.name.c_str(), m.summary.collision_pct, m.ci95.collision.lo_pct, m.ci95.collision.hi_pct,
                  m.summary.offroad_pct, m.ci95.off_road.lo_pct, m.ci95.off_road.hi_pct, m.summary.no_solution_pct,
                  m.ci95.no_solution.lo_pct, m.ci95.no_solution.hi_pct, m.summary.ade_m, m.summary.fde_m,
                  m.summary.n, m.vehicles, m.seconds);
    os << buf;
  }
  os << "\n95 % CI: percentile bootstrap over vehicles (" << kEvalBootstrapResamples
     << " resamples, seed " << kEvalBootstrapSeed
     << "); a vehicle's demonstrations are consecutive frames of one drive and fail together.\n";
  return os.str();
}

std::string MethodsJson(const std::vector<MethodResult>& methods) {
  std::ostringstream os;
  os << "{";
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const auto& m = methods[i];
    os << (i ? ", " : "") << "\"" << m.name << "\": {\"collision_pct\": " << Num(m.summary.collision_pct)
       << ", \"offroad_pct\": " << Num(m.summary.offroad_pct) << ", \"no_solution_pct\": "
       << Num(m.summary.no_solution_pct) << ", \"ade_m\": " << Num(m.summary.ade_m) << ", \"fde_m\": "
       << Num(m.summary.fde_m) << ", \"n\": " << m.summary.n << ", \"vehicles\": " << m.vehicles
       << ", \"ci95\": {\"collision_pct\": [" << Num(m.ci95.collision.lo_pct) << ", " << Num(m.ci95.collision.hi_pct)
       << "], \"offroad_pct\": [" << Num(m.ci95.off_road.lo_pct) << ", " << Num(m.ci95.off_road.hi_pct)
       << "], \"no_solution_pct\": [" << Num(m.ci95.no_solution.lo_pct) << ", " << Num(m.ci95.no_solution.hi_pct)
       << "]}}";
  }
  os << "}";
  return os.str();
}

}  // namespace

RateIntervals VehicleBootstrapIntervals(std::span<const VehicleCounts> vehicles, int resamples, std::uint64_t seed,
                                        double level) {
  RateIntervals out;
  if (vehicles.empty() || resamples < 1) return out;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, vehicles.size() - 1);
  std::vector<double> collision, off_road, no_solution;
  collision.reserve(static_cast<std::size_t>(resamples));
  off_road.reserve(static_cast<std::size_t>(resamples));
  no_solution.reserve(static_cast<std::size_t>(resamples));
  for (int b = 0; b < resamples; ++b) {
    VehicleCounts sum;
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      const VehicleCounts& c = vehicles[pick(rng)];
      sum.n += c.n;
      sum.collisions += c.collisions;
      sum.off_road += c.off_road;
      sum.no_solution += c.no_solution;
    }
    const double scale = sum.n > 0 ? 100.0 / sum.n : 0.0;
    collision.push_back(sum.collisions * scale);
    off_road.push_back(sum.off_road * scale);
    no_solution.push_back(sum.no_solution * scale);
  }
  const double tail = 0.5 * (1.0 - std::clamp(level, 0.0, 1.0));
  const auto interval = [&](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    const auto at = [&](double q) {
      return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
    };
    return RateInterval{at(tail), at(1.0 - tail)};
  };
  out.collision = interval(collision);
  out.off_road = interval(off_road);
  out.no_solution = interval(no_solution);
  return out;
}

const MethodResult* FindMethod(const std::vector<MethodResult>& methods, const std::string& name) {
  for (const MethodResult& m : methods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

std::string EvalMarkdown(const EvalReport& report) { return MethodsMarkdown(report.methods); }

std::string EvalValidStartMarkdown(const EvalReport& report) { return MethodsMarkdown(report.methods_valid_start); }

std::string EvalConsistentMarkdown(const EvalReport& report) { return MethodsMarkdown(report.methods_consistent); }

std::string EvalJson(const EvalReport& report) {
  std::ostringstream os;
  os << "{\"methods\": " << MethodsJson(report.methods) << ", \"valid_start\": {\"start_off_road\": "
     << report.start_off_road << ", \"start_collision\": " << report.start_collision
     << ", \"methods\": " << MethodsJson(report.methods_valid_start) << "}, \"consistent\": {\"future_off_road\": "
     << report.future_off_road << ", \"future_collision\": " << report.future_collision
     << ", \"methods\": " << MethodsJson(report.methods_consistent) << "}}\n";
  return os.str();
}

}  // namespace curb::learning
