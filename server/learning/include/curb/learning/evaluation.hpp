// `curb eval`: the paper's Table II on held-out windows. Every demonstration of the given
// windows is planned once (a single horizon; the others replayed from the log) with each
// oracle in the same run: the learned g ("learned"), the dense model ("learned_dense"), the
// rule-based baseline, no constraints at all ("unconstrained"), the "hindsight" bound, and
// the human trajectory itself ("human": the logged future evaluated with the same metrics).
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
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/threshold_sweep.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/planner/rule_based_oracle.hpp"

namespace curb::learning {

/// Inputs of an evaluation run.
struct EvalOptions {
  std::string model_dir;
  std::vector<std::string> data_paths;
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

/// A two-sided interval of a rate, in percent.
struct RateInterval {
  double lo_pct = 0.0;
  double hi_pct = 0.0;
};

/// The outcomes of one method over the demonstrations of one vehicle (a cluster: the
/// demonstrations of a vehicle are consecutive frames of one drive, so they fail together).
struct VehicleCounts {
  int n = 0;
  int collisions = 0;
  int off_road = 0;
  int no_solution = 0;
};

/// Percentile intervals of the collision, off-road and no-solution rates under a bootstrap
/// over vehicles: `resamples` times, as many vehicles as given are drawn with replacement
/// (std::mt19937_64 seeded with `seed`, so the result is reproducible) and each rate is
/// pooled over the drawn vehicles' demonstrations; the interval holds the central `level`
/// share of those rates. All zero when `vehicles` is empty.
struct RateIntervals {
  RateInterval collision;
  RateInterval off_road;
  RateInterval no_solution;
};
RateIntervals VehicleBootstrapIntervals(std::span<const VehicleCounts> vehicles, int resamples, std::uint64_t seed,
                                        double level = 0.95);

/// A method's failures in the demonstrations where a clean candidate existed (the
/// "hindsight" row solved the demonstration without a collision or road departure): the
/// failures of the method itself. Its other failures are where every oracle fails.
struct AvoidableFailures {
  int collisions = 0;
  int off_road = 0;
  int no_solution = 0;
};

/// One row of the table.
struct MethodResult {
  std::string name;
  EvalSummary summary;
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

/// The bootstrap of every curb eval table: resamples and seed.
inline constexpr int kEvalBootstrapResamples = 2000;
inline constexpr std::uint64_t kEvalBootstrapSeed = 7;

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
  std::vector<std::string> windows;
  int demonstrations = 0;
  int skipped = 0;                    ///< Demonstrations the planner could not set up (no lanes ...).
  std::string first_skip_reason;
};

/// One demonstration and method of an evaluation: a row of `--details` CSV.
struct EvalRow {
  std::string window;
  std::int64_t ego_id = 0;
  int frame = 0;
  std::string method;               ///< An oracle's name, or "human" (the logged trajectory).
  bool solved = false;              ///< false: no solution (the rest of the outcome is zero).
  bool collision = false;
  double collision_time_s = 0.0;
  std::int64_t collision_object_id = 0;
  bool off_road = false;
  double off_road_time_s = 0.0;
  double min_edge_clearance_m = 0.0;
  bool start_off_road = false;      ///< The logged start already leaves the road (same in every row of a demonstration).
  bool start_collision = false;     ///< The logged start already overlaps another vehicle.
  double latest_violation_time_s = -1.0;  ///< Latest first violation among the candidates (-1: none).
  std::optional<DisplacementErrors> errors;  ///< ADE / FDE to the human future, when solved.
};

/// Writes `rows` as the details CSV (header line, then one line per row; ade_m and fde_m empty
/// without errors).
void WriteEvalDetails(std::span<const EvalRow> rows, std::ostream& out);

/// Reads a details CSV written by WriteEvalDetails. kNotFound when it cannot be opened;
/// kInvalidArgument naming file, line and column for another header, a wrong field count, a
/// field that is not a finite number or not 0/1, or an unsolved row with a collision.
Result<std::vector<EvalRow>> ReadEvalDetails(const std::string& path);

/// The three tables (with vehicle counts and bootstrap intervals) from rows in the order
/// RunEvaluation writes them: each demonstration's rows consecutive, one per method and one
/// "human" row, which decides the valid-start and consistent subsets. Methods keep their
/// first order, "human" last; `seconds` gives planning times by method (0 when absent).
/// kInvalidArgument naming the demonstration when it lacks a human row, has a method twice,
/// or appears twice.
Result<EvalReport> ReportFromRows(std::span<const EvalRow> rows, const std::map<std::string, double>& seconds);

/// `curb pool`: the rows of several details CSVs (for example the folds of a cross-validation,
/// each evaluated by its own model on windows it never saw) as one report. A demonstration
/// in two files is an error. Vehicles enter the bootstrap in (window, ego id) order, so the
/// intervals do not depend on the order of the files.
Result<EvalReport> PoolEvalDetails(std::span<const std::string> paths);

/// A method's rates in a run minus its rates in a baseline over the same consistent
/// demonstrations (for example two cross-validations of two training configurations), in
/// percentage points, with the 95 % intervals of a paired bootstrap over vehicles: each drawn
/// vehicle brings its demonstrations of both runs, so the interval is that of the difference,
/// not of either run.
struct MethodDifference {
  std::string name;
  int n = 0;         ///< Consistent demonstrations (the same in both runs).
  int vehicles = 0;
  double collision_pts = 0.0;
  double off_road_pts = 0.0;
  double no_solution_pts = 0.0;
  double sum_pts = 0.0;  ///< Of the three.
  RateInterval collision;
  RateInterval off_road;
  RateInterval no_solution;
  RateInterval sum;
};

/// `curb pool --baseline`: the rows of `run_paths` and of `baseline_paths` (each set read and
/// checked as PoolEvalDetails does) compared on their consistent demonstrations, for every
/// method of the run that the baseline has too ("human" aside), in the run's order; bootstrap
/// with kEvalBootstrapResamples and kEvalBootstrapSeed, vehicles in (window, ego id) order.
/// kInvalidArgument naming a demonstration when the two sets' consistent demonstrations
/// differ (they must be the same data, cut the same way), or naming a method that one run
/// lacks for a consistent demonstration.
Result<std::vector<MethodDifference>> ComparePooledRuns(std::span<const std::string> run_paths,
                                                        std::span<const std::string> baseline_paths);

/// The paired differences as a markdown table.
std::string MethodDifferencesMarkdown(std::span<const MethodDifference> differences);

/// The row of method `name` in `methods` (one of EvalReport's tables), nullptr when absent.
const MethodResult* FindMethod(const std::vector<MethodResult>& methods, const std::string& name);

/// Runs it. The planner config is the one the model was trained with (from model.yaml's
/// training_config); the demonstration cut (horizon, step, neighbour radius) too.
Result<EvalReport> RunEvaluation(const EvalOptions& options);

/// The planner's rates with the learned and the dense model over the demonstrations of
/// `options` (data_paths, frame_stride, max_demos) for each free-logit threshold of
/// `thresholds` (SweepFreeLogitThreshold), as markdown tables with the best threshold of each
/// (BestThreshold with the cap of the model's training config) and the model's own. With
/// `consistent_only`, over the consistent demonstrations only (DemonstrationDataCheck), as
/// the planner calibration of training uses them.
Result<std::string> RunThresholdSweep(const EvalOptions& options, std::span<const double> thresholds,
                                      bool consistent_only = false);
/// `curb calibrate`: sets a trained model's free-logit thresholds (g's and the dense model's,
/// and their fallback thresholds) anew by the planner calibration of training
/// (CalibrateFreeLogitThreshold, then CalibrateFallbackThreshold), on the
/// demonstrations of `data_paths` cut as in training (its frame stride), with the model's own
/// training config and seed unless overridden, and rewrites model_dir/model.yaml with them,
/// their calibration rates in the reports and a RecalibrationRecord. The weights are not
/// touched. On the training run's own validation windows, in the same order and with the
/// same settings, it gives the training run's thresholds.
struct RecalibrationOptions {
  std::string model_dir;
  std::vector<std::string> data_paths;
  std::optional<int> max_demos;         ///< Default: constraint.planner_calibration_demos of the model.
  std::optional<bool> consistent_only;  ///< Default: constraint.planner_calibration_consistent_only.
  std::function<void(const std::string&)> log;  ///< Sweep tables and results (stdout when empty).
};

/// One model's calibration by RecalibrateModel.
struct VariantCalibration {
  std::string variant;         ///< "learned" (g) or "learned_dense".
  double threshold_before = 0.0;
  CalibrationResult result;
  /// The fallback calibration (CalibrateFallbackThreshold), when the training config has
  /// constraint.planner_calibration_fallback; without, the fallback threshold is set to the
  /// strict one.
  std::optional<CalibrationResult> fallback;
};

/// Runs it. kInvalidArgument when no data is given, the model's config has the calibration off
/// (planner_calibration_demos 0) and no max_demos is given, or no demonstration is left; the
/// errors of loading the model (named) and of writing model.yaml otherwise. model.yaml is only
/// rewritten when both models were calibrated.
Result<std::vector<VariantCalibration>> RecalibrateModel(const RecalibrationOptions& options);

/// The table as markdown (one row per method).
std::string EvalMarkdown(const EvalReport& report);

/// The table of the valid-start demonstrations (see EvalReport::methods_valid_start).
std::string EvalValidStartMarkdown(const EvalReport& report);
/// The table of the consistent demonstrations (see EvalReport::methods_consistent).
std::string EvalConsistentMarkdown(const EvalReport& report);
/// The methods' avoidable failures (AvoidableFailures) over the consistent demonstrations, in
/// percent of them, against all their failures and the demonstrations without a clean
/// candidate; empty without a "hindsight" row.
std::string EvalAvoidableMarkdown(const EvalReport& report);
/// The tables print each rate with its 95 % interval over vehicles ("0.59 [0.12, 1.30]") and
/// the number of vehicles; the JSON adds "vehicles" and "ci95": {"collision_pct": [lo, hi],
/// "offroad_pct": [..], "no_solution_pct": [..]} to every method:
/// {"methods": {"<name>": {"collision_pct":..,"offroad_pct":..,"no_solution_pct":..,"ade_m":..,"fde_m":..,"n":..}},
///  "valid_start": {"start_off_road": .., "start_collision": .., "methods": {same per method}},
///  "consistent": {"future_off_road": .., "future_collision": .., "methods": {same per method}}}
/// and, with a "hindsight" row, "avoidable": {"collision_pct": .., "offroad_pct": ..,
/// "no_solution_pct": ..} in every method of every table (AvoidableFailures, in percent of n).
std::string EvalJson(const EvalReport& report);

}  // namespace curb::learning
