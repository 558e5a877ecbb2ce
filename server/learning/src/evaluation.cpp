#include "curb/learning/evaluation.hpp"

#include "curb/core/atomic_file.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <tuple>
#include <random>
#include <sstream>
#include <utility>

#include "curb/learning/demo_store.hpp"
#include "curb/learning/hindsight_oracle.hpp"
#include "curb/learning/pipeline.hpp"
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

// `sink` when set, else a line on stdout (flushed: progress of long runs).
std::function<void(const std::string&)> ProgressLog(const std::function<void(const std::string&)>& sink) {
  if (sink) return sink;
  return [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
}

Result<EvalSetup> LoadEvalSetup(const std::string& model_dir) {
  CURB_ASSIGN_OR_RETURN(model::ModelMetadata md, model::ReadModelMetadata(model_dir));
  CURB_ASSIGN_OR_RETURN(TrainConfig train, ParseTrainConfig(md.training_config, model_dir + "/model.yaml: training_config"));
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(train.planner));
  return EvalSetup{std::move(md), std::move(train), std::move(planner)};
}

}  // namespace

namespace {

constexpr const char* kDetailsHeader =
    "window,ego_id,frame,method,solved,collision,collision_time_s,collision_object_id,off_road,off_road_time_s,"
    "min_edge_clearance_m,start_off_road,start_collision,latest_violation_time_s,ade_m,fde_m";
constexpr int kDetailsColumns = 16;

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = line.find(',', begin);
    fields.push_back(line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) return fields;
    begin = comma + 1;
  }
}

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

void WriteEvalDetails(std::span<const EvalRow> rows, std::ostream& out) {
  out << kDetailsHeader << '\n';
  for (const EvalRow& r : rows) {
    out << r.window << ',' << r.ego_id << ',' << r.frame << ',' << r.method << ',' << (r.solved ? 1 : 0) << ','
        << (r.collision ? 1 : 0) << ',' << r.collision_time_s << ',' << r.collision_object_id << ','
        << (r.off_road ? 1 : 0) << ',' << r.off_road_time_s << ',' << r.min_edge_clearance_m << ','
        << (r.start_off_road ? 1 : 0) << ',' << (r.start_collision ? 1 : 0) << ',' << r.latest_violation_time_s
        << ',';
    if (r.errors) out << r.errors->ade_m << ',' << r.errors->fde_m;
    else out << ',';
    out << '\n';
  }
}

Result<std::vector<EvalRow>> ReadEvalDetails(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError(path + ": cannot open the details CSV");
  std::string line;
  if (!std::getline(in, line) || line != kDetailsHeader) {
    return InvalidArgumentError(path + ":1: not a details CSV of this curb eval (expected the header \"" +
                                std::string(kDetailsHeader) + "\")");
  }
  std::vector<EvalRow> rows;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number);
    const std::vector<std::string> f = SplitCsvLine(line);
    if (static_cast<int>(f.size()) != kDetailsColumns) {
      return InvalidArgumentError(where + ": " + std::to_string(f.size()) + " fields, expected " +
                                  std::to_string(kDetailsColumns));
    }
    const auto number = [&](int column, double& out) -> Status {
      char* end = nullptr;
      out = std::strtod(f[column].c_str(), &end);
      if (f[column].empty() || end != f[column].c_str() + f[column].size() || !std::isfinite(out)) {
        return InvalidArgumentError(where + ": column " + std::to_string(column + 1) + " '" + f[column] +
                                    "' is not a finite number");
      }
      return Status::Ok();
    };
    const auto integer = [&](int column, std::int64_t& out) -> Status {
      const std::string& text = f[column];
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
      if (text.empty() || ec != std::errc() || ptr != text.data() + text.size()) {
        return InvalidArgumentError(where + ": column " + std::to_string(column + 1) + " '" + text +
                                    "' is not an integer");
      }
      return Status::Ok();
    };
    const auto flag = [&](int column, bool& out) -> Status {
      if (f[column] != "0" && f[column] != "1") {
        return InvalidArgumentError(where + ": column " + std::to_string(column + 1) + " '" + f[column] +
                                    "' is not 0 or 1");
      }
      out = f[column] == "1";
      return Status::Ok();
    };
    EvalRow r;
    r.window = f[0];
    r.method = f[3];
    if (r.window.empty() || r.method.empty()) return InvalidArgumentError(where + ": empty window or method");
    std::int64_t frame = 0;
    CURB_RETURN_IF_ERROR(integer(1, r.ego_id));
    CURB_RETURN_IF_ERROR(integer(2, frame));
    if (frame < 0 || frame > std::numeric_limits<int>::max()) {
      return InvalidArgumentError(where + ": column 3 frame " + f[2] + " is out of range");
    }
    r.frame = static_cast<int>(frame);
    CURB_RETURN_IF_ERROR(flag(4, r.solved));
    CURB_RETURN_IF_ERROR(flag(5, r.collision));
    CURB_RETURN_IF_ERROR(number(6, r.collision_time_s));
    CURB_RETURN_IF_ERROR(integer(7, r.collision_object_id));
    CURB_RETURN_IF_ERROR(flag(8, r.off_road));
    CURB_RETURN_IF_ERROR(number(9, r.off_road_time_s));
    CURB_RETURN_IF_ERROR(number(10, r.min_edge_clearance_m));
    CURB_RETURN_IF_ERROR(flag(11, r.start_off_road));
    CURB_RETURN_IF_ERROR(flag(12, r.start_collision));
    CURB_RETURN_IF_ERROR(number(13, r.latest_violation_time_s));
    if (!f[14].empty() || !f[15].empty()) {
      DisplacementErrors e;
      CURB_RETURN_IF_ERROR(number(14, e.ade_m));
      CURB_RETURN_IF_ERROR(number(15, e.fde_m));
      r.errors = e;
    }
    if (!r.solved && (r.collision || r.off_road)) {
      return InvalidArgumentError(where + ": a row without a solution cannot collide or leave the road");
    }
    rows.push_back(std::move(r));
  }
  if (in.bad()) return DataLossError(path + ": read error");
  return rows;
}

