#include "curb/dds/server.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <list>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "curb/dds/admission.hpp"
#include "curb/dds/compute_cost.hpp"
#include "curb/dds/log.hpp"
#include "curb/dds/reply_match_tracker.hpp"
#include "curb/dds/road_cache.hpp"
#include "curb/dds/worker_pool.hpp"
#include "curb/msgs/diagnostics.hpp"
#include "curb/msgs/occupancy_grid.hpp"
#include "curb/msgs/replica_choice.hpp"
#include "curb/msgs/service.hpp"
#include "curb/road/road_model.hpp"

namespace curb::dds {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

using Clock = std::chrono::system_clock;
using msgs::AreaRequest;
using msgs::AreaResponse;
using msgs::CheckRequest;
using msgs::CheckResponse;
using msgs::GuidText;
using msgs::ReaderListener;

namespace {

constexpr const char* kComponent = "curbd";

Clock::time_point FromWireTime(const msgs::wire::Time& t) {
  return Clock::time_point(std::chrono::duration_cast<Clock::duration>(
      std::chrono::seconds(t.sec()) + std::chrono::nanoseconds(t.nanosec())));
}

double MillisSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}


}  // namespace

struct DdsServer::Impl {
  ServerOptions options;
  std::vector<std::unique_ptr<ConstraintOracle>> request_oracles;
  std::unique_ptr<ConstraintOracle> scene_oracle;
  std::unique_ptr<msgs::Participant> participant;
  std::unique_ptr<WorkerPool> pool;
  Clock::time_point started = Clock::now();
  // Road models of recent roads: one cache for the requests, used by the receiving DDS threads
  // (request_roads_mu), and one for the scene pipeline, used by its thread only.
  RoadModelCache request_roads;
  std::mutex request_roads_mu;
  RoadModelCache scene_roads;
  // The recent compute time of each service (ComputeCost): admission, and whether a request may
  // be answered on the receiving DDS thread (TryAnswerInline).
  ComputeCost check_cost, area_cost;
  // When the last request of either service was received (Clock ticks): a request is answered
  // inline only when none came in the kInlineQuietFactor compute times before it. The receiving
  // thread reads nothing while it computes, so under steady traffic an inline answer would hold
  // the next requests in the socket, out of sight of admission.
  static constexpr double kInlineQuietFactor = 2.0;
  std::atomic<Clock::rep> last_request_received{0};

  ReplyMatchTracker check_reply_tracker;
  ReplyMatchTracker area_reply_tracker;
  std::unique_ptr<ReaderListener> scene_listener, check_listener, area_listener;

  fdds::DataReader* scene_reader = nullptr;
  fdds::DataReader* check_reader = nullptr;
  fdds::DataReader* area_reader = nullptr;
  fdds::DataWriter* area_writer = nullptr;
  fdds::DataWriter* grid_writer = nullptr;
  // The grids of the later slices, rt/curb/drivable_area/grid/t<k> for k = 1, 2, ...
  std::vector<fdds::DataWriter*> slice_grid_writers;
  fdds::DataWriter* health_writer = nullptr;
  fdds::DataWriter* diagnostics_writer = nullptr;
  fdds::DataWriter* ros_graph_writer = nullptr;  // ros_discovery_info (transient local)
  // Scenes whose drivable area the backend judged out of distribution, and the counts at the
  // previous diagnostics publication (health thread only).
  std::atomic<std::uint64_t> scenes_out_of_distribution{0};
  std::uint64_t reported_areas = 0, reported_out_of_distribution = 0;
  std::string host_name;
  fdds::DataWriter* check_reply_writer = nullptr;
  fdds::DataWriter* area_reply_writer = nullptr;
  std::mutex check_reply_mu, area_reply_mu;

  std::atomic<std::uint64_t> scenes_received{0}, scenes_dropped{0}, areas_published{0};
  std::atomic<std::uint64_t> requests_ok{0}, requests_failed{0}, requests_rejected{0}, requests_inline{0};
  std::atomic<std::uint64_t> replies_dropped{0};  // their requester's reply reader never matched
  msgs::RejectionLog reject_log;  // rate limit of the rejected-sample warnings
  ThrottledLog shed_log{kComponent}, expired_log{kComponent};  // shed and expired requests

