// The DDS face of curbd: subscribes to scenes and publishes a drivable area (plus its first
// slice as nav_msgs/OccupancyGrid) for each, serves check_trajectories and get_drivable_area
// in the manner of rmw_fastrtps (replies correlated through related_sample_identity), and
// publishes health. Requests run on a bounded worker pool; scenes go through a one-slot
// mailbox (latest wins when the server is behind).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb::dds {

/// Options of the DDS server (filled from curbd's config).
struct ServerOptions {
  msgs::ParticipantOptions participant;
  msgs::WireLimits limits;
  int worker_threads = 2;           ///< Workers serving requests (one oracle each).
  int queue_capacity = 64;          ///< Requests waiting for a worker; more are rejected.
  double default_deadline_s = 1.0;  ///< Deadline of requests that carry none (0 s 0 ns).
  double health_period_s = 1.0;     ///< Period of rt/curb/health.
  /// How long a reply waits for the requester's reply reader to be discovered (a reply sent
  /// before that would be lost), s.
  double reply_match_timeout_s = 1.0;
  std::string backend;              ///< Reported in health.
  std::string model;                ///< Reported in health.
};

/// Counters reported in health (a snapshot).
struct ServerStats {
  std::uint64_t scenes_received = 0;
  std::uint64_t scenes_dropped = 0;
  std::uint64_t areas_published = 0;
  std::uint64_t requests_ok = 0;
  std::uint64_t requests_failed = 0;
  std::uint64_t requests_rejected = 0;
  std::uint32_t queue_depth = 0;
  std::uint32_t queue_capacity = 0;
};

class DdsServer {
 public:
  /// Creates every DDS entity and starts serving. `request_oracles` must hold one oracle per
  /// worker thread (each used by one thread only); `scene_oracle` computes the published
  /// areas. kInvalidArgument for inconsistent options, kUnavailable when DDS entities cannot
  /// be created.
  static Result<std::unique_ptr<DdsServer>> Create(const ServerOptions& options,
                                                   std::vector<std::unique_ptr<ConstraintOracle>> request_oracles,
                                                   std::unique_ptr<ConstraintOracle> scene_oracle);
  /// Stops serving (Stop()).
  ~DdsServer();
  DdsServer(const DdsServer&) = delete;
  DdsServer& operator=(const DdsServer&) = delete;

  /// Stops taking requests and scenes, answers the requests already queued, publishes a last
  /// health report (state SHUTTING_DOWN) and deletes the DDS entities. Idempotent.
  void Stop();

  /// The current counters.
  ServerStats stats() const;

  struct Impl;

 private:
  DdsServer() = default;
  std::unique_ptr<Impl> impl_;
};

}  // namespace curb::dds