namespace {

// A demonstration is consistent when its human row starts valid (on the road, no overlap) and
// its logged future is clean as well (EvalReport::methods_consistent).
bool HumanRowIsConsistent(const EvalRow& human) {
  return !human.start_off_road && !human.start_collision && human.solved && !human.off_road && !human.collision;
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

namespace {

// The rows of every details CSV of `paths`, in order; `what` names the use in the error of no
// paths.
Result<std::vector<EvalRow>> ReadDetailsRows(std::span<const std::string> paths, const char* what) {
  if (paths.empty()) return InvalidArgumentError(std::string("no details CSV to ") + what);
  std::vector<EvalRow> rows;
  for (const std::string& path : paths) {
    CURB_ASSIGN_OR_RETURN(std::vector<EvalRow> file_rows, ReadEvalDetails(path));
    if (file_rows.empty()) return InvalidArgumentError(path + ": no rows");
    rows.insert(rows.end(), std::make_move_iterator(file_rows.begin()), std::make_move_iterator(file_rows.end()));
  }
  return rows;
}

}  // namespace

Result<EvalReport> PoolEvalDetails(std::span<const std::string> paths) {
  CURB_ASSIGN_OR_RETURN(const std::vector<EvalRow> rows, ReadDetailsRows(paths, "pool"));
  return ReportFromRows(rows, {});
}

Result<EvalReport> RunEvaluation(const EvalOptions& options) {
  const auto log = ProgressLog(options.log);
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
        const bool strict_row = train.planner.relaxed_fallback && (name == "learned" || name == "learned_dense");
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

Result<std::string> RunThresholdSweep(const EvalOptions& options, std::span<const double> thresholds,
                                      bool consistent_only) {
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
  int offered = 0;
  for (const Recording& rec : recordings) demos.push_back(BuildDemonstrations(rec, dc));
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    for (const Demonstration& d : demos[r]) {
      if (options.max_demos > 0 && offered >= options.max_demos) break;
      ++offered;
      if (consistent_only) {
        auto check = CheckDemonstrationData(d.expert, d.scene, recordings[r].road, train.planner.metrics);
        if (!check.ok() || !check->consistent()) continue;
      }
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
    std::snprintf(line, sizeof(line),
                  "\n%s: model threshold %.3f, best of the sweep (planner_calibration_max_collision_pct of its "
                  "training config) %.3f (%zu %sdemonstrations of %d)\n\n",
                  variant, own, BestThreshold(rates, train.constraint.planner_calibration.max_collision_pct),
                  instances.size(), consistent_only ? "consistent " : "", offered);
    out += line + ThresholdSweepMarkdown(variant, rates);
    const double fallback = std::string(variant) == "learned" ? md.fallback_free_logit_threshold
                                                               : md.dense_fallback_free_logit_threshold;
    std::vector<double> fallbacks;
    for (double t : thresholds) {
      if (t < own - 1e-9) fallbacks.push_back(t);
    }
    fallbacks.push_back(own);
    CURB_ASSIGN_OR_RETURN(std::vector<ThresholdRates> fb_rates,
                          SweepFallbackThreshold(setup.planner, *oracle, own, instances, own, fallbacks,
                                                 train.planner.metrics));
    std::snprintf(line, sizeof(line),
                  "\n%s with the relaxed check (PlannerConfig::relaxed_fallback): strict threshold %.3f, the model's "
                  "fallback threshold %.3f; rates per fallback threshold:\n\n",
                  variant, own, fallback);
    out += line + ThresholdSweepMarkdown(std::string(variant) + " fallback", fb_rates);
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
       << "]}";
    if (m.avoidable) {
      const double scale = m.summary.n > 0 ? 100.0 / m.summary.n : 0.0;
      os << ", \"avoidable\": {\"collision_pct\": " << Num(m.avoidable->collisions * scale)
         << ", \"offroad_pct\": " << Num(m.avoidable->off_road * scale)
         << ", \"no_solution_pct\": " << Num(m.avoidable->no_solution * scale) << "}";
    }
    os << "}";
  }
  os << "}";
  return os.str();
}

// The central `level` share of `samples` (sorted here): percentile interval of a bootstrap.
RateInterval PercentileInterval(std::vector<double>& samples, double level) {
  std::sort(samples.begin(), samples.end());
  const double tail = 0.5 * (1.0 - std::clamp(level, 0.0, 1.0));
  const auto at = [&](double q) {
    return samples[static_cast<std::size_t>(std::lround(q * static_cast<double>(samples.size() - 1)))];
  };
  return RateInterval{at(tail), at(1.0 - tail)};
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
  out.collision = PercentileInterval(collision, level);
  out.off_road = PercentileInterval(off_road, level);
  out.no_solution = PercentileInterval(no_solution, level);
  return out;
}

namespace {

// A consistent demonstration's outcome of one method: collision, off road, no solution.
using Failures = std::array<int, 3>;
// Per demonstration (window, ego id, frame) of the consistent subset: method -> failures.
using ConsistentOutcomes = std::map<std::tuple<std::string, std::int64_t, int>, std::map<std::string, Failures>>;

struct ConsistentRun {
  std::vector<std::string> methods;  // in order of first appearance, "human" aside
  ConsistentOutcomes outcomes;
};

Result<ConsistentRun> ReadConsistentOutcomes(std::span<const std::string> paths) {
  CURB_ASSIGN_OR_RETURN(const std::vector<EvalRow> rows, ReadDetailsRows(paths, "compare"));
  CURB_RETURN_IF_ERROR(ReportFromRows(rows, {}).status());  // the checks of curb pool
  std::set<std::tuple<std::string, std::int64_t, int>> consistent;
  for (const EvalRow& r : rows) {
    if (r.method == "human" && HumanRowIsConsistent(r)) consistent.emplace(r.window, r.ego_id, r.frame);
  }
  ConsistentRun out;
  for (const EvalRow& r : rows) {
    if (r.method == "human") continue;
    if (std::find(out.methods.begin(), out.methods.end(), r.method) == out.methods.end()) {
      out.methods.push_back(r.method);
    }
    const auto key = std::make_tuple(r.window, r.ego_id, r.frame);
    if (!consistent.count(key)) continue;
    out.outcomes[key][r.method] = {r.solved && r.collision ? 1 : 0, r.solved && r.off_road ? 1 : 0,
                                   r.solved ? 0 : 1};
  }
  for (const auto& key : consistent) out.outcomes.try_emplace(key);
  return out;
}

std::string DemoName(const std::tuple<std::string, std::int64_t, int>& key) {
  return std::get<0>(key) + " vehicle " + std::to_string(std::get<1>(key)) + " frame " +
         std::to_string(std::get<2>(key));
}

}  // namespace

Result<std::vector<MethodDifference>> ComparePooledRuns(std::span<const std::string> run_paths,
                                                        std::span<const std::string> baseline_paths) {
  CURB_ASSIGN_OR_RETURN(const ConsistentRun run_read, ReadConsistentOutcomes(run_paths));
  CURB_ASSIGN_OR_RETURN(const ConsistentRun baseline_read, ReadConsistentOutcomes(baseline_paths));
  const ConsistentOutcomes& run = run_read.outcomes;
  const ConsistentOutcomes& baseline = baseline_read.outcomes;
  for (const auto& [key, unused] : run) {
    if (!baseline.count(key)) {
      return InvalidArgumentError(DemoName(key) + ": consistent in the run, not in the baseline (not the same data?)");
    }
  }
  for (const auto& [key, unused] : baseline) {
    if (!run.count(key)) {
      return InvalidArgumentError(DemoName(key) + ": consistent in the baseline, not in the run (not the same data?)");
    }
  }
  // The run's methods in their order that the baseline has as well.
  std::vector<std::string> methods;
  for (const std::string& name : run_read.methods) {
    const auto& b = baseline_read.methods;
    if (std::find(b.begin(), b.end(), name) != b.end()) methods.push_back(name);
  }
  std::vector<MethodDifference> out;
  for (const std::string& name : methods) {
    // Per vehicle, in (window, ego id) order: n and the failures of both runs.
    std::map<std::pair<std::string, std::int64_t>, std::pair<VehicleCounts, VehicleCounts>> by_vehicle;
    for (const auto& [key, by_method] : run) {
      const auto r = by_method.find(name);
      const auto b = baseline.at(key).find(name);
      if (r == by_method.end() || b == baseline.at(key).end()) {
        return InvalidArgumentError(DemoName(key) + ": method " + name + " missing in the " +
                                    (r == by_method.end() ? "run" : "baseline"));
      }
      auto& [rc, bc] = by_vehicle[std::make_pair(std::get<0>(key), std::get<1>(key))];
      for (auto [c, f] : {std::pair{&rc, &r->second}, std::pair{&bc, &b->second}}) {
        ++c->n;
        c->collisions += (*f)[0];
        c->off_road += (*f)[1];
        c->no_solution += (*f)[2];
      }
    }
    std::vector<std::pair<VehicleCounts, VehicleCounts>> vehicles;
    for (const auto& [unused, counts] : by_vehicle) vehicles.push_back(counts);
    // One draw of vehicles -> the run's rates minus the baseline's (collision, off road, no
    // solution, sum), in points.
    const auto differences = [&](const auto& draw) {
      VehicleCounts r, b;
      for (std::size_t i = 0; i < vehicles.size(); ++i) {
        const auto& [rc, bc] = vehicles[draw(i)];
        for (auto [sum, c] : {std::pair{&r, &rc}, std::pair{&b, &bc}}) {
          sum->n += c->n;
          sum->collisions += c->collisions;
          sum->off_road += c->off_road;
          sum->no_solution += c->no_solution;
        }
      }
      const double scale = r.n > 0 ? 100.0 / r.n : 0.0;
      const std::array<double, 3> d = {(r.collisions - b.collisions) * scale, (r.off_road - b.off_road) * scale,
                                       (r.no_solution - b.no_solution) * scale};
      return std::array<double, 4>{d[0], d[1], d[2], d[0] + d[1] + d[2]};
    };
    MethodDifference m;
    m.name = name;
    m.vehicles = static_cast<int>(vehicles.size());
    for (const auto& [rc, unused] : vehicles) m.n += rc.n;
    const std::array<double, 4> point = differences([](std::size_t i) { return i; });
    m.collision_pts = point[0];
    m.off_road_pts = point[1];
    m.no_solution_pts = point[2];
    m.sum_pts = point[3];
    if (!vehicles.empty()) {
      std::mt19937_64 rng(kEvalBootstrapSeed);
      std::uniform_int_distribution<std::size_t> pick(0, vehicles.size() - 1);
      std::array<std::vector<double>, 4> samples;
      for (int k = 0; k < kEvalBootstrapResamples; ++k) {
        const std::array<double, 4> d = differences([&](std::size_t) { return pick(rng); });
        for (std::size_t j = 0; j < 4; ++j) samples[j].push_back(d[j]);
      }
      m.collision = PercentileInterval(samples[0], 0.95);
      m.off_road = PercentileInterval(samples[1], 0.95);
      m.no_solution = PercentileInterval(samples[2], 0.95);
      m.sum = PercentileInterval(samples[3], 0.95);
    }
    out.push_back(std::move(m));
  }
  return out;
}

std::string MethodDifferencesMarkdown(std::span<const MethodDifference> differences) {
  std::ostringstream os;
  os << "| method | n | vehicles | collision points [95 % CI] | off-road points [95 % CI] | no solution points "
        "[95 % CI] | sum points [95 % CI] |\n";
  os << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (const MethodDifference& m : differences) {
    char buf[384];
    std::snprintf(buf, sizeof(buf),
                  "| %s | %d | %d | %+.2f [%+.2f, %+.2f] | %+.2f [%+.2f, %+.2f] | %+.2f [%+.2f, %+.2f] | %+.2f [%+.2f, "
                  "%+.2f] |\n",
                  m.name.c_str(), m.n, m.vehicles, m.collision_pts, m.collision.lo_pct, m.collision.hi_pct,
                  m.off_road_pts, m.off_road.lo_pct, m.off_road.hi_pct, m.no_solution_pts, m.no_solution.lo_pct,
                  m.no_solution.hi_pct, m.sum_pts, m.sum.lo_pct, m.sum.hi_pct);
    os << buf;
  }
  os << "\nrun minus baseline on the same consistent demonstrations; 95 % CI: paired percentile bootstrap over "
        "vehicles ("
     << kEvalBootstrapResamples << " resamples, seed " << kEvalBootstrapSeed
     << "), each drawn vehicle with its demonstrations of both runs.\n";
  return os.str();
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

std::string EvalAvoidableMarkdown(const EvalReport& report) {
  const MethodResult* hindsight = FindMethod(report.methods_consistent, "hindsight");
  if (!hindsight || !hindsight->avoidable) return "";
  const int n = hindsight->summary.n;
  const double scale = n > 0 ? 100.0 / n : 0.0;
  std::ostringstream os;
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "%d of the %d consistent demonstrations (%.2f %%) have no clean candidate: every oracle fails there "
                "(hindsight's no solution). The methods' failures where a clean candidate existed:\n\n",
                hindsight->summary.num_no_solution, n, hindsight->summary.num_no_solution * scale);
  os << buf;
  os << "| method | avoidable collision % | avoidable off-road % | avoidable no solution % | avoidable sum % | all "
        "failures sum % |\n|---|---:|---:|---:|---:|---:|\n";
  for (const MethodResult& m : report.methods_consistent) {
    if (!m.avoidable || m.name == "hindsight" || m.name == "human") continue;
    const AvoidableFailures& a = *m.avoidable;
    std::snprintf(buf, sizeof(buf), "| %s | %.2f | %.2f | %.2f | %.2f | %.2f |\n", m.name.c_str(),
                  a.collisions * scale, a.off_road * scale, a.no_solution * scale,
                  (a.collisions + a.off_road + a.no_solution) * scale,
                  m.summary.collision_pct + m.summary.offroad_pct + m.summary.no_solution_pct);
    os << buf;
  }
  return os.str();
}

std::string EvalJson(const EvalReport& report) {
  std::ostringstream os;
  os << "{\"methods\": " << MethodsJson(report.methods) << ", \"valid_start\": {\"start_off_road\": "
     << report.start_off_road << ", \"start_collision\": " << report.start_collision
     << ", \"methods\": " << MethodsJson(report.methods_valid_start) << "}, \"consistent\": {\"future_off_road\": "
     << report.future_off_road << ", \"future_collision\": " << report.future_collision
     << ", \"methods\": " << MethodsJson(report.methods_consistent) << "}}\n";
  return os.str();
}

Result<std::vector<VariantCalibration>> RecalibrateModel(const RecalibrationOptions& options) {
  const auto log = ProgressLog(options.log);
  if (options.data_paths.empty()) return InvalidArgumentError("calibration: no data files given");
  CURB_ASSIGN_OR_RETURN(EvalSetup setup, LoadEvalSetup(options.model_dir));
  const TrainConfig& train = setup.train;
  CalibrationConfig cc = train.constraint.planner_calibration;
  if (options.max_demos) cc.max_demos = *options.max_demos;
  if (options.consistent_only) cc.consistent_only = *options.consistent_only;
  if (cc.max_demos <= 0) {
    return InvalidArgumentError(options.model_dir + ": its training config has constraint.planner_calibration_demos " +
                                std::to_string(cc.max_demos) + " (calibration off): give the number of demonstrations");
  }
  std::vector<Recording> recordings;
  for (const auto& path : options.data_paths) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(path));
    recordings.push_back(std::move(rec));
  }
  const DemonstrationConfig dc = MakeDemonstrationConfig(train);
  std::vector<std::vector<Demonstration>> demos;
  std::vector<CalibrationDemo> offered;
  for (const Recording& rec : recordings) demos.push_back(BuildDemonstrations(rec, dc));
  for (std::size_t r = 0; r < recordings.size(); ++r) {
    for (const Demonstration& d : demos[r]) offered.push_back({&d.scene, &recordings[r].road, &d.expert});
  }
  model::ModelMetadata md = setup.metadata;
  std::vector<VariantCalibration> out;
  for (const bool dense : {false, true}) {
    const char* variant = dense ? "learned_dense" : "learned";
    CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> oracle,
                          model::LoadLearnedOracle(options.model_dir, variant, train.grid));
    double& threshold = dense ? md.dense_free_logit_threshold : md.free_logit_threshold;
    VariantCalibration vc;
    vc.variant = variant;
    vc.threshold_before = threshold;
    CURB_ASSIGN_OR_RETURN(vc.result,
                          CalibrateFreeLogitThreshold(setup.planner, *oracle, threshold, offered, cc,
                                                      PlannerCalibrationSeed(train.seed, dense), train.planner.metrics));
    const std::string name = dense ? "dense" : "g";
    log(ThresholdSweepMarkdown(name, vc.result.rates));
    const ThresholdRates* chosen = vc.result.chosen();
    char line[400];
    std::snprintf(line, sizeof(line),
                  "%s: free-logit threshold %.3f -> %.3f (%d of %d demonstrations%s; collision / off-road / no "
                  "solution %.2f / %.2f / %.2f %%%s)\n",
                  variant, vc.threshold_before, vc.result.threshold, vc.result.used, vc.result.offered,
                  cc.consistent_only ? (", " + std::to_string(vc.result.consistent) + " consistent").c_str() : "",
                  chosen ? chosen->summary.collision_pct : 0.0, chosen ? chosen->summary.offroad_pct : 0.0,
                  chosen ? chosen->summary.no_solution_pct : 0.0,
                  vc.result.met_cap ? "" : "; no threshold met the collision cap: the fewest of the sweep");
    log(line);
    threshold = vc.result.threshold;
    AddCalibrationReports(name, vc.result, md.reports);
    double& fallback = dense ? md.dense_fallback_free_logit_threshold : md.fallback_free_logit_threshold;
    fallback = threshold;
    if (cc.fallback) {
      // The oracle has the thresholds of the file: its margins are relative to threshold_before.
      CURB_ASSIGN_OR_RETURN(vc.fallback,
                            CalibrateFallbackThreshold(setup.planner, *oracle, vc.threshold_before, offered, threshold,
                                                       cc, PlannerCalibrationSeed(train.seed, dense),
                                                       train.planner.metrics));
      log(ThresholdSweepMarkdown(name + " fallback", vc.fallback->rates));
      const ThresholdRates* fb = vc.fallback->chosen();
      std::snprintf(line, sizeof(line),
                    "%s: fallback free-logit threshold %.3f (%d of %d consistent demonstrations; collision / off-road "
                    "/ no solution %.2f / %.2f / %.2f %%)\n",
                    variant, vc.fallback->threshold, vc.fallback->used, vc.fallback->consistent,
                    fb ? fb->summary.collision_pct : 0.0, fb ? fb->summary.offroad_pct : 0.0,
                    fb ? fb->summary.no_solution_pct : 0.0);
      log(line);
      fallback = vc.fallback->threshold;
      AddFallbackCalibrationReports(name, *vc.fallback, md.reports);
    }
    md.reports[name + "_fallback_free_logit_threshold"] = fallback;
    out.push_back(std::move(vc));
  }
  CURB_ASSIGN_OR_RETURN(auto fingerprints, model::FingerprintFiles(options.data_paths));
  model::RecalibrationRecord record;
  record.data_fingerprint = fingerprints.first;
  record.data_files = fingerprints.second;
  record.consistent_only = cc.consistent_only;
  record.demos = out.front().result.used;
  record.source_revision = SourceRevision();
  md.recalibration = record;
  CURB_RETURN_IF_ERROR(model::WriteModelMetadata(options.model_dir, md));
  return out;
}

}  // namespace curb::learning