  // One-slot scene mailbox.
  std::mutex scene_mu;
  std::condition_variable scene_cv;
  std::unique_ptr<msgs::wire::Scene> pending_scene;
  bool stopping = false;
  std::thread scene_thread;

  std::mutex health_mu;
  std::condition_variable health_cv;
  std::thread health_thread;
  std::atomic<std::chrono::steady_clock::rep> last_health_published{0};  // by HealthLoop
  std::atomic<bool> stopped{false};

  // ---- requests -------------------------------------------------------------------------

  Clock::time_point DeadlineOf(const msgs::wire::Time& t, Clock::time_point received) const {
    if (t.sec() == 0 && t.nanosec() == 0) {
      return received + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(options.default_deadline_s));
    }
    return FromWireTime(t);
  }

  // Writes a reply once the requester's reply reader is matched: now, or (deferred) when it
  // matches within reply_match_timeout_s, else never (logged). `defer` false: only now (the reply
  // to a sample that could not be decoded).
  template <typename Response>
  void SendReply(fdds::DataWriter* writer, std::mutex& mu, ReplyMatchTracker& tracker, Response& response,
                 const msgs::ReplyAddress& address, const char* service, bool defer) {
    if (const std::size_t expired = tracker.Expire(Clock::now()); expired > 0) {
      replies_dropped += expired;
      LogWarning(kComponent, std::string(service) + ": dropped " + std::to_string(expired) +
                                 " replies whose requester's reply reader never matched");
    }
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(options.reply_match_timeout_s));
    auto reply = std::make_shared<Response>(std::move(response));
    const auto outcome =
        tracker.SendOrDefer(address, until, defer, [writer, &mu, reply, address, service] {
          std::lock_guard<std::mutex> lock(mu);
          if (!msgs::WriteReply(writer, reply.get(), address)) {
            LogError(kComponent, std::string(service) + ": writing the reply to " +
                                     GuidText(address.related.writer_guid()) + " failed");
          }
        });
    if (outcome == ReplyMatchTracker::Outcome::kRefused && defer) {
      ++replies_dropped;
      LogWarning(kComponent, std::string(service) + ": " + std::to_string(ReplyMatchTracker::kMaxDeferred) +
                                 " replies already wait for their readers; dropped the reply to " +
                                 GuidText(address.related.writer_guid()));
    }
  }

  // The reply of either service, on that service's reply topic.
  template <typename Response>
  void Reply(Response& response, const msgs::ReplyAddress& address, bool defer = true) {
    if constexpr (std::is_same_v<Response, CheckResponse>) {
      SendReply(check_reply_writer, check_reply_mu, check_reply_tracker, response, address, "check_trajectories",
                defer);
    } else {
      SendReply(area_reply_writer, area_reply_mu, area_reply_tracker, response, address, "get_drivable_area",
                defer);
    }
  }

  void Count(const Status& status) {
    if (status.ok()) {
      ++requests_ok;
    } else {
      ++requests_failed;
    }
  }

  // Converts and validates a scene and gets its road model from `roads` (locked with
  // `roads_mu` when given); errors name the field.
  Status ReadScene(const msgs::wire::Scene& in, RoadModelCache& roads, std::mutex* roads_mu, Scene* scene,
                   std::shared_ptr<const RoadModel>* road) {
    CURB_RETURN_IF_ERROR(msgs::FromWire(in, options.limits, "scene", scene));
    CURB_RETURN_IF_ERROR(ValidateScene(*scene).WithContext("scene"));
    std::unique_lock<std::mutex> lock;
    if (roads_mu != nullptr) lock = std::unique_lock<std::mutex>(*roads_mu);
    CURB_ASSIGN_OR_RETURN_CTX(*road, roads.Get(in.road(), scene->road), "scene.road");
    return Status::Ok();
  }

  // A request converted and validated on the thread that received it, in the cache of the
  // core that deserialized it: what the backend then computes on, inline or on a worker.
  struct CheckJob {
    Scene scene;
    std::shared_ptr<const RoadModel> road;
    std::vector<Trajectory> candidates;
    CheckOptions check_options;
    double prepare_s = 0.0;  // conversion, validation and road model
  };
  struct AreaJob {
    Scene scene;
    std::shared_ptr<const RoadModel> road;
    double prepare_s = 0.0;
  };

  Status Prepare(const CheckRequest& req, CheckJob* job) {
    const auto t0 = Clock::now();
    CURB_RETURN_IF_ERROR(ReadScene(req.scene(), request_roads, &request_roads_mu, &job->scene, &job->road));
    CURB_RETURN_IF_ERROR(msgs::FromWire(req.candidates(), options.limits, "candidates", &job->candidates));
    job->check_options.stop_at_first_violation = req.stop_at_first_violation();
    job->check_options.relaxed = req.relaxed();
    job->prepare_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return Status::Ok();
  }

  Status Prepare(const AreaRequest& req, AreaJob* job) {
    const auto t0 = Clock::now();
    CURB_RETURN_IF_ERROR(ReadScene(req.scene(), request_roads, &request_roads_mu, &job->scene, &job->road));
    job->prepare_s = std::chrono::duration<double>(Clock::now() - t0).count();
    return Status::Ok();
  }

  // Replies `status` (not OK) to a request that was not processed, and logs it (a warning with
  // `warn`, else info). `decoded`: false for a sample that could not be decoded (logged by
  // LogRejected; replied only when the requester's reply reader is already matched).
  template <typename Response>
  void ReplyFailure(const std::string& request_id, const Status& status, const msgs::ReplyAddress& id,
                    bool warn = false, bool decoded = true) {
    constexpr const char* kService =
        std::is_same_v<Response, CheckResponse> ? "check_trajectories " : "get_drivable_area ";
    if (decoded) (warn ? LogWarning : LogInfo)(kComponent, kService + request_id + ": " + status.ToString());
    AnswerStatus<Response>(request_id, status, id, /*defer=*/decoded);
  }

  // Replies `status` alone (no verdicts, no mask) to a request and counts it; the caller logs.
  template <typename Response>
  void AnswerStatus(const std::string& request_id, const Status& status, const msgs::ReplyAddress& id,
                    bool defer = true) {
    Response resp;
    resp.request_id(request_id);
    msgs::ToWire(status, &resp.status());
    Count(status);
    Reply(resp, id, defer);
  }

  // Answers a prepared check with `oracle` (owned by the calling thread for the call).
  void HandleCheck(ConstraintOracle& oracle, const CheckJob& job, const std::string& request_id,
                   const msgs::ReplyAddress& id, Clock::time_point received, Clock::time_point deadline,
                   const char* where) {
    CheckResponse resp;
    resp.request_id(request_id);
    Status status;
    const double queued_ms = MillisSince(received) - job.prepare_s * 1e3;  // after the conversion
    resp.queue_time_s(queued_ms * 1e-3);
    if (Clock::now() > deadline) {
      status = DeadlineExceededError("curbd: the deadline passed before the request was processed (queued " +
                                     std::to_string(queued_ms) + " ms)");
    } else {
      const auto t_model = Clock::now();
      auto verdicts = oracle.Check(job.scene, *job.road, job.candidates, job.check_options);
      if (verdicts.ok()) {
        const double compute_s = std::chrono::duration<double>(Clock::now() - t_model).count();
        resp.compute_time_s(compute_s);
        msgs::ToWire(*verdicts, &resp.verdicts());
        check_cost.Add(job.prepare_s + compute_s);
      } else {
        status = verdicts.status();
      }
    }
    msgs::ToWire(status, &resp.status());
    Count(status);
    if (LogEnabled(LogLevel::kDebug)) {
      LogDebug(kComponent, "check_trajectories " + request_id + " from " + GuidText(id.related.writer_guid()) + ": " +
                               status.ToString() + ", " + std::to_string(job.candidates.size()) + " candidates, " +
                               std::to_string(MillisSince(received)) + " ms on " + where);
    }
    if (!status.ok()) expired_log.Info("check_trajectories " + request_id + ": " + status.ToString());
    Reply(resp, id);
  }

  // Answers a prepared drivable-area request with `oracle` (owned by the calling thread).
  void HandleArea(ConstraintOracle& oracle, const AreaJob& job, const std::string& request_id,
                  const msgs::ReplyAddress& id, Clock::time_point received, Clock::time_point deadline,
                  const char* where) {
    AreaResponse resp;
    resp.request_id(request_id);
    Status status;
    if (Clock::now() > deadline) {
      status = DeadlineExceededError("curbd: the deadline passed before the request was processed (queued " +
                                     std::to_string(MillisSince(received)) + " ms)");
    } else {
      const auto t0 = Clock::now();
      auto mask = oracle.DrivableArea(job.scene, *job.road);
      if (mask.ok()) {
        msgs::ToWire(*mask, &resp.area());
        area_cost.Add(job.prepare_s + std::chrono::duration<double>(Clock::now() - t0).count());
      } else {
        status = mask.status();
      }
    }
    msgs::ToWire(status, &resp.status());
    Count(status);
    if (LogEnabled(LogLevel::kDebug)) {
      LogDebug(kComponent, "get_drivable_area " + request_id + " from " + GuidText(id.related.writer_guid()) + ": " +
                               status.ToString() + ", " + std::to_string(MillisSince(received)) + " ms on " + where);
    }
    if (!status.ok()) expired_log.Info("get_drivable_area " + request_id + ": " + status.ToString());
    Reply(resp, id);
  }

  // Answers the request on this (the receiving) thread when its service is cheap (ComputeCost
  // at most options.inline_max_compute_s), the reader was quiet before it, and every worker is
  // idle; false otherwise. It runs on the oracle of the worker that became idle last, lent by
  // the pool (WorkerPool::TryBorrowIdle), so that the planner's next request (its relaxed
  // re-check of the same candidates, which follows at once and goes to that worker) finds that
  // oracle's kept forward pass and warm caches.
  template <typename Request, typename Job>
  bool TryAnswerInline(const Request& req, const Job& job, const msgs::ReplyAddress& id, Clock::time_point received,
                       Clock::time_point deadline, Clock::duration since_previous) {
    constexpr bool kIsCheck = std::is_same_v<Request, CheckRequest>;
    const ComputeCost& cost = kIsCheck ? check_cost : area_cost;
    if (!cost.AtMost(options.inline_max_compute_s)) return false;
    if (std::chrono::duration<double>(since_previous).count() < kInlineQuietFactor * cost.average_s()) {
      return false;  // steady traffic: the receiving thread keeps receiving
    }
    if (const WorkerPool::Load load = pool->load(); load.waiting > 0 || load.busy > 0) {
      return false;  // under load, the workers serve
    }
    const int worker = pool->TryBorrowIdle();
    if (worker < 0) return false;
    // The receiving thread is Fast DDS's: prepare it for the oracle once.
    thread_local bool prepared = false;
    if (!prepared && options.oracle_thread_init) options.oracle_thread_init();
    prepared = true;
    ++requests_inline;
    ConstraintOracle& oracle = *request_oracles[static_cast<std::size_t>(worker)];
    if constexpr (kIsCheck) {
      HandleCheck(oracle, job, req.request_id(), id, received, deadline, "the receiving thread");
    } else {
      HandleArea(oracle, job, req.request_id(), id, received, deadline, "the receiving thread");
    }
    pool->ReturnBorrowed(worker);
    return true;
  }

  // Takes every request the reader holds. A request is answered on this thread only when it is
  // the last one waiting (TryAnswerInline); the ones with others behind them go to the workers,
  // so that a burst of requests is served in parallel. A wire request is converted (Prepare)
  // before the one after the next is taken, so two per receiving thread suffice; they are
  // reused, and their vectors keep their capacity from one request to the next.
  template <typename Request, typename Response>
  void OnRequests(fdds::DataReader* reader) {
    thread_local Request buffers[2];
    Request* req = &buffers[0];
    Request* next = &buffers[1];
    fdds::SampleInfo info;
    msgs::ReplyAddress address;
    if (!TakeRequest<Response>(reader, req, &info, &address)) return;
    for (;;) {
      fdds::SampleInfo next_info;
      msgs::ReplyAddress next_address;
      const bool more = TakeRequest<Response>(reader, next, &next_info, &next_address);
      Dispatch<Request, Response>(*req, info, address, /*last=*/!more);
      if (!more) return;
      std::swap(req, next);
      info = next_info;
      address = next_address;
    }
  }

  // Takes the next decodable request and where its reply goes (in the requester's service
  // mapping); one that cannot be decoded is answered with the reason (its sample identity, and
  // its request header if it has one, are known even when its bytes are not), counted and
  // skipped. False when the reader holds no more.
  // A request a client addressed to another replica of the partition (curb/msgs/replica_choice.hpp)
  // is dropped unanswered.
  template <typename Response, typename Request>
  bool TakeRequest(fdds::DataReader* reader, Request* req, fdds::SampleInfo* info, msgs::ReplyAddress* address) {
    for (;;) {
      const bool taken = msgs::TakeNextDecoded(
          reader, req, info,
          [&](const msgs::SampleRejection& rejection) {
            LogRejected(reader, *info, rejection.status);
            ReplyFailure<Response>(rejection.request_id, rejection.status, *address, false, /*decoded=*/false);
          },
          address);
      if (!taken || !info->valid_data || msgs::IsForReplica(info->related_sample_identity, reader->guid())) {
        return taken;
      }
    }
  }

  // One warning line per rejected sample, at most one per second; the others are counted in the
  // next line and in health (samples_rejected).
  void LogRejected(fdds::DataReader* reader, const fdds::SampleInfo& info, const Status& status) {
    const std::string line = reject_log.Line(reader, info, status);
    if (!line.empty()) LogWarning(kComponent, line);
  }

  // Answers a handshake at once, a cheap last request inline, and queues the others (answering
  // RESOURCE_EXHAUSTED when the queue is full).
  template <typename Request, typename Response>
  void Dispatch(const Request& req, const fdds::SampleInfo& info, const msgs::ReplyAddress& id, bool last) {
    if (!info.valid_data) return;
    if (msgs::IsHandshake(req.deadline())) {
      // A handshake (msgs::HandshakeDeadline): answered at once, neither queued nor counted.
      Response resp;
      resp.request_id(req.request_id());
      msgs::ToWire(DeadlineExceededError("curbd: handshake"), &resp.status());
      if (LogEnabled(LogLevel::kDebug)) LogDebug(kComponent, "handshake from " + GuidText(id.related.writer_guid()));
      Reply(resp, id);
      return;
    }
    const auto received = Clock::now();
    const Clock::duration since_previous =
        received - Clock::time_point(Clock::duration(last_request_received.exchange(received.time_since_epoch().count())));
    const auto deadline = DeadlineOf(req.deadline(), received);
    if (deadline <= received) {  // e.g. the backlog of a curbd that was stopped: not computed
      const Status late = DeadlineExceededError("curbd: the deadline passed before the request was received");
      expired_log.Info("request " + req.request_id() + ": " + late.ToString());
      AnswerStatus<Response>(req.request_id(), late, id);
      return;
    }
    if (Status busy = Admit(std::is_same_v<Request, CheckRequest> ? check_cost : area_cost, received, deadline);
        !busy.ok()) {
      Shed<Response>(req.request_id(), busy, id);
      return;
    }
    using Job = std::conditional_t<std::is_same_v<Request, CheckRequest>, CheckJob, AreaJob>;
    auto job = std::make_shared<Job>();
    if (Status status = Prepare(req, job.get()); !status.ok()) {
      ReplyFailure<Response>(req.request_id(), status, id);
      return;
    }
    if (last && TryAnswerInline(req, *job, id, received, deadline, since_previous)) return;
    const bool queued = pool->TryPush([this, job, request_id = req.request_id(), id, received, deadline](int worker) {
      ConstraintOracle& oracle = *request_oracles[static_cast<size_t>(worker)];
      if constexpr (std::is_same_v<Request, CheckRequest>) {
        HandleCheck(oracle, *job, request_id, id, received, deadline, "a worker");
      } else {
        HandleArea(oracle, *job, request_id, id, received, deadline, "a worker");
      }
    });
    if (!queued) {
      Shed<Response>(req.request_id(), QueueFullError(), id);
    }
  }

  // OK when a request received at `received` with `deadline` may wait for a worker
  // (curb/dds/admission.hpp); RESOURCE_EXHAUSTED saying why otherwise. `cost` is its service's
  // recent compute time.
  Status Admit(const ComputeCost& cost, Clock::time_point received, Clock::time_point deadline) const {
    AdmissionState state;
    state.load = pool->load();
    state.capacity = pool->capacity();
    state.workers = pool->threads();
    state.compute_s = cost.average_s();
    state.shed_wait_factor = options.shed_wait_factor;
    return dds::Admit(state, received, deadline);
  }

  Status QueueFullError() const { return dds::QueueFullError(pool->capacity()); }

  // Answers a request curbd will not compute because it is busy (RESOURCE_EXHAUSTED `status`):
  // counted in health (requests_rejected), logged at most once a second.
  template <typename Response>
  void Shed(const std::string& request_id, const Status& status, const msgs::ReplyAddress& id) {
    ++requests_rejected;
    shed_log.Warn("request " + request_id + " shed: " + status.ToString());
    AnswerStatus<Response>(request_id, status, id);
  }

  // ---- scenes ---------------------------------------------------------------------------

  void OnScenes(fdds::DataReader* reader) {
    for (;;) {
      auto scene = std::make_unique<msgs::wire::Scene>();
      fdds::SampleInfo info;
      const bool taken = msgs::TakeNextDecoded(reader, scene.get(), &info, [&](const msgs::SampleRejection& rejection) {
        LogRejected(reader, info, rejection.status);
      });
      if (!taken) return;
      if (!info.valid_data) continue;
      ++scenes_received;
      {
        std::lock_guard<std::mutex> lock(scene_mu);
        if (pending_scene) ++scenes_dropped;
        pending_scene = std::move(scene);
      }
      scene_cv.notify_one();
    }
  }

  void SceneLoop() {
    for (;;) {
      std::unique_ptr<msgs::wire::Scene> wire_scene;
      {
        std::unique_lock<std::mutex> lock(scene_mu);
        scene_cv.wait(lock, [this] { return stopping || pending_scene != nullptr; });
        if (stopping) return;
        wire_scene = std::move(pending_scene);
      }
      const auto t0 = Clock::now();
      Scene scene;
      std::shared_ptr<const RoadModel> road;
      Status status = ReadScene(*wire_scene, scene_roads, nullptr, &scene, &road);
      if (!status.ok()) {
        LogWarning(kComponent, "rt/curb/scene: dropped an invalid scene: " + status.ToString());
        continue;
      }
      auto mask = scene_oracle->DrivableArea(scene, *road);
      if (!mask.ok()) {
        LogWarning(kComponent, "rt/curb/scene: no drivable area for the scene at t = " +
                                   std::to_string(scene.stamp_s) + " s: " + mask.status().ToString());
        continue;
      }
      msgs::wire::DrivableArea area;
      msgs::ToWire(*mask, &area);
      if (!area_writer->write(&area)) LogError(kComponent, "rt/curb/drivable_area: write failed");
      // The Nav2 grids (slice 0, then the later slices) after the area, so that planners get
      // the area first.
      PublishGrids(*mask);
      if (mask->out_of_distribution) ++scenes_out_of_distribution;
      ++areas_published;
      if (LogEnabled(LogLevel::kDebug)) {
        LogDebug(kComponent, "drivable area for the scene at t = " + std::to_string(scene.stamp_s) + " s in " +
                                 std::to_string(MillisSince(t0)) + " ms");
      }
    }
  }

  // Every slice of `mask` as an axis-aligned nav_msgs/OccupancyGrid (msgs::ToOccupancyGrid):
  // slice 0 on rt/curb/drivable_area/grid, slice k on .../grid/t<k> (as many as there are
  // writers).
  void PublishGrids(const DrivableMask& mask) {
    for (size_t k = 0; k < mask.slices.size() && k <= slice_grid_writers.size(); ++k) {
      fdds::DataWriter* writer = k == 0 ? grid_writer : slice_grid_writers[k - 1];
      msgs::wire::OccupancyGrid grid;
      const Status status = msgs::ToOccupancyGrid(mask, static_cast<int>(k), options.grid_resolution_m, &grid,
                                                  options.limits.max_grid_cells);
      if (!status.ok()) {
        LogWarning(kComponent, "drivable area grid of slice " + std::to_string(k) + ": " + status.ToString());
        continue;
      }
      if (!writer->write(&grid)) LogError(kComponent, "drivable area grid of slice " + std::to_string(k) + ": write failed");
    }
  }

  // ---- health ---------------------------------------------------------------------------

  ServiceHealth Snapshot() const {
    ServiceHealth h;
    h.state = stopped.load() ? ServiceHealth::State::kShuttingDown : ServiceHealth::State::kActive;
    h.backend = options.backend;
    h.model = options.model;
    h.scenes_received = scenes_received.load();
    h.scenes_dropped = scenes_dropped.load();
    h.areas_published = areas_published.load();
    h.requests_ok = requests_ok.load();
    h.requests_failed = requests_failed.load();
    h.requests_rejected = requests_rejected.load();
    h.requests_inline = requests_inline.load();
    h.samples_rejected = participant ? participant->samples_rejected() : 0;
    h.replies_dropped = replies_dropped.load();
    h.queue_depth = pool ? static_cast<std::uint32_t>(pool->depth()) : 0;
    h.queue_capacity = pool ? static_cast<std::uint32_t>(pool->capacity()) : 0;
    const auto now = Clock::now();
    h.uptime_s = std::chrono::duration<double>(now - started).count();
    h.stamp_s = std::chrono::duration<double>(now.time_since_epoch()).count();
    return h;
  }

  std::vector<fdds::DataWriter*> AllWriters() const {
    std::vector<fdds::DataWriter*> all = {area_writer, grid_writer, health_writer, diagnostics_writer,
                                          check_reply_writer, area_reply_writer};
    all.insert(all.end(), slice_grid_writers.begin(), slice_grid_writers.end());
    return all;
  }

  // Health on rt/curb/health and, from the same snapshot, ROS 2 diagnostics on rt/diagnostics.
  void PublishHealth() {
    const ServiceHealth snapshot = Snapshot();
    msgs::wire::Health h;
    msgs::ToWire(snapshot, &h);
    if (health_writer != nullptr) health_writer->write(&h);
    msgs::DiagnosticsReport report;
    report.name = options.participant.name;
    report.hardware_id = host_name;
    const std::uint64_t ood = scenes_out_of_distribution.load();
    report.scenes_in_period = snapshot.areas_published - reported_areas;
    report.out_of_distribution_in_period = ood - reported_out_of_distribution;
    reported_areas = snapshot.areas_published;
    reported_out_of_distribution = ood;
    msgs::wire::DiagnosticArray d;
    msgs::ToWire(snapshot, report, &d);
    if (diagnostics_writer != nullptr) diagnostics_writer->write(&d);
  }

  void HealthLoop() {
    const auto period = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(options.health_period_s));
    std::unique_lock<std::mutex> lock(health_mu);
    for (;;) {
      PublishHealth();
      last_health_published = std::chrono::steady_clock::now().time_since_epoch().count();
      if (health_cv.wait_for(lock, period, [this] { return stopped.load(); })) return;
    }
  }
};

