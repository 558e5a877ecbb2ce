#include "curb/learning/eval_pooling.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <iterator>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <utility>

#include "curb/learning/eval_details_csv.hpp"
#include "eval_common.hpp"

namespace curb::learning {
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

Result<EvalReport> PoolEvalDetails(std::span<const std::string> paths) {
  CURB_ASSIGN_OR_RETURN(const std::vector<EvalRow> rows, ReadDetailsRows(paths, "pool"));
  return ReportFromRows(rows, {});
}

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

}  // namespace curb::learning
