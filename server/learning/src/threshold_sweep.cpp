#include "curb/learning/threshold_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>

namespace curb::learning {

namespace {

// One planner rule of a sweep: the cheapest candidate whose smallest free logit is at least
// `strict`; when there is none, the cheapest at least `fallback` (<= strict; equal: none).
struct SweepRule {
  double strict = 0.0;
  double fallback = 0.0;
};

// The planner's rates under each rule over `instances`: one Check of every candidate over
// all slices per instance, each candidate's outcome evaluated once when first chosen.
Result<std::vector<EvalSummary>> SweepRules(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                            double model_threshold, std::span<const SweepInstance> instances,
                                            std::span<const SweepRule> rules, const MetricsConfig& metrics) {
  for (const SweepRule& r : rules) {
    if (!std::isfinite(r.strict) || !std::isfinite(r.fallback)) {
      return InvalidArgumentError("threshold sweep: thresholds must be finite");
    }
  }
  std::vector<MetricsAccumulator> acc(rules.size());
  for (const SweepInstance& in : instances) {
    if (!in.scene || !in.road) return InvalidArgumentError("threshold sweep: an instance without scene or road");
    auto candidates = planner.Candidates(*in.scene, *in.road);
    if (!candidates.ok()) {
      const StatusCode c = candidates.status().code();
      if (c == StatusCode::kFailedPrecondition || c == StatusCode::kInvalidArgument) continue;
      return candidates.status();
    }
    std::vector<Trajectory> futures;
    futures.reserve(candidates->size());
    for (const Candidate& c : *candidates) futures.push_back(PlannedFuture(c.trajectory));
    CheckOptions all_slices;
    all_slices.stop_at_first_violation = false;
    CURB_ASSIGN_OR_RETURN(std::vector<TrajectoryVerdict> verdicts,
                          oracle.Check(*in.scene, *in.road, futures, all_slices));
    if (verdicts.size() != candidates->size()) {
      return InternalError("threshold sweep: oracle returned " + std::to_string(verdicts.size()) + " verdicts for " +
                           std::to_string(candidates->size()) + " trajectories");
    }
    // Smallest free logit per candidate; -inf when rejected for another reason.
    std::vector<double> min_logit(verdicts.size(), -std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < verdicts.size(); ++i) {
      const ViolationReason r = verdicts[i].reason;
      if (r == ViolationReason::kNone || r == ViolationReason::kLearnedConstraint) {
        min_logit[i] = verdicts[i].margin + model_threshold;
      }
    }
    std::vector<std::size_t> order(candidates->size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return (*candidates)[a].cost < (*candidates)[b].cost; });
    const auto cheapest_at = [&](double threshold) {
      return std::find_if(order.begin(), order.end(), [&](std::size_t i) { return min_logit[i] >= threshold; });
    };
    std::vector<std::optional<TrajectoryOutcome>> outcomes(candidates->size());
    for (std::size_t k = 0; k < rules.size(); ++k) {
      auto chosen = cheapest_at(rules[k].strict);
      if (chosen == order.end()) chosen = cheapest_at(rules[k].fallback);
      if (chosen == order.end()) {
        acc[k].AddNoSolution();
        continue;
      }
      if (!outcomes[*chosen]) {
        CURB_ASSIGN_OR_RETURN(TrajectoryOutcome o,
                              EvaluateOutcome((*candidates)[*chosen].trajectory, *in.scene, *in.road, metrics));
        outcomes[*chosen] = o;
      }
      acc[k].AddSolved(*outcomes[*chosen], std::nullopt);
    }
  }
  std::vector<EvalSummary> out;
  for (const MetricsAccumulator& a : acc) out.push_back(a.Summary());
  return out;
}

}  // namespace

Result<std::vector<ThresholdRates>> SweepFreeLogitThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                            double model_threshold,
                                                            std::span<const SweepInstance> instances,
                                                            std::span<const double> thresholds,
                                                            const MetricsConfig& metrics) {
  std::vector<SweepRule> rules;
  for (double t : thresholds) rules.push_back({t, t});
  CURB_ASSIGN_OR_RETURN(std::vector<EvalSummary> summaries,
                        SweepRules(planner, oracle, model_threshold, instances, rules, metrics));
  std::vector<ThresholdRates> out;
  for (std::size_t k = 0; k < thresholds.size(); ++k) out.push_back({thresholds[k], summaries[k]});
  return out;
}

Result<std::vector<ThresholdRates>> SweepFallbackThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                           double model_threshold,
                                                           std::span<const SweepInstance> instances,
                                                           double strict_threshold,
                                                           std::span<const double> fallback_thresholds,
                                                           const MetricsConfig& metrics) {
  std::vector<SweepRule> rules;
  for (double t : fallback_thresholds) {
    if (!(t <= strict_threshold)) {
      return InvalidArgumentError("fallback sweep: fallback threshold " + std::to_string(t) +
                                  " is above the strict threshold " + std::to_string(strict_threshold));
    }
    rules.push_back({strict_threshold, t});
  }
  CURB_ASSIGN_OR_RETURN(std::vector<EvalSummary> summaries,
                        SweepRules(planner, oracle, model_threshold, instances, rules, metrics));
  std::vector<ThresholdRates> out;
  for (std::size_t k = 0; k < fallback_thresholds.size(); ++k) out.push_back({fallback_thresholds[k], summaries[k]});
  return out;
}

