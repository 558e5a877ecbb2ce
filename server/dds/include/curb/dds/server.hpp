// The DDS face of curbd: subscribes to scenes and publishes a drivable area (plus its first
// slice as nav_msgs/OccupancyGrid) for each, serves check_trajectories and get_drivable_area
// in the manner of rmw_fastrtps (replies correlated through related_sample_identity), and
// publishes health. Requests run on a bounded worker pool, or, when they are cheap, on the DDS
// thread that received them (see ServerOptions::inline_max_compute_s); scenes go through a
// one-slot mailbox (latest wins when the server is behind).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "curb/core/service_health.hpp"
#include "curb/core/status.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/msgs/ros_graph.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb::dds {

/// Options of the DDS server (filled from curbd's config).
struct ServerOptions {
  msgs::ParticipantOptions participant;
  msgs::WireLimits limits;
  int worker_threads = 2;           ///< Workers serving requests (one oracle each).
  int queue_capacity = 64;          ///< Requests waiting for a worker; more are rejected.
  /// Admission by expected wait: a request is answered RESOURCE_EXHAUSTED at once, before any
  /// conversion, when the wait it can expect for a worker (the jobs ahead of it, in units of
  /// its service's recent compute time, shared by the workers) exceeds this many recent compute
  /// times, or when that wait plus one compute time ends past its deadline. A caller then
  /// learns "busy" within a round trip instead of a late answer, and admitted requests finish
  /// within about (1 + this) compute times. 0 sheds only when the queue is full.
  double shed_wait_factor = 0.0;
  double default_deadline_s = 1.0;  ///< Deadline of requests that carry none (0 s 0 ns).
  double health_period_s = 1.0;     ///< Period of rt/curb/health.
  /// How long a reply waits for the requester's reply reader to be discovered (a reply sent
  /// before that would be lost), s.
  double reply_match_timeout_s = 1.0;
  /// A request is answered on the DDS thread that received it (no hand-off to a worker, which
  /// costs a thread wake-up on the request's path) when all of these hold: the recent compute time of its
  /// service (an exponential moving average over the last ~10 requests of that service, check
  /// or area) is at most this, s; no other request is waiting behind it on the reader or for a
  /// worker, and every worker is idle (the request then runs on the oracle of the worker that
  /// became idle last, lent to the receiving thread). Otherwise it goes to the
  /// worker pool: a burst of requests (several clients at once) is served in parallel, and the
  /// first request of a service always goes to the pool (nothing measured yet). A request
  /// answered inline delays the messages received behind it (scenes, other clients' requests)
  /// by at most its compute time. 0 disables inline answers.
  double inline_max_compute_s = 0.0;
  /// Runs once at the start of every thread that calls an oracle (each worker and the scene
  /// pipeline), before its first call: per-thread settings of the backend's libraries (e.g.
  /// libtorch's OpenMP threads, which a new thread does not inherit). May be empty.
  std::function<void()> oracle_thread_init;
  /// Cell size of the published Nav2 grids (msgs::ToOccupancyGrid), m, 0.01..10.
  double grid_resolution_m = 0.5;
  /// Grids published per scene: slice 0 on rt/curb/drivable_area/grid, slices 1.. on
  /// rt/curb/drivable_area/grid/t<k> (msgs::SliceGridTopic), 1..64.
  int grid_slices = 11;
  /// The ROS 2 graph curbd announces itself in on ros_discovery_info (curb/msgs/ros_graph.hpp):
  /// the distribution's GID layout, and the node (name: participant.name) namespace.
  msgs::RosDistribution ros_distribution = msgs::RosDistribution::kHumble;
  std::string ros_namespace = "/";
  std::string backend;              ///< Reported in health.
  std::string model;                ///< Reported in health.
};

class DdsServer {
 public:
  /// Creates every DDS entity and starts serving. `request_oracles` must hold one oracle per
  /// worker thread (each used by one thread at a time: its worker, or the receiving thread
  /// while the worker is lent for an inline answer); `scene_oracle` computes the published
  /// areas. kInvalidArgument for inconsistent options, kUnavailable when DDS entities cannot be
  /// created.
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

  /// A snapshot of what rt/curb/health reports (state kActive while serving, kShuttingDown
  /// once Stop() has begun; stamp_s = now).
  ServiceHealth health() const;

  /// Seconds since the health thread last published a report on rt/curb/health: what curbd's
  /// systemd watchdog pings are conditioned on (a stalled serving loop stops them).
  double health_report_age_s() const;

  struct Impl;

 private:
  DdsServer() = default;
  std::unique_ptr<Impl> impl_;
};

}  // namespace curb::dds
