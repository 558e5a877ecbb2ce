// The size limits of incoming DDS messages, without any generated or Fast DDS type, so that
// configs (curbd's, the client's) can hold them. Enforced twice: by the preflight walk of the raw
// sample before anything is allocated (curb/msgs/cdr_preflight.hpp) and by the conversion to the
// domain types (curb/msgs/convert.hpp).
#pragma once

#include <cstdint>

namespace curb::msgs {

/// Size limits of incoming messages (curbd reads them from its config, the client from
/// ClientOptions). A message beyond a limit is rejected with kResourceExhausted naming the field.
struct WireLimits {
  int max_objects = 256;                ///< Scene.objects.
  int max_trajectory_points = 512;      ///< Points of one candidate or predicted path.
  int max_candidates = 1024;            ///< CheckTrajectories candidates (and reply verdicts).
  int max_polyline_points = 20000;      ///< Points of one reference line, marking or edge.
  int max_markings = 64;                ///< RoadGeometry.markings.
  int max_string_length = 256;          ///< frame_id, request_id, backend, model.
  int max_grid_cells = 1 << 20;         ///< rows * cols of a drivable area or occupancy grid.
  int max_slices = 64;                  ///< DrivableArea.slices.
  /// Serialized size of one sample (encapsulation header included), bytes. Checked before the
  /// sample is walked or deserialized.
  std::int64_t max_sample_bytes = 16 << 20;
};

/// Longest Status.message accepted in a reply, characters (server messages name field paths and
/// causes; they are not bounded by max_string_length).
inline constexpr int kMaxStatusMessageLength = 65536;
/// Statuses of one diagnostic_msgs/DiagnosticArray and key-values of one status (fixed bounds:
/// curbd publishes one status of 17 values; nothing of curb reads more).
inline constexpr int kMaxDiagnosticStatuses = 256;
inline constexpr int kMaxDiagnosticValues = 256;

}  // namespace curb::msgs
