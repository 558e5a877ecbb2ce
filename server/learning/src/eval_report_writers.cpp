#include "curb/learning/eval_report_writers.hpp"

#include <cstdio>
#include <sstream>
#include <vector>

#include "curb/learning/eval_bootstrap.hpp"
#include "eval_common.hpp"

namespace curb::learning {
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

}  // namespace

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

}  // namespace curb::learning
