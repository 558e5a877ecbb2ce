#include "curb/learning/evaluation.hpp"

#include "curb/core/atomic_file.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/learning/eval_details_csv.hpp"
#include "curb/learning/hindsight_oracle.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/unconstrained_oracle.hpp"
#include "eval_common.hpp"

namespace curb::learning {
namespace {

using Clock = std::chrono::steady_clock;

// Per table, method and vehicle: the counts of the vehicle bootstrap.
using VehicleTable = std::vector<std::vector<VehicleCounts>>;

void CountVehicle(VehicleTable& table, std::size_t method, std::size_t vehicle, const EvalRow& row) {
  if (table.size() <= method) table.resize(method + 1);
  std::vector<VehicleCounts>& counts = table[method];
  if (counts.size() <= vehicle) counts.resize(vehicle + 1);
  VehicleCounts& c = counts[vehicle];
  ++c.n;
  if (!row.solved) {
    ++c.no_solution;
    return;
  }
  c.collisions += row.collision ? 1 : 0;
  c.off_road += row.off_road ? 1 : 0;
}

void AddIntervals(std::vector<MethodResult>& results, const VehicleTable& table) {
  for (std::size_t m = 0; m < results.size(); ++m) {
    std::vector<VehicleCounts> present;
    if (m < table.size()) {
      for (const VehicleCounts& c : table[m]) {
        if (c.n > 0) present.push_back(c);
      }
    }
    results[m].vehicles = static_cast<int>(present.size());
    results[m].ci95 = VehicleBootstrapIntervals(present, kEvalBootstrapResamples, kEvalBootstrapSeed);
  }
}

}  // namespace

Result<EvalReport> ReportFromRows(std::span<const EvalRow> rows, const std::map<std::string, double>& seconds) {
  EvalReport report;
  std::vector<std::string> methods;  // in order of first appearance, "human" last
  std::map<std::string, std::size_t> method_index;
  for (const EvalRow& r : rows) {
    if (r.method != "human" && method_index.emplace(r.method, methods.size()).second) methods.push_back(r.method);
  }
  method_index["human"] = methods.size();
  methods.push_back("human");
  std::vector<MetricsAccumulator> acc(methods.size()), acc_valid(methods.size()), acc_consistent(methods.size());
  VehicleTable by_vehicle, by_vehicle_valid, by_vehicle_consistent;
  // Vehicles numbered in (window, ego id) order, so that the bootstrap does not depend on the
  // order of the rows (of the files pooled).
  std::map<std::pair<std::string, std::int64_t>, std::size_t> vehicle_index;
  for (const EvalRow& r : rows) vehicle_index.emplace(std::make_pair(r.window, r.ego_id), 0);
  std::size_t next_vehicle = 0;
  for (auto& [key, index] : vehicle_index) index = next_vehicle++;
  std::set<std::tuple<std::string, std::int64_t, int>> seen;
  const bool has_hindsight = method_index.count("hindsight") > 0;
  std::vector<AvoidableFailures> avoidable(methods.size()), avoidable_valid(methods.size()),
      avoidable_consistent(methods.size());
  // A demonstration's rows are consecutive (every method, then human).
  for (std::size_t begin = 0; begin < rows.size();) {
    const EvalRow& first = rows[begin];
    std::size_t end = begin;
    const EvalRow* human = nullptr;
    std::set<std::string> methods_here;
    while (end < rows.size() && rows[end].window == first.window && rows[end].ego_id == first.ego_id &&
           rows[end].frame == first.frame) {
      if (!methods_here.insert(rows[end].method).second) {
        return InvalidArgumentError(first.window + " vehicle " + std::to_string(first.ego_id) + " frame " +
                                    std::to_string(first.frame) + ": method " + rows[end].method + " twice");
      }
      if (rows[end].method == "human") human = &rows[end];
      ++end;
    }
    const std::string demo_name =
        first.window + " vehicle " + std::to_string(first.ego_id) + " frame " + std::to_string(first.frame);
    if (!seen.emplace(first.window, first.ego_id, first.frame).second) {
      return InvalidArgumentError(demo_name + ": appears twice (the same window in two evaluations?)");
    }
    if (!human) return InvalidArgumentError(demo_name + ": no human row");
    const bool valid_start = !human->start_off_road && !human->start_collision;
    report.start_off_road += human->start_off_road ? 1 : 0;
    report.start_collision += human->start_collision ? 1 : 0;
    if (valid_start) {
      report.future_off_road += human->off_road ? 1 : 0;
      report.future_collision += human->collision ? 1 : 0;
    }
    const bool consistent = HumanRowIsConsistent(*human);
    const std::size_t vehicle = vehicle_index.at(std::make_pair(first.window, first.ego_id));
    bool clean_candidate = false;  // the hindsight row solved it without a failure
    for (std::size_t i = begin; i < end; ++i) {
      if (rows[i].method == "hindsight") clean_candidate = rows[i].solved && !rows[i].collision && !rows[i].off_road;
    }
    for (std::size_t i = begin; i < end; ++i) {
      const EvalRow& r = rows[i];
      const std::size_t m = method_index.at(r.method);
      const auto count_avoidable = [&](AvoidableFailures& a) {
        if (!clean_candidate) return;
        a.no_solution += r.solved ? 0 : 1;
        a.collisions += r.collision ? 1 : 0;
        a.off_road += r.off_road ? 1 : 0;
      };
      count_avoidable(avoidable[m]);
      if (valid_start) count_avoidable(avoidable_valid[m]);
      if (consistent) count_avoidable(avoidable_consistent[m]);
      const auto add = [&](MetricsAccumulator& a) {
        if (!r.solved) {
          a.AddNoSolution();
          return;
        }
        TrajectoryOutcome o;
        o.collision = r.collision;
        o.off_road = r.off_road;
        a.AddSolved(o, r.errors);
      };
      add(acc[m]);
      CountVehicle(by_vehicle, m, vehicle, r);
      if (valid_start) {
        add(acc_valid[m]);
        CountVehicle(by_vehicle_valid, m, vehicle, r);
      }
      if (consistent) {
        add(acc_consistent[m]);
        CountVehicle(by_vehicle_consistent, m, vehicle, r);
      }
    }
    if (std::find(report.windows.begin(), report.windows.end(), first.window) == report.windows.end()) {
      report.windows.push_back(first.window);
    }
    ++report.demonstrations;
    begin = end;
  }
  for (std::size_t m = 0; m < methods.size(); ++m) {
    const auto it = seconds.find(methods[m]);
    const double s = it == seconds.end() ? 0.0 : it->second;
    report.methods.push_back({methods[m], acc[m].Summary(), s, 0, {}, std::nullopt});
    report.methods_valid_start.push_back({methods[m], acc_valid[m].Summary(), s, 0, {}, std::nullopt});
    report.methods_consistent.push_back({methods[m], acc_consistent[m].Summary(), s, 0, {}, std::nullopt});
    if (has_hindsight) {
      report.methods.back().avoidable = avoidable[m];
      report.methods_valid_start.back().avoidable = avoidable_valid[m];
      report.methods_consistent.back().avoidable = avoidable_consistent[m];
    }
  }
  AddIntervals(report.methods, by_vehicle);
  AddIntervals(report.methods_valid_start, by_vehicle_valid);
  AddIntervals(report.methods_consistent, by_vehicle_consistent);
  return report;
}

Result<EvalReport> RunEvaluation(const EvalOptions& options) {
  const auto log = ProgressLog(options.log);
  CURB_ASSIGN_OR_RETURN(EvalSetup setup, LoadEvalSetup(options.model_dir));
  const TrainConfig& train = setup.train;
  const FrenetPlanner& planner = setup.planner;
  std::vector<std::pair<std::string, std::shared_ptr<ConstraintOracle>>> oracles;
  for (const model::LearnedVariant v : model::ModelVariants(setup.metadata)) {
    const char* variant = model::BackendName(v);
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
  // Its directory is tried first, so that an unwritable path fails before the run, not after it;
  // the CSV itself is written at the end, atomically (a killed run leaves the old file or none).
  if (!options.details_csv_path.empty()) {
    const std::string probe = TemporaryPathFor(options.details_csv_path);
    if (!std::ofstream(probe)) return InvalidArgumentError(options.details_csv_path + ": cannot write the details CSV");
    std::remove(probe.c_str());
  }
  std::vector<EvalRow> rows;
  std::map<std::string, double> seconds;
  std::vector<std::string> windows;
  int skipped = 0;
  std::string first_skip_reason;
  const auto start = Clock::now();
  int total = 0;
  for (const auto& path : options.data_paths) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(path));
    windows.push_back(rec.window_name);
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
        seconds[oracles[m].first] += std::chrono::duration<double>(Clock::now() - t0).count();
        if (!plans.back().ok()) {
          if (plans.back().status().code() != StatusCode::kFailedPrecondition &&
              plans.back().status().code() != StatusCode::kInvalidArgument) {
            return plans.back().status().WithContext(rec.window_name + " vehicle " + std::to_string(demo.ego_id) +
                                                     " frame " + std::to_string(demo.frame) + ": " +
                                                     oracles[m].first);
          }
          if (skipped == 0) first_skip_reason = plans.back().status().ToString();
          skip = true;
          break;
        }
      }
      if (skip) {
        ++skipped;
        continue;
      }
      CURB_ASSIGN_OR_RETURN(TrajectoryOutcome human,
                            EvaluateOutcome(demo.expert, demo.scene, rec.road, train.planner.metrics));
      const DemonstrationDataCheck data_check = CheckFromHumanOutcome(human);
      const bool start_off_road = data_check.start_off_road;
      const bool start_collision = data_check.start_collision;
      const auto add_row = [&](const std::string& method, const TrajectoryOutcome* o, const PlanResult* plan,
                               std::optional<DisplacementErrors> errors) {
        EvalRow row;
        row.window = rec.window_name;
        row.ego_id = demo.ego_id;
        row.frame = demo.frame;
        row.method = method;
        row.solved = o != nullptr;
        if (o) {
          row.collision = o->collision;
          row.collision_time_s = o->collision ? o->collision_time_s : 0.0;
          row.collision_object_id = o->collision ? o->collision_object_id : 0;
          row.off_road = o->off_road;
          row.off_road_time_s = o->off_road ? o->off_road_time_s : 0.0;
          row.min_edge_clearance_m = o->min_edge_clearance_m;
        }
        row.start_off_road = start_off_road;
        row.start_collision = start_collision;
        if (plan) {
          for (const TrajectoryVerdict& v : plan->verdicts) {
            if (!v.is_valid) row.latest_violation_time_s = std::max(row.latest_violation_time_s, v.first_violation_time_s);
          }
        }
        row.errors = errors;
        rows.push_back(std::move(row));
      };
      for (std::size_t m = 0; m < oracles.size(); ++m) {
        const PlanResult& plan = *plans[m];
        const std::string& name = oracles[m].first;
        // The paper's planner (one strict check) beside the learned ones: the same plan, except
        // no solution where the strict check allowed no candidate.
        const bool strict_row = train.planner.relaxed_fallback && model::ParseLearnedVariant(name).has_value();
        if (!plan.has_solution) {
          add_row(name, nullptr, &plan, std::nullopt);
          if (strict_row) add_row(name + "_strict", nullptr, &plan, std::nullopt);
          continue;
        }
        const Trajectory& tr = plan.chosen().trajectory;
        CURB_ASSIGN_OR_RETURN(TrajectoryOutcome outcome, EvaluateOutcome(tr, demo.scene, rec.road, train.planner.metrics));
        auto errors = ComputeDisplacementErrors(tr, demo.expert);
        const auto shown = errors.ok() ? std::optional(*errors) : std::nullopt;
        add_row(name, &outcome, &plan, shown);
        if (strict_row) {
          add_row(name + "_strict", plan.relaxed_check ? nullptr : &outcome, &plan,
                  plan.relaxed_check ? std::nullopt : shown);
        }
      }
      auto errors = ComputeDisplacementErrors(demo.expert, demo.expert);
      add_row("human", &human, nullptr, errors.ok() ? std::optional(*errors) : std::nullopt);
      ++total;
      if (total % 200 == 0) {
        const double el = std::chrono::duration<double>(Clock::now() - start).count();
        log("[eval] " + std::to_string(total) + " demonstrations (" + rec.window_name + "), " + Num(total / el) +
            " per s");
      }
    }
  }
  if (!options.details_csv_path.empty()) {
    std::ostringstream details;
    WriteEvalDetails(rows, details);
    CURB_RETURN_IF_ERROR(WriteFileAtomically(options.details_csv_path, details.str()));
  }
  CURB_ASSIGN_OR_RETURN(EvalReport report, ReportFromRows(rows, seconds));
  report.windows = windows;
  report.skipped = skipped;
  report.first_skip_reason = first_skip_reason;
  return report;
}

const MethodResult* FindMethod(const std::vector<MethodResult>& methods, const std::string& name) {
  for (const MethodResult& m : methods) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

}  // namespace curb::learning
