// `curb eval`: the paper's Table II on held-out windows. RunEvaluation plans every
// demonstration of the given windows once (a single horizon; the others replayed from the log)
// with each oracle in the same run: the learned g ("learned"), the dense model
// ("learned_dense"), the rule-based baseline, no constraints at all ("unconstrained"), the
// "hindsight" bound, and the human trajectory itself ("human": the logged future evaluated
// with the same metrics).
//
// "hindsight" (HindsightOracle) allows a candidate exactly when these metrics find no
// collision with the replayed others and no road departure over its planned future (t > 0):
// it reads the logged future, so it is not a deployable method but an upper bound on what
// any constraint model can achieve with this planner on this data. Its collision and
// off-road rates over the valid starts are 0 by construction; its no-solution rate counts
// the demonstrations where none of the planner's candidates is clean, and every oracle fails
// there one way or another: for any method, collision % + off-road % + no-solution % >=
// hindsight's no-solution % (in either table). Over all demonstrations its collisions and
// road departures are the logged start states that already collide or leave the road.
//
// Each demonstration and method gives a row (EvalRow); ReportFromRows builds the tables from
// the rows. The rows' details CSV is in eval_details_csv.hpp, the bootstrap of the tables'
// intervals in eval_bootstrap.hpp, `curb pool` in eval_pooling.hpp, the tables' Markdown and
// JSON in eval_report_writers.hpp.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/eval_bootstrap.hpp"
#include "curb/planner/constraint_oracle.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/planner/rule_based_oracle.hpp"

