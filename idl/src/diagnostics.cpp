#include "curb/msgs/diagnostics.hpp"

#include <sstream>
#include <utility>
#include <vector>

#include "curb/msgs/convert.hpp"

namespace curb::msgs {

namespace {

std::string StateName(ServiceHealth::State state) {
  switch (state) {
    case ServiceHealth::State::kConfiguring:
      return "configuring";
    case ServiceHealth::State::kActive:
      return "active";
    case ServiceHealth::State::kShuttingDown:
      return "shutting down";
  }
  return "unknown";
}

std::string Number(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

}  // namespace

DiagnosticLevel LevelOf(const ServiceHealth& health, const DiagnosticsReport& report) {
  if (health.state != ServiceHealth::State::kActive) return DiagnosticLevel::kStale;
  if (report.out_of_distribution_in_period > 0) return DiagnosticLevel::kWarn;
  return DiagnosticLevel::kOk;
}

void ToWire(const ServiceHealth& health, const DiagnosticsReport& report, wire::DiagnosticArray* out) {
  out->header().stamp(TimeToWire(health.stamp_s));
  out->header().frame_id("");
  diagnostic_msgs::msg::dds_::DiagnosticStatus_ status;
  const DiagnosticLevel level = LevelOf(health, report);
  status.level(static_cast<std::uint8_t>(level));
  status.name(report.name);
  status.hardware_id(report.hardware_id);
  std::string message;
  switch (level) {
    case DiagnosticLevel::kStale:
      message = "not serving (" + StateName(health.state) + ")";
      break;
    case DiagnosticLevel::kWarn:
      message = std::to_string(report.out_of_distribution_in_period) + " of " +
                std::to_string(report.scenes_in_period) +
                " scenes since the last report were out of the training distribution: the constraints extrapolate";
      break;
    default:
      message = "serving " + health.backend;
      break;
  }
  status.message(message);
  const std::vector<std::pair<std::string, std::string>> values = {
      {"state", StateName(health.state)},
      {"backend", health.backend},
      {"model", health.model},
      {"scenes_received", std::to_string(health.scenes_received)},
      {"scenes_dropped", std::to_string(health.scenes_dropped)},
      {"areas_published", std::to_string(health.areas_published)},
      {"requests_ok", std::to_string(health.requests_ok)},
      {"requests_failed", std::to_string(health.requests_failed)},
      {"requests_rejected", std::to_string(health.requests_rejected)},
      {"requests_inline", std::to_string(health.requests_inline)},
      {"samples_rejected", std::to_string(health.samples_rejected)},
      {"replies_dropped", std::to_string(health.replies_dropped)},
      {"queue_depth", std::to_string(health.queue_depth)},
      {"queue_capacity", std::to_string(health.queue_capacity)},
      {"uptime_s", Number(health.uptime_s)},
      {"scenes_in_period", std::to_string(report.scenes_in_period)},
      {"out_of_distribution_in_period", std::to_string(report.out_of_distribution_in_period)},
  };
  for (const auto& [key, value] : values) {
    diagnostic_msgs::msg::dds_::KeyValue_ kv;
    kv.key(key);
    kv.value(value);
    status.values().push_back(std::move(kv));
  }
  out->status().clear();
  out->status().push_back(std::move(status));
}

}  // namespace curb::msgs
