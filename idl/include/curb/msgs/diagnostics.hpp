// curbd's health as ROS 2 diagnostics: one diagnostic_msgs/DiagnosticStatus per publication on
// rt/diagnostics (ROS 2: /diagnostics), the form diagnostic_aggregator, rqt_robot_monitor and
// `ros2 topic echo /diagnostics` read. Part of the conversion layer: domain values in, the wire
// type out.
#pragma once

#include <cstdint>
#include <string>

#include "curb/core/service_health.hpp"
#include "diagnostic_msgs/msg/DiagnosticArray.h"

namespace curb::msgs {

namespace wire {
using DiagnosticArray = diagnostic_msgs::msg::dds_::DiagnosticArray_;
}  // namespace wire

/// DiagnosticStatus levels (diagnostic_msgs/DiagnosticStatus OK, WARN, ERROR, STALE).
enum class DiagnosticLevel : std::uint8_t { kOk = 0, kWarn = 1, kError = 2, kStale = 3 };

/// What one diagnostics publication reports beside the health counters.
struct DiagnosticsReport {
  std::string name = "curbd";  ///< DiagnosticStatus.name (curbd uses its node name).
  std::string hardware_id;     ///< DiagnosticStatus.hardware_id (curbd: the host name).
  /// Scenes served since the previous publication, and how many of them the backend judged out
  /// of its training distribution (DrivableMask::out_of_distribution).
  std::uint64_t scenes_in_period = 0;
  std::uint64_t out_of_distribution_in_period = 0;
};

/// The level curbd reports: STALE while not active (configuring, shutting down), WARN when a
/// scene of the period was out of distribution, OK otherwise.
DiagnosticLevel LevelOf(const ServiceHealth& health, const DiagnosticsReport& report);

/// Fills `out` (header.stamp = health.stamp_s) with one status: the level (LevelOf), a message
/// saying what the level means, and every health counter as a key-value (keys as in
/// curb_msgs/Health, plus scenes_in_period and out_of_distribution_in_period).
void ToWire(const ServiceHealth& health, const DiagnosticsReport& report, wire::DiagnosticArray* out);

}  // namespace curb::msgs
