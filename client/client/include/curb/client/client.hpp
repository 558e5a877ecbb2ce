// curb::client: talks to curbd over DDS (Fast DDS, ROS 2 wire conventions) without exposing any
// DDS or generated type. Thread-safe: one Client may be shared by many threads; every call has a
// deadline and returns a Status whose code tells what happened (transport failures map to
// kUnavailable / kDeadlineExceeded, the server's verdicts keep the server's code and message).
//
//   auto client = curb::client::Client::Create({.domain_id = 7, .profile_file = "config/fastdds_loopback.xml"});
//   CURB_RETURN_IF_ERROR((*client)->WaitForServer(std::chrono::seconds(5)));
//   auto reply = (*client)->Check(scene, candidates, std::chrono::milliseconds(200));
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/service_health.hpp"
#include "curb/core/status.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb::client {

/// How a Client connects.
struct ClientOptions {
  int domain_id = 0;  ///< DDS domain of curbd, 0..232.
  /// Fast DDS XML profile file (transports, discovery, QoS), e.g. config/fastdds_loopback.xml;
  /// "" uses Fast DDS's defaults.
  std::string profile_file;
  /// Participant profile within profile_file.
  std::string participant_profile = "curb_participant";
  std::string name = "curb_client";  ///< Participant name seen by discovery tools.
  /// DDS partition ("" = the default one): the client is served by the curbd replicas of this
  /// partition only (curbd's `partition` key). Letters, digits, '_', '-', '.', '/'; 1..64.
  std::string partition;
  /// A reply is awaited until the request's deadline plus this grace, so that the server's own
  /// DEADLINE_EXCEEDED answer (which names the cause) arrives before the client gives up.
  std::chrono::milliseconds deadline_grace{50};
  /// The first SubscribeDrivableArea waits up to this long for curbd's writer to be matched.
  std::chrono::milliseconds subscribe_match_timeout{1000};
  /// Size limits applied to the messages the client receives.
  int max_grid_cells = 1 << 20;
  int max_slices = 64;
  /// A monitor: only the readers (drivable areas, health) are created, no request or scene
  /// writer, so that a participant whose DDS Security permissions allow reading alone
  /// (docs/security.md, the monitor role) can be a Client. Check, GetDrivableArea,
  /// WaitForServer and PublishScene then return kFailedPrecondition.
  bool read_only = false;
  /// Largest sample accepted on any topic the client reads, bytes (a drivable area of 11
  /// slices of 32 x 128 cells is ~45 KB).
  std::int64_t max_sample_bytes = 16 << 20;
};

/// The answer of check_trajectories.
struct CheckReply {
  std::vector<TrajectoryVerdict> verdicts;  ///< One per candidate, in order.
  std::string request_id;                   ///< The id the request carried.
  double round_trip_s = 0.0;                ///< Time from sending to receiving the reply.
  /// Time the request waited in curbd before its processing began (from the reply), s.
  double queue_time_s = 0.0;
  /// Time curbd's backend spent computing the verdicts (from the reply; the rest of
  /// round_trip_s is transport, conversion and queueing), s.
  double compute_time_s = 0.0;
};

/// A connection to curbd.
class Client {
 public:
  /// Creates the DDS participant and endpoints. kInvalidArgument for a bad domain id or
  /// profile file (naming it), kUnavailable when Fast DDS refuses.
  static Result<std::unique_ptr<Client>> Create(const ClientOptions& options);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// Waits until both services of a server are matched in both directions (request writer
  /// and reply reader). kUnavailable when none appears within `timeout`.
  Status WaitForServer(std::chrono::nanoseconds timeout);

  /// Checks `candidates` (timed poses in the scene frame, t_s relative to scene.stamp_s)
  /// against the scene. The deadline (now + timeout) travels with the request: a request the
  /// server cannot start in time is answered kDeadlineExceeded. Server errors keep their code
  /// (kInvalidArgument naming the field, kResourceExhausted for a full queue or an oversized
  /// message, ...); no reply by deadline + grace is kDeadlineExceeded, no server kUnavailable.
  Result<CheckReply> Check(const Scene& scene, const std::vector<Trajectory>& candidates,
                           std::chrono::nanoseconds timeout, const CheckOptions& options = {});
  /// Same, without blocking: the future becomes ready with the reply or the error.
  std::future<Result<CheckReply>> CheckAsync(const Scene& scene, const std::vector<Trajectory>& candidates,
                                             std::chrono::nanoseconds timeout, const CheckOptions& options = {});

  /// The drivable area of a scene (get_drivable_area), with the same deadline rules.
  Result<DrivableMask> GetDrivableArea(const Scene& scene, std::chrono::nanoseconds timeout);
  std::future<Result<DrivableMask>> GetDrivableAreaAsync(const Scene& scene, std::chrono::nanoseconds timeout);

  /// Publishes a scene on rt/curb/scene; curbd answers with a drivable area on
  /// rt/curb/drivable_area (see SubscribeDrivableArea).
  Status PublishScene(const Scene& scene);

  /// Calls `callback` (on a DDS thread; keep it short and do not call Unsubscribe from it) for
  /// every drivable area curbd publishes
  /// (the latest one at once when curbd has published before: the topic is latched). The first
  /// call creates the reader and waits up to subscribe_match_timeout for curbd's writer to be
  /// matched. Returns an id for Unsubscribe.
  Result<int> SubscribeDrivableArea(std::function<void(const DrivableMask&)> callback);
  /// Removes a callback; after it returns the callback is not running and will not run again.
  void Unsubscribe(int subscription_id);

  /// The latest health report of curbd (rt/curb/health), waiting up to `timeout` for one;
  /// kUnavailable if none. Reports that fail validation (unknown state, ...) are ignored.
  Result<ServiceHealth> GetHealth(std::chrono::nanoseconds timeout);

  /// Samples received on the client's topics (replies, drivable areas, health) that could not be
  /// decoded (malformed, beyond the limits) and were dropped; each is also logged on stderr, at
  /// most one line per second.
  std::uint64_t samples_rejected() const;
  /// Replies received that answered no pending call of this client: replies to another client
  /// of the same participant's topics, or late replies to calls that already returned
  /// kDeadlineExceeded (e.g. from a curbd that was frozen). Dropped, never returned to a caller.
  std::uint64_t unmatched_replies() const;

  struct Impl;

 private:
  Client() = default;
  std::unique_ptr<Impl> impl_;
};

/// A ConstraintOracle whose answers come from curbd: a planner written against
/// ConstraintOracle (e.g. curb::FrenetPlanner) runs against the remote server by constructing
/// this instead of an in-process oracle. The server builds the road model from
/// scene.road itself; the `road` argument is not sent.
class RemoteOracle final : public ConstraintOracle {
 public:
  /// Uses `client` (shared: several oracles may share one connection) with `timeout` per call.
  RemoteOracle(std::shared_ptr<Client> client, std::chrono::nanoseconds timeout);

  std::string name() const override { return "remote"; }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                              const std::vector<Trajectory>& trajectories,
                                              const CheckOptions& options) override;
  Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) override;

 private:
  std::shared_ptr<Client> client_;
  std::chrono::nanoseconds timeout_;
};

}  // namespace curb::client