namespace {

// Among the entries of `rates` with at most `cap` collisions and a threshold of at most
// `max_threshold`, the threshold with the smallest off-road + no-solution percentage (ties:
// the higher, the stricter); `none` when no entry qualifies.
double LeastOffRoadAndNoSolution(std::span<const ThresholdRates> rates, double cap, double max_threshold,
                                 double none) {
  double best = std::numeric_limits<double>::infinity();
  double threshold = none;
  for (const ThresholdRates& r : rates) {
    if (r.threshold > max_threshold + 1e-9 || r.summary.collision_pct > cap + 1e-12) continue;
    const double cost = r.summary.offroad_pct + r.summary.no_solution_pct;
    if (cost < best - 1e-12 || (std::abs(cost - best) <= 1e-12 && r.threshold > threshold)) {
      best = cost;
      threshold = r.threshold;
    }
  }
  return threshold;
}

}  // namespace

double BestThreshold(std::span<const ThresholdRates> rates, double max_collision_pct) {
  const bool any_safe = std::any_of(rates.begin(), rates.end(), [&](const ThresholdRates& r) {
    return r.summary.collision_pct <= max_collision_pct + 1e-12;
  });
  // Without a threshold under the cap, the cap becomes the fewest collisions of the sweep.
  double cap = max_collision_pct;
  if (!any_safe) {
    cap = std::numeric_limits<double>::infinity();
    for (const ThresholdRates& r : rates) cap = std::min(cap, r.summary.collision_pct);
  }
  return LeastOffRoadAndNoSolution(rates, cap, std::numeric_limits<double>::infinity(), 0.0);
}

double BestFallbackThreshold(std::span<const ThresholdRates> rates, double strict_threshold,
                             double max_added_collision_pct) {
  const auto strict = std::find_if(rates.begin(), rates.end(), [&](const ThresholdRates& r) {
    return std::abs(r.threshold - strict_threshold) <= 1e-9;
  });
  if (strict == rates.end()) return strict_threshold;
  return LeastOffRoadAndNoSolution(rates, strict->summary.collision_pct + max_added_collision_pct, strict_threshold,
                                   strict_threshold);
}

DemonstrationDataCheck CheckFromHumanOutcome(const TrajectoryOutcome& human) {
  DemonstrationDataCheck c;
  c.start_off_road = human.off_road && human.off_road_index == 0;
  c.start_collision = human.collision && human.collision_index == 0;
  c.future_off_road = human.off_road;
  c.future_collision = human.collision;
  return c;
}

Result<DemonstrationDataCheck> CheckDemonstrationData(const Trajectory& expert, const Scene& scene,
                                                      const RoadModel& road, const MetricsConfig& metrics) {
  CURB_ASSIGN_OR_RETURN(TrajectoryOutcome human, EvaluateOutcome(expert, scene, road, metrics));
  return CheckFromHumanOutcome(human);
}

const ThresholdRates* CalibrationResult::chosen() const {
  for (const ThresholdRates& r : rates) {
    if (std::abs(r.threshold - threshold) <= 1e-9) return &r;
  }
  return nullptr;
}

