// The writers of `curb eval`'s and `curb pool`'s report: the tables of an EvalReport as
// Markdown and JSON, and the paired differences of ComparePooledRuns as Markdown.
#pragma once

#include <span>
#include <string>

#include "curb/learning/eval_pooling.hpp"
#include "curb/learning/evaluation.hpp"

namespace curb::learning {

/// The table of all demonstrations (EvalReport::methods) as markdown: one row per method with
/// each rate and its 95 % interval over vehicles ("0.59 [0.12, 1.30]"), ADE, FDE, n, the
/// number of vehicles and the planning time, then a line naming the bootstrap.
std::string EvalMarkdown(const EvalReport& report);

/// The same table of the valid-start demonstrations (EvalReport::methods_valid_start).
std::string EvalValidStartMarkdown(const EvalReport& report);

/// The same table of the consistent demonstrations (EvalReport::methods_consistent).
std::string EvalConsistentMarkdown(const EvalReport& report);

/// The methods' avoidable failures (AvoidableFailures) over the consistent demonstrations, in
/// percent of them, against all their failures and the demonstrations without a clean
/// candidate; empty without a "hindsight" row.
std::string EvalAvoidableMarkdown(const EvalReport& report);

/// The three tables as one JSON object (rates with 4 decimals), with "vehicles" and "ci95":
/// {"collision_pct": [lo, hi], "offroad_pct": [..], "no_solution_pct": [..]} in every method:
/// {"methods": {"<name>": {"collision_pct":..,"offroad_pct":..,"no_solution_pct":..,"ade_m":..,"fde_m":..,"n":..}},
///  "valid_start": {"start_off_road": .., "start_collision": .., "methods": {same per method}},
///  "consistent": {"future_off_road": .., "future_collision": .., "methods": {same per method}}}
/// and, with a "hindsight" row, "avoidable": {"collision_pct": .., "offroad_pct": ..,
/// "no_solution_pct": ..} in every method of every table (AvoidableFailures, in percent of n).
std::string EvalJson(const EvalReport& report);

/// The paired differences of ComparePooledRuns as a markdown table (points with their 95 %
/// intervals, signed), then a line naming the paired bootstrap.
std::string MethodDifferencesMarkdown(std::span<const MethodDifference> differences);

}  // namespace curb::learning
