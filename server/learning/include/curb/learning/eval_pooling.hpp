// `curb pool`: the rows of several details CSVs (eval_details_csv.hpp) as one report, and the
// paired comparison of two such sets of runs over the same consistent demonstrations, both with
// the bootstrap over vehicles (eval_bootstrap.hpp).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/eval_bootstrap.hpp"
#include "curb/learning/evaluation.hpp"

namespace curb::learning {

/// `curb pool`: the rows of several details CSVs (for example the folds of a cross-validation,
/// each evaluated by its own model on windows it never saw) as one report (ReportFromRows,
/// planning times 0). Vehicles enter the bootstrap in (window, ego id) order, so the intervals
/// do not depend on the order of the files. The errors of ReadEvalDetails; kInvalidArgument
/// when no path is given, a file has no rows, or ReportFromRows rejects the rows (a
/// demonstration in two files, for one).
Result<EvalReport> PoolEvalDetails(std::span<const std::string> paths);

/// A method's rates in a run minus its rates in a baseline over the same consistent
/// demonstrations (for example two cross-validations of two training configurations), in
/// percentage points, with the 95 % intervals of a paired bootstrap over vehicles: each drawn
/// vehicle brings its demonstrations of both runs, so the interval is that of the difference,
/// not of either run.
struct MethodDifference {
  std::string name;  ///< The method.
  int n = 0;         ///< Consistent demonstrations (the same in both runs).
  int vehicles = 0;  ///< Distinct vehicles among them.
  double collision_pts = 0.0;    ///< Run minus baseline, percentage points.
  double off_road_pts = 0.0;
  double no_solution_pts = 0.0;
  double sum_pts = 0.0;  ///< Of the three.
  RateInterval collision;  ///< 95 % interval of collision_pts (in points); likewise below.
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

}  // namespace curb::learning