Result<std::unique_ptr<DdsServer>> DdsServer::Create(const ServerOptions& options,
                                                     std::vector<std::unique_ptr<ConstraintOracle>> request_oracles,
                                                     std::unique_ptr<ConstraintOracle> scene_oracle) {
  if (options.worker_threads < 1 || static_cast<int>(request_oracles.size()) != options.worker_threads) {
    return InvalidArgumentError("DdsServer: " + std::to_string(request_oracles.size()) + " oracles for " +
                                std::to_string(options.worker_threads) + " worker threads");
  }
  if (!scene_oracle) return InvalidArgumentError("DdsServer: no scene oracle");
  if (options.queue_capacity < 1) return InvalidArgumentError("DdsServer: queue_capacity must be >= 1");
  if (!(options.health_period_s > 0.0)) return InvalidArgumentError("DdsServer: health_period_s must be > 0");
  if (!(options.inline_max_compute_s >= 0.0)) {
    return InvalidArgumentError("DdsServer: inline_max_compute_s must be >= 0");
  }
  std::unique_ptr<DdsServer> server(new DdsServer());
  server->impl_ = std::make_unique<Impl>();
  Impl& s = *server->impl_;
  s.options = options;
  s.request_oracles = std::move(request_oracles);
  s.scene_oracle = std::move(scene_oracle);
  msgs::ParticipantOptions participant_options = options.participant;
  participant_options.limits = options.limits;
  CURB_ASSIGN_OR_RETURN(s.participant, msgs::Participant::Create(participant_options));
  s.pool = std::make_unique<WorkerPool>(options.worker_threads, static_cast<std::size_t>(options.queue_capacity),
                                        options.oracle_thread_init);
  using msgs::Endpoint;
  CURB_ASSIGN_OR_RETURN(s.area_writer, s.participant->CreateWriter(Endpoint::kDrivableArea));
  CURB_ASSIGN_OR_RETURN(s.grid_writer, s.participant->CreateWriter(Endpoint::kDrivableAreaGrid));
  for (int k = 1; k < options.grid_slices; ++k) {
    CURB_ASSIGN_OR_RETURN(fdds::DataWriter * w,
                          s.participant->CreateWriterOn(Endpoint::kDrivableAreaGrid,
                                                        msgs::SliceGridTopic(k)));
    s.slice_grid_writers.push_back(w);
  }
  CURB_ASSIGN_OR_RETURN(s.health_writer, s.participant->CreateWriter(Endpoint::kHealth));
  CURB_ASSIGN_OR_RETURN(s.diagnostics_writer, s.participant->CreateWriter(Endpoint::kDiagnostics));
  char host[256] = {};
  if (gethostname(host, sizeof(host) - 1) == 0) s.host_name = host;
  CURB_ASSIGN_OR_RETURN(s.check_reply_writer, s.participant->CreateWriter(Endpoint::kCheckReply, &s.check_reply_tracker));
  CURB_ASSIGN_OR_RETURN(s.area_reply_writer, s.participant->CreateWriter(Endpoint::kGetAreaReply, &s.area_reply_tracker));
  Impl* impl = &s;
  s.scene_listener = std::make_unique<ReaderListener>([impl](fdds::DataReader* r) { impl->OnScenes(r); });
  s.check_listener = std::make_unique<ReaderListener>(
      [impl](fdds::DataReader* r) { impl->OnRequests<CheckRequest, CheckResponse>(r); });
  s.area_listener = std::make_unique<ReaderListener>(
      [impl](fdds::DataReader* r) { impl->OnRequests<AreaRequest, AreaResponse>(r); });
  s.scene_thread = std::thread([impl] {
    if (impl->options.oracle_thread_init) impl->options.oracle_thread_init();
    impl->SceneLoop();
  });
  s.health_thread = std::thread([impl] { impl->HealthLoop(); });
  CURB_ASSIGN_OR_RETURN(s.check_reader, s.participant->CreateReader(Endpoint::kCheckRequest, s.check_listener.get()));
  CURB_ASSIGN_OR_RETURN(s.area_reader, s.participant->CreateReader(Endpoint::kGetAreaRequest, s.area_listener.get()));
  CURB_ASSIGN_OR_RETURN(s.scene_reader, s.participant->CreateReader(Endpoint::kScene, s.scene_listener.get()));
  // The ROS 2 graph's record of curbd: one node owning every reader and writer above, so that
  // `ros2 node list` shows it and `ros2 node info` lists its topics and services.
  CURB_ASSIGN_OR_RETURN(s.ros_graph_writer,
                        msgs::AnnounceRosNode(*s.participant, options.ros_distribution, options.ros_namespace,
                                              options.participant.name, {s.scene_reader, s.check_reader, s.area_reader},
                                              s.AllWriters()));
  LogInfo(kComponent, "serving on domain " + std::to_string(options.participant.domain_id) + " with backend " +
                          options.backend + " (" + std::to_string(options.worker_threads) + " workers, queue " +
                          std::to_string(options.queue_capacity) + ")");
  return server;
}

