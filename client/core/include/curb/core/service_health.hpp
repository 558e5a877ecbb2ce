// Health of a constraint server (curbd): one domain type for both sides of the wire. curbd fills
// it from its counters and publishes it on rt/curb/health (curb_msgs/msg/Health); the client
// reads it back from there (curb::client::Client::GetHealth). Knows nothing of DDS.
#pragma once

#include <cstdint>
#include <string>

namespace curb {

/// A snapshot of a constraint server's state and counters. Counters count since the server
/// became active and never decrease while it runs.
struct ServiceHealth {
  /// Lifecycle state (values equal curb_msgs/msg/Health STATE_*).
  enum class State : std::uint8_t { kConfiguring = 0, kActive = 1, kShuttingDown = 2 };
  State state = State::kConfiguring;
  std::string backend;  ///< Backend serving the constraints: "rule_based", "learned", "learned_dense".
  std::string model;    ///< Model directory of a learned backend ("" for rule_based).
  std::uint64_t scenes_received = 0;  ///< Scenes received on rt/curb/scene.
  /// Scenes replaced by a newer one before they were processed (latest wins).
  std::uint64_t scenes_dropped = 0;
  std::uint64_t areas_published = 0;    ///< Drivable areas published on rt/curb/drivable_area.
  std::uint64_t requests_ok = 0;        ///< Service requests answered OK.
  /// Service requests answered with a non-OK status (rejections included).
  std::uint64_t requests_failed = 0;
  std::uint64_t requests_rejected = 0;  ///< Requests rejected because the queue was full.
  /// Requests answered on the receiving thread instead of a worker (also counted as ok/failed).
  std::uint64_t requests_inline = 0;
  /// Received samples (scenes, requests) that could not be decoded and were dropped.
  std::uint64_t samples_rejected = 0;
  /// Replies dropped because the requester's reply reader never matched (reply_match_timeout_s).
  std::uint64_t replies_dropped = 0;
  std::uint32_t queue_depth = 0;        ///< Requests waiting for a worker at the time of the snapshot.
  std::uint32_t queue_capacity = 0;     ///< Bound of the request queue.
  double uptime_s = 0.0;  ///< Seconds since the server became active.
  double stamp_s = 0.0;   ///< Time of the snapshot (system clock, Unix epoch), s.
};

}  // namespace curb