namespace {

// The demonstrations a calibration sweeps: from `demos` (in their order) the consistent ones
// when `consistent_only`, of those a seeded subset of at most `max_demos`, put back in their
// order. Sets result.offered, .consistent and .used.
Result<std::vector<SweepInstance>> CalibrationInstances(std::span<const CalibrationDemo> demos, bool consistent_only,
                                                        int max_demos, std::uint64_t seed,
                                                        const MetricsConfig& metrics, CalibrationResult& result) {
  result.offered = static_cast<int>(demos.size());
  std::vector<std::size_t> pool;
  for (std::size_t i = 0; i < demos.size(); ++i) {
    const CalibrationDemo& d = demos[i];
    if (!d.scene || !d.road || !d.expert) {
      return InvalidArgumentError("planner calibration: demonstration " + std::to_string(i) +
                                  " without scene, road or logged trajectory");
    }
    if (consistent_only) {
      auto check = CheckDemonstrationData(*d.expert, *d.scene, *d.road, metrics);
      // A demonstration the metrics cannot evaluate cannot be judged either: left out.
      if (!check.ok() || !check->consistent()) continue;
      ++result.consistent;
    }
    pool.push_back(i);
  }
  // Shuffling positions (not values) keeps the subset of the same seed and pool size.
  std::vector<std::size_t> order(pool.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  order.resize(std::min<std::size_t>(order.size(), static_cast<std::size_t>(max_demos)));
  std::sort(order.begin(), order.end());
  std::vector<SweepInstance> instances;
  for (std::size_t k : order) instances.push_back({demos[pool[k]].scene, demos[pool[k]].road});
  if (instances.empty()) {
    return InvalidArgumentError("planner calibration: no demonstration to sweep (" + std::to_string(demos.size()) +
                                " offered" + (consistent_only ? ", none consistent" : "") + ")");
  }
  result.used = static_cast<int>(instances.size());
  return instances;
}

Status CheckSweepRange(const CalibrationConfig& config) {
  if (config.max_demos <= 0) return InvalidArgumentError("planner calibration: max_demos must be > 0");
  if (!std::isfinite(config.min_logit) || !std::isfinite(config.max_logit) || !std::isfinite(config.step) ||
      config.step <= 0.0 || config.min_logit > config.max_logit) {
    return InvalidArgumentError("planner calibration: the sweep needs finite min_logit <= max_logit and step > 0");
  }
  return Status::Ok();
}

}  // namespace

Result<CalibrationResult> CalibrateFreeLogitThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                      double model_threshold, std::span<const CalibrationDemo> demos,
                                                      const CalibrationConfig& config, std::uint64_t seed,
                                                      const MetricsConfig& metrics) {
  CURB_RETURN_IF_ERROR(CheckSweepRange(config));
  CalibrationResult result;
  CURB_ASSIGN_OR_RETURN(std::vector<SweepInstance> instances,
                        CalibrationInstances(demos, config.consistent_only, config.max_demos, seed, metrics, result));
  std::vector<double> thresholds;
  for (double t = config.min_logit; t <= config.max_logit + 1e-9; t += config.step) thresholds.push_back(t);
  CURB_ASSIGN_OR_RETURN(result.rates,
                        SweepFreeLogitThreshold(planner, oracle, model_threshold, instances, thresholds, metrics));
  result.threshold = BestThreshold(result.rates, config.max_collision_pct);
  result.met_cap = std::any_of(result.rates.begin(), result.rates.end(), [&](const ThresholdRates& r) {
    return r.summary.collision_pct <= config.max_collision_pct + 1e-12;
  });
  return result;
}

Result<CalibrationResult> CalibrateFallbackThreshold(const FrenetPlanner& planner, ConstraintOracle& oracle,
                                                     double model_threshold, std::span<const CalibrationDemo> demos,
                                                     double strict_threshold, const CalibrationConfig& config,
                                                     std::uint64_t seed, const MetricsConfig& metrics) {
  CURB_RETURN_IF_ERROR(CheckSweepRange(config));
  if (!std::isfinite(strict_threshold)) {
    return InvalidArgumentError("fallback calibration: the strict threshold is not finite");
  }
  if (!std::isfinite(config.fallback_max_added_collision_pct) || config.fallback_max_added_collision_pct < 0.0) {
    return InvalidArgumentError("fallback calibration: fallback_max_added_collision_pct must be finite and >= 0");
  }
  CalibrationResult result;
  CURB_ASSIGN_OR_RETURN(std::vector<SweepInstance> instances,
                        CalibrationInstances(demos, /*consistent_only=*/true, config.max_demos, seed, metrics, result));
  std::vector<double> thresholds;
  for (double t = config.min_logit; t < strict_threshold - 1e-9; t += config.step) thresholds.push_back(t);
  thresholds.push_back(strict_threshold);
  CURB_ASSIGN_OR_RETURN(result.rates, SweepFallbackThreshold(planner, oracle, model_threshold, instances,
                                                             strict_threshold, thresholds, metrics));
  result.threshold = BestFallbackThreshold(result.rates, strict_threshold, config.fallback_max_added_collision_pct);
  result.met_cap = true;
  return result;
}

void AddCalibrationReports(const std::string& name, const CalibrationResult& calibration,
                           std::map<std::string, double>& reports) {
  reports[name + "_free_logit_threshold"] = calibration.threshold;
  reports[name + "_calibration_demos"] = calibration.used;
  if (const ThresholdRates* chosen = calibration.chosen()) {
    reports[name + "_calibration_collision_pct"] = chosen->summary.collision_pct;
    reports[name + "_calibration_offroad_pct"] = chosen->summary.offroad_pct;
    reports[name + "_calibration_no_solution_pct"] = chosen->summary.no_solution_pct;
  }
}

void AddFallbackCalibrationReports(const std::string& name, const CalibrationResult& calibration,
                                   std::map<std::string, double>& reports) {
  AddCalibrationReports(name + "_fallback", calibration, reports);
}

std::string ThresholdSweepMarkdown(const std::string& name, std::span<const ThresholdRates> rates) {
  std::ostringstream os;
  os << "| " << name << " threshold | collision % | off-road % | no solution % | sum % | n |\n";
  os << "|---:|---:|---:|---:|---:|---:|\n";
  for (const ThresholdRates& r : rates) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "| %.2f | %.2f | %.2f | %.2f | %.2f | %d |\n", r.threshold, r.summary.collision_pct,
                  r.summary.offroad_pct, r.summary.no_solution_pct,
                  r.summary.collision_pct + r.summary.offroad_pct + r.summary.no_solution_pct, r.summary.n);
    os << buf;
  }
  return os.str();
}

}  // namespace curb::learning