namespace curb::learning {

/// Inputs of an evaluation run.
struct EvalOptions {
  std::string model_dir;                ///< A model directory (model.yaml and the weights).
  std::vector<std::string> data_paths;  ///< Recording files, evaluated in this order.
  int frame_stride = 1;           ///< Every n-th frame starts a demonstration (1 = every one).
  int max_demos = 0;              ///< Stop after this many demonstrations (0 = all).
  RuleBasedConfig rule_based;     ///< The baseline's config.
  /// Further oracles planned in the same run, after the built-in ones and before "human",
  /// e.g. {"curbd", a curb::client::RemoteOracle}: the same planner driven through the server.
  std::vector<std::pair<std::string, std::shared_ptr<ConstraintOracle>>> extra_oracles;
  std::function<void(const std::string&)> log;  ///< Progress lines (stdout when empty).
  /// When set, one CSV row per demonstration and method is written here: window, ego id,
  /// frame, method, solved, collision (and its time and object), off_road (and its time), the
  /// smallest edge clearance, and whether the logged start state itself already leaves the
  /// road or overlaps another vehicle (start_off_road, start_collision: data artefacts no
  /// planner can undo), the latest first violation among the candidates, and ADE / FDE to the
  /// human future (EvalRow, WriteEvalDetails). Checked for writing before the run.
  std::string details_csv_path;
};

/// A method's failures in the demonstrations where a clean candidate existed (the
/// "hindsight" row solved the demonstration without a collision or road departure): the
/// failures of the method itself. Its other failures are where every oracle fails.
struct AvoidableFailures {
  int collisions = 0;   ///< Demonstrations, not percent.
  int off_road = 0;
  int no_solution = 0;
};

/// One row of the table.
struct MethodResult {
  std::string name;      ///< The oracle's name, "<name>_strict", or "human".
  EvalSummary summary;   ///< Its rates and displacement errors over the table's demonstrations.
  double seconds = 0.0;  ///< Planning time of this method over all demonstrations.
  /// Distinct vehicles (window, ego id) among the row's demonstrations.
  int vehicles = 0;
  /// 95 % intervals of the rates, bootstrap over those vehicles (VehicleBootstrapIntervals
  /// with kEvalBootstrapResamples and kEvalBootstrapSeed): how far the rates could move with
  /// another draw of vehicles from the same traffic.
  RateIntervals ci95;
  /// Set when the evaluation has a "hindsight" row (every curb eval run does).
  std::optional<AvoidableFailures> avoidable;
};

/// The whole evaluation.
struct EvalReport {
  /// learned, learned_dense, rule_based, unconstrained, hindsight, extras, human.
  std::vector<MethodResult> methods;
  /// The same methods over the demonstrations whose logged start state is valid: the human's
  /// box at t = 0 is on the road and overlaps no other vehicle. The others start off the road
  /// or in a collision because of NGSIM's position and size noise; no planner can undo that,
  /// so the metrics of the planned future are reported over these too.
  std::vector<MethodResult> methods_valid_start;
  int start_off_road = 0;             ///< Demonstrations whose logged start leaves the road.
  int start_collision = 0;            ///< ... whose logged start overlaps another vehicle.
  /// The same methods over the consistent demonstrations: valid starts whose logged future
  /// (the human's own trajectory, which did not crash and did not leave the road) is also
  /// clean under the metrics. Where the log says the human collided or left the road after
  /// t = 0, the boxes, positions or road edges of the data are wrong there (NGSIM noise, road
  /// edges without shoulders or ramps), and the metrics judge the data, not the method. The
  /// subset depends on the data alone, never on a method's outcome.
  std::vector<MethodResult> methods_consistent;
  int future_off_road = 0;            ///< Valid starts whose logged future leaves the road.
  int future_collision = 0;           ///< Valid starts whose logged future overlaps another vehicle.
  std::vector<std::string> windows;   ///< The recordings' window names, in order.
  int demonstrations = 0;             ///< Demonstrations planned (the skipped ones aside).
  int skipped = 0;                    ///< Demonstrations the planner could not set up (no lanes ...).
  std::string first_skip_reason;      ///< The planner's error of the first skipped one.
};

/// One demonstration and method of an evaluation: a row of `--details` CSV.
struct EvalRow {
  std::string window;               ///< The recording's window name.
  std::int64_t ego_id = 0;          ///< The demonstrating vehicle.
  int frame = 0;                    ///< The demonstration's start frame.
  std::string method;               ///< An oracle's name, or "human" (the logged trajectory).
  bool solved = false;              ///< false: no solution (the rest of the outcome is zero).
  bool collision = false;           ///< The planned (or logged) future collides.
  double collision_time_s = 0.0;    ///< Of the first collision (0 without).
  std::int64_t collision_object_id = 0;  ///< The vehicle hit first (0 without).
  bool off_road = false;            ///< The future leaves the road.
  double off_road_time_s = 0.0;     ///< Of the first road departure (0 without).
  double min_edge_clearance_m = 0.0;  ///< The smallest clearance to a road edge.
  bool start_off_road = false;      ///< The logged start already leaves the road (same in every row of a demonstration).
  bool start_collision = false;     ///< The logged start already overlaps another vehicle.
  double latest_violation_time_s = -1.0;  ///< Latest first violation among the candidates (-1: none).
  std::optional<DisplacementErrors> errors;  ///< ADE / FDE to the human future, when solved.
};

/// The three tables (with vehicle counts and bootstrap intervals) from rows in the order
/// RunEvaluation writes them: each demonstration's rows consecutive, one per method and one
/// "human" row, which decides the valid-start and consistent subsets. Methods keep their
/// first order, "human" last; `seconds` gives planning times by method (0 when absent).
/// kInvalidArgument naming the demonstration when it lacks a human row, has a method twice,
/// or appears twice.
Result<EvalReport> ReportFromRows(std::span<const EvalRow> rows, const std::map<std::string, double>& seconds);

/// The row of method `name` in `methods` (one of EvalReport's tables), nullptr when absent.
const MethodResult* FindMethod(const std::vector<MethodResult>& methods, const std::string& name);

/// Runs the evaluation: plans every demonstration of options.data_paths with every oracle and
/// builds the tables (ReportFromRows); writes the details CSV when asked. The planner config
/// is the one the model was trained with (from model.yaml's training_config); the
/// demonstration cut (horizon, step, neighbour radius) too. Errors of loading the model
/// (named) or the data, of an oracle or the planner (naming the demonstration and method; a
/// demonstration the planner cannot set up is skipped for every method), and kInvalidArgument
/// when the details CSV cannot be written.
Result<EvalReport> RunEvaluation(const EvalOptions& options);

}  // namespace curb::learning