DdsServer::~DdsServer() { Stop(); }

double DdsServer::health_report_age_s() const {
  using Steady = std::chrono::steady_clock;
  const Steady::time_point last(Steady::duration(impl_->last_health_published.load()));
  return std::chrono::duration<double>(Steady::now() - last).count();
}

void DdsServer::Stop() {
  if (!impl_ || impl_->stopped.exchange(true)) return;
  Impl& s = *impl_;
  // Create may have failed before the participant (a bad profile) or the pool existed.
  if (!s.participant) return;
  // No more callbacks: delete the readers first.
  s.participant->Delete(s.scene_reader);
  s.participant->Delete(s.check_reader);
  s.participant->Delete(s.area_reader);
  s.scene_reader = s.check_reader = s.area_reader = nullptr;
  if (s.pool) s.pool->Shutdown();  // answers what is queued
  {
    std::lock_guard<std::mutex> lock(s.scene_mu);
    s.stopping = true;
  }
  s.scene_cv.notify_all();
  if (s.scene_thread.joinable()) s.scene_thread.join();
  {
    std::lock_guard<std::mutex> lock(s.health_mu);  // the loop is waiting, not between check and wait
  }
  s.health_cv.notify_all();
  if (s.health_thread.joinable()) s.health_thread.join();
  s.PublishHealth();  // state kShuttingDown: `stopped` is set
  s.participant.reset();
  LogInfo(kComponent, "stopped");
}

ServiceHealth DdsServer::health() const { return impl_->Snapshot(); }

}  // namespace curb::dds
