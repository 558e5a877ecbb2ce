#include "curb/client/client.hpp"

#include <atomic>
#include <condition_variable>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/WriteParams.h>
#include <map>
#include <mutex>
#include <cstdio>
#include <optional>
#include <thread>
#include <unistd.h>

#include "curb/msgs/convert.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/msgs/replica_choice.hpp"
#include "curb/msgs/service.hpp"
#include "curb/msgs/wire.hpp"

namespace curb::client {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

using Clock = std::chrono::system_clock;
using SteadyClock = std::chrono::steady_clock;
using msgs::AreaRequest;
using msgs::AreaResponse;
using msgs::CheckRequest;
using msgs::CheckResponse;
using msgs::ReaderListener;

namespace {

// One stderr line per dropped sample, at most one per second per process: a planner must
// notice a misbehaving participant without its log being flooded by it.
void LogRejected(fdds::DataReader* reader, const fdds::SampleInfo& info, const Status& status) {
  static msgs::RejectionLog log;
  const std::string line = log.Line(reader, info, status);
  if (!line.empty()) std::fprintf(stderr, "curb::client: %s\n", line.c_str());
}

// Takes the next sample that decodes (rejected ones are logged, counted by the participant and
// skipped); false when the reader holds no more.
bool TakeDecoded(fdds::DataReader* reader, void* data, fdds::SampleInfo* info) {
  return msgs::TakeNextDecoded(reader, data, info, [&](const msgs::SampleRejection& rejection) {
    LogRejected(reader, *info, rejection.status);
  });
}

// Sends the requests of one service as rmw_fastrtps does (the reply reader's GUID in each
// request's related_sample_identity, curb/msgs/service_mapping.hpp), dispatches the replies to
// the pending requests by sequence number (a reply names this client's reply reader, or its
// request writer when the server uses the fallback mapping) and fails the requests whose time ran
// out. Decode turns a reply into the caller's value or error.
template <typename Request, typename Response, typename Value>
class Requester {
 public:
  using Decode = std::function<Result<Value>(const Response&, double round_trip_s)>;

  Requester(msgs::Participant* participant, msgs::Endpoint request_ep, msgs::Endpoint reply_ep, Decode decode,
            const char* service)
      : participant_(participant), request_ep_(request_ep), reply_ep_(reply_ep), decode_(std::move(decode)),
        service_(service),
        listener_([this](fdds::DataReader* r) { OnReplies(r); },
                  [this](const rtps::GUID_t& writer, int still_matched) { OnWriterLost(writer, still_matched); }) {}

  ~Requester() { Close(); }

  Status Open() {
    CURB_ASSIGN_OR_RETURN(writer_, participant_->CreateWriter(request_ep_));
    CURB_ASSIGN_OR_RETURN(reader_, participant_->CreateReplyReader(reply_ep_, &listener_));
    reader_guid_ = reader_->guid();
    writer_guid_ = writer_->guid();
    return Status::Ok();
  }

  // Deletes the endpoints and fails what is still pending with kAborted.
  void Close() {
    participant_->Delete(reader_);
    participant_->Delete(writer_);
    reader_ = nullptr;
    writer_ = nullptr;
    std::map<rtps::SequenceNumber_t, Pending> left;
    {
      std::lock_guard<std::mutex> lock(mu_);
      left.swap(pending_);
    }
    for (auto& [id, p] : left) p.promise.set_value(AbortedError(std::string(service_) + ": the client was closed"));
  }

  // The requests go to the replica whose participant has GUID prefix `replica`, or nowhere (none
  // known: Send answers kUnavailable).
  void SetReplica(const std::optional<rtps::GuidPrefix_t>& replica) {
    std::lock_guard<std::mutex> lock(mu_);
    replica_ = replica;
    if (replica) replica_tag_ = msgs::ReplicaTag(*replica);
  }

  // A server's reply writer went away (curbd stopped, or its lease expired after a crash): when it
  // was the chosen replica's or the last one, the pending requests will get no reply, so they fail
  // now with kUnavailable.
  void OnWriterLost(const rtps::GUID_t& writer, int still_matched) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (still_matched > 0 && (!replica_ || writer.guidPrefix != *replica_)) return;
    }
    OnServerLost();
  }

  void OnServerLost() {
    std::map<rtps::SequenceNumber_t, Pending> left;
    {
      std::lock_guard<std::mutex> lock(mu_);
      left.swap(pending_);
    }
    for (auto& [id, p] : left) {
      p.promise.set_value(UnavailableError(std::string(service_) + ": curbd went away on domain " +
                                           std::to_string(participant_->domain_id()) +
                                           " before it replied"));
    }
  }

  // Replies that matched no pending request (another client's, or one whose caller gave up).
  std::uint64_t unmatched_replies() const { return unmatched_replies_.load(); }

  // The GUID of the reply reader, which the requests name (after Open).
  const rtps::GUID_t& reader_guid() const { return reader_guid_; }

  bool Matched() const {
    if (writer_ == nullptr || reader_ == nullptr) return false;
    fdds::PublicationMatchedStatus pub;
    fdds::SubscriptionMatchedStatus sub;
    writer_->get_publication_matched_status(pub);
    reader_->get_subscription_matched_status(sub);
    return pub.current_count > 0 && sub.current_count > 0;
  }

  // Sends a request; the future is fulfilled by the reply or by Expire at `give_up`.
  // `probe`: only the arrival of a reply matters (its content is ignored; the result is OK).
  std::future<Result<Value>> Send(Request& request, SteadyClock::time_point give_up, bool probe = false) {
    Pending p;
    p.probe = probe;
    p.give_up = give_up;
    p.sent = SteadyClock::now();
    std::future<Result<Value>> future = p.promise.get_future();
    if (!Matched()) {
      p.promise.set_value(UnavailableError(std::string(service_) + ": no curbd server is matched on domain " +
                                           std::to_string(participant_->domain_id())));
      return future;
    }
    rtps::WriteParams wp;
    wp.related_sample_identity().writer_guid(reader_guid_);
    // Held across the write so that a fast reply cannot arrive before the request is pending.
    std::lock_guard<std::mutex> lock(mu_);
    if (!replica_) {
      p.promise.set_value(UnavailableError(std::string(service_) + ": no curbd replica has reported its health on domain " +
                                           std::to_string(participant_->domain_id()) + " yet"));
      return future;
    }
    wp.related_sample_identity().sequence_number(replica_tag_);
    if (!writer_->write(&request, wp)) {
      p.promise.set_value(UnavailableError(std::string(service_) + ": writing the request failed"));
      return future;
    }
    pending_.emplace(wp.sample_identity().sequence_number(), std::move(p));
    return future;
  }

  // Fails the requests whose give-up time has passed; returns the earliest remaining one.
  std::optional<SteadyClock::time_point> Expire(SteadyClock::time_point now) {
    std::vector<Pending> expired;
    std::optional<SteadyClock::time_point> next;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (auto it = pending_.begin(); it != pending_.end();) {
        if (it->second.give_up <= now) {
          expired.push_back(std::move(it->second));
          it = pending_.erase(it);
        } else {
          if (!next || it->second.give_up < *next) next = it->second.give_up;
          ++it;
        }
      }
    }
    for (auto& p : expired) {
      const double waited_ms = std::chrono::duration<double, std::milli>(now - p.sent).count();
      p.promise.set_value(DeadlineExceededError(std::string(service_) + ": no reply from curbd within " +
                                                std::to_string(waited_ms) + " ms"));
    }
    return next;
  }

 private:
  struct Pending {
    std::promise<Result<Value>> promise;
    SteadyClock::time_point give_up;
    SteadyClock::time_point sent;
    bool probe = false;
  };

  void OnReplies(fdds::DataReader* reader) {
    for (;;) {
      Response response;
      fdds::SampleInfo info;
      if (!TakeDecoded(reader, &response, &info)) return;
      if (!info.valid_data) continue;
      std::optional<Pending> p;
      {
        std::lock_guard<std::mutex> lock(mu_);
        const rtps::GUID_t& to = info.related_sample_identity.writer_guid();
        auto it = to == reader_guid_ || to == writer_guid_
                      ? pending_.find(info.related_sample_identity.sequence_number())
                      : pending_.end();
        if (it == pending_.end()) {  // another client's reply, or one we gave up on: never returned
          ++unmatched_replies_;
          continue;
        }
        p.emplace(std::move(it->second));
        pending_.erase(it);
      }
      const double rtt = std::chrono::duration<double>(SteadyClock::now() - p->sent).count();
      if (p->probe) {
        p->promise.set_value(Value{});
      } else {
        p->promise.set_value(decode_(response, rtt));
      }
    }
  }

  msgs::Participant* participant_;
  msgs::Endpoint request_ep_, reply_ep_;
  Decode decode_;
  const char* service_;
  ReaderListener listener_;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
  std::mutex mu_;
  rtps::GUID_t reader_guid_, writer_guid_;
  std::optional<rtps::GuidPrefix_t> replica_;  // where requests go (RendezvousChoice)
  rtps::SequenceNumber_t replica_tag_;          // ReplicaTag(*replica_)
  std::map<rtps::SequenceNumber_t, Pending> pending_;
  std::atomic<std::uint64_t> unmatched_replies_{0};
};

template <typename T>
std::future<Result<T>> Ready(Status status) {
  std::promise<Result<T>> p;
  p.set_value(std::move(status));
  return p.get_future();
}

}  // namespace

struct Client::Impl {
  ClientOptions options;
  msgs::WireLimits limits;
  std::unique_ptr<msgs::Participant> participant;
  std::unique_ptr<Requester<CheckRequest, CheckResponse, CheckReply>> check;
  std::unique_ptr<Requester<AreaRequest, AreaResponse, DrivableMask>> area;
  std::atomic<std::uint64_t> next_request{1};

  std::mutex scene_mu;
  fdds::DataWriter* scene_writer = nullptr;

  // Drivable-area subscriptions.
  std::mutex sub_mu;  // guards callbacks and area_reader creation
  std::map<int, std::function<void(const DrivableMask&)>> callbacks;
  int next_sub = 1;
  fdds::DataReader* area_reader = nullptr;
  std::unique_ptr<ReaderListener> area_listener;

  // Health, per curbd replica (participant GUID prefix of the health writer), and the replica
  // this client's requests go to (RendezvousChoice among those whose health writer is matched).
  fdds::DataReader* health_reader = nullptr;
  std::unique_ptr<ReaderListener> health_listener;
  std::mutex health_mu;
  std::condition_variable health_cv;
  std::map<rtps::GuidPrefix_t, ServiceHealth> replicas;
  std::optional<rtps::GuidPrefix_t> chosen;
  std::optional<ServiceHealth> latest_health;  // of any replica: for a read-only client

  // Deadline reaper.
  std::mutex reaper_mu;
  std::condition_variable reaper_cv;
  bool stopping = false;
  // When the reaper wakes next, and whether a request needs it earlier (guarded by reaper_mu).
  SteadyClock::time_point reaper_wake = SteadyClock::time_point::max();
  bool reaper_kick = false;
  std::thread reaper;

  // "<name>-<pid>.<client number in this process>-<request number>": unique on the host.
  std::string NextId() {
    return options.name + "-" + std::to_string(getpid()) + "." + std::to_string(instance) + "-" +
           std::to_string(next_request++);
  }
  int instance = 0;

  bool HasReplica() {
    std::lock_guard<std::mutex> lock(health_mu);
    return chosen.has_value();
  }

  SteadyClock::time_point GiveUp(std::chrono::nanoseconds timeout) const {
    return SteadyClock::now() + timeout + options.deadline_grace;
  }

  // Wakes the reaper only when `give_up` is earlier than its next planned wake-up (a wake-up per
  // request would cost a context switch on the request's critical path).
  void WakeReaper(SteadyClock::time_point give_up) {
    {
      std::lock_guard<std::mutex> lock(reaper_mu);
      if (give_up >= reaper_wake) return;
      reaper_wake = give_up;
      reaper_kick = true;
    }
    reaper_cv.notify_all();
  }

  void ReaperLoop() {
    std::unique_lock<std::mutex> lock(reaper_mu);
    while (!stopping) {
      lock.unlock();
      const auto now = SteadyClock::now();
      auto a = check->Expire(now);
      auto b = area->Expire(now);
      lock.lock();
      if (stopping) break;
      std::optional<SteadyClock::time_point> next = a;
      if (b && (!next || *b < *next)) next = b;
      // Wake at the earliest give-up time, and at least every 100 ms (new requests notify).
      const auto until = next ? std::min(*next, now + std::chrono::milliseconds(100))
                              : now + std::chrono::milliseconds(100);
      reaper_wake = until;
      reaper_cv.wait_until(lock, until, [this] { return stopping || reaper_kick; });
      // Until the next plan, every new request wakes it (Expire may not see it).
      reaper_kick = false;
      reaper_wake = SteadyClock::time_point::max();
    }
  }

  void OnAreas(fdds::DataReader* reader) {
    for (;;) {
      msgs::wire::DrivableArea wire;
      fdds::SampleInfo info;
      if (!TakeDecoded(reader, &wire, &info)) return;
      if (!info.valid_data) continue;
      DrivableMask mask;
      if (!msgs::FromWire(wire, limits, "drivable_area", &mask).ok()) continue;
      std::lock_guard<std::mutex> lock(sub_mu);
      for (auto& [id, cb] : callbacks) cb(mask);
    }
  }

  void OnHealth(fdds::DataReader* reader) {
    for (;;) {
      msgs::wire::Health w;
      fdds::SampleInfo info;
      if (!TakeDecoded(reader, &w, &info)) return;
      if (!info.valid_data) continue;
      ServiceHealth h;
      if (!msgs::FromWire(w, limits, "health", &h).ok()) continue;
      {
        std::lock_guard<std::mutex> lock(health_mu);
        const bool known = replicas.count(info.sample_identity.writer_guid().guidPrefix) > 0;
        replicas[info.sample_identity.writer_guid().guidPrefix] = h;
        latest_health = h;
        if (!known) Rechoose();
      }
      health_cv.notify_all();
    }
  }

  // A health writer went away: its replica serves no more.
  void OnHealthWriterLost(const rtps::GUID_t& writer) {
    {
      std::lock_guard<std::mutex> lock(health_mu);
      if (replicas.erase(writer.guidPrefix) == 0) return;
      Rechoose();
    }
    health_cv.notify_all();
  }

  // Chooses the replica of this client's requests anew among the known ones (health_mu held).
  void Rechoose() {
    std::optional<rtps::GuidPrefix_t> next;
    if (!replicas.empty() && check && !options.read_only) {
      std::vector<rtps::GuidPrefix_t> known;
      for (const auto& [prefix, h] : replicas) known.push_back(prefix);
      next = msgs::RendezvousChoice(check->reader_guid(), known);
    }
    if (next == chosen) return;
    chosen = next;
    if (check) check->SetReplica(chosen);
    if (area) area->SetReplica(chosen);
  }
};

Result<std::unique_ptr<Client>> Client::Create(const ClientOptions& options) {
  std::unique_ptr<Client> client(new Client());
  client->impl_ = std::make_unique<Impl>();
  Impl& s = *client->impl_;
  static std::atomic<int> instances{0};
  s.instance = ++instances;
  s.options = options;
  s.limits.max_grid_cells = options.max_grid_cells;
  s.limits.max_slices = options.max_slices;
  s.limits.max_sample_bytes = options.max_sample_bytes;
  msgs::ParticipantOptions po;
  po.domain_id = options.domain_id;
  po.profile_file = options.profile_file;
  po.participant_profile = options.participant_profile;
  po.name = options.name;
  po.partition = options.partition;
  po.limits = s.limits;
  CURB_ASSIGN_OR_RETURN(s.participant, msgs::Participant::Create(po));
  const msgs::WireLimits limits = s.limits;
  s.check = std::make_unique<Requester<CheckRequest, CheckResponse, CheckReply>>(
      s.participant.get(), msgs::Endpoint::kCheckRequest, msgs::Endpoint::kCheckReply,
      [](const CheckResponse& r, double rtt) -> Result<CheckReply> {
        CURB_RETURN_IF_ERROR(msgs::FromWire(r.status()));
        CheckReply reply;
        CURB_RETURN_IF_ERROR(msgs::FromWire(r.verdicts(), "verdicts", &reply.verdicts));
        reply.request_id = r.request_id();
        reply.round_trip_s = rtt;
        if (!(r.queue_time_s() >= 0.0 && r.queue_time_s() < 1e6) ||
            !(r.compute_time_s() >= 0.0 && r.compute_time_s() < 1e6)) {
          return InternalError("check_trajectories: the reply's queue_time_s " + std::to_string(r.queue_time_s()) +
                               " or compute_time_s " + std::to_string(r.compute_time_s()) +
                               " is not a duration in 0..1e6 s");
        }
        reply.queue_time_s = r.queue_time_s();
        reply.compute_time_s = r.compute_time_s();
        return reply;
      },
      "check_trajectories");
  s.area = std::make_unique<Requester<AreaRequest, AreaResponse, DrivableMask>>(
      s.participant.get(), msgs::Endpoint::kGetAreaRequest, msgs::Endpoint::kGetAreaReply,
      [limits](const AreaResponse& r, double) -> Result<DrivableMask> {
        CURB_RETURN_IF_ERROR(msgs::FromWire(r.status()));
        DrivableMask mask;
        CURB_RETURN_IF_ERROR(msgs::FromWire(r.area(), limits, "area", &mask));
        return mask;
      },
      "get_drivable_area");
  if (!options.read_only) {
    CURB_RETURN_IF_ERROR(s.check->Open());
    CURB_RETURN_IF_ERROR(s.area->Open());
    CURB_ASSIGN_OR_RETURN(s.scene_writer, s.participant->CreateWriter(msgs::Endpoint::kScene));
  }
  Impl* impl = &s;
  s.health_listener = std::make_unique<ReaderListener>(
      [impl](fdds::DataReader* r) { impl->OnHealth(r); },
      [impl](const rtps::GUID_t& writer, int) { impl->OnHealthWriterLost(writer); });
  CURB_ASSIGN_OR_RETURN(s.health_reader,
                        s.participant->CreateReader(msgs::Endpoint::kHealth, s.health_listener.get()));
  s.reaper = std::thread([impl] { impl->ReaperLoop(); });
  return client;
}

Client::~Client() {
  if (!impl_) return;
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lock(s.reaper_mu);
    s.stopping = true;
  }
  s.reaper_cv.notify_all();
  if (s.reaper.joinable()) s.reaper.join();
  if (s.participant) {
    s.participant->Delete(s.area_reader);
    s.participant->Delete(s.health_reader);
  }
  if (s.check) s.check->Close();
  if (s.area) s.area->Close();
  s.participant.reset();
}

namespace {
Status ReadOnlyError(const char* what) {
  return FailedPreconditionError(std::string(what) + ": this client is read-only (ClientOptions::read_only)");
}
}  // namespace

Status Client::WaitForServer(std::chrono::nanoseconds timeout) {
  if (impl_->options.read_only) return ReadOnlyError("WaitForServer");
  const auto until = SteadyClock::now() + timeout;
  const auto unavailable = [&] {
    return UnavailableError("no curbd server answered on domain " + std::to_string(impl_->options.domain_id) +
                            " within " + std::to_string(std::chrono::duration<double>(timeout).count()) + " s");
  };
  // 1. Both services matched from this side, and a replica chosen (from its health reports).
  while (!(impl_->check->Matched() && impl_->area->Matched() && impl_->HasReplica())) {
    if (SteadyClock::now() >= until) return unavailable();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // 2. A handshake per service (msgs::HandshakeDeadline): curbd answers it at once; its arrival
  // proves that the server's reply writer reaches this client too (discovery is not symmetric in
  // time).
  const msgs::wire::Time past = msgs::HandshakeDeadline();
  for (;;) {
    const auto attempt_until = std::min(until, SteadyClock::now() + std::chrono::milliseconds(500));
    CheckRequest check_probe;
    check_probe.request_id(impl_->NextId() + "-probe");
    check_probe.deadline(past);
    AreaRequest area_probe;
    area_probe.request_id(impl_->NextId() + "-probe");
    area_probe.deadline(past);
    auto a = impl_->check->Send(check_probe, attempt_until, true);
    auto b = impl_->area->Send(area_probe, attempt_until, true);
    impl_->WakeReaper(attempt_until);
    const bool ok_a = a.get().ok();
    const bool ok_b = b.get().ok();
    if (ok_a && ok_b) return Status::Ok();
    if (SteadyClock::now() >= until) return unavailable();
  }
}

std::future<Result<CheckReply>> Client::CheckAsync(const Scene& scene, const std::vector<Trajectory>& candidates,
                                                   std::chrono::nanoseconds timeout, const CheckOptions& options) {
  if (impl_->options.read_only) return Ready<CheckReply>(ReadOnlyError("check_trajectories"));
  // Written (serialized) before Send returns: one per thread, reused, its vectors keep their
  // capacity from one request to the next.
  thread_local CheckRequest req;
  req.request_id(impl_->NextId());
  msgs::ToWire(scene, &req.scene());
  msgs::ToWire(candidates, &req.candidates());
  req.stop_at_first_violation(options.stop_at_first_violation);
  req.relaxed(options.relaxed);
  const double deadline_s =
      std::chrono::duration<double>((Clock::now() + timeout).time_since_epoch()).count();
  req.deadline(msgs::TimeToWire(deadline_s));
  const auto give_up = impl_->GiveUp(timeout);
  auto future = impl_->check->Send(req, give_up);
  impl_->WakeReaper(give_up);
  return future;
}

Result<CheckReply> Client::Check(const Scene& scene, const std::vector<Trajectory>& candidates,
                                 std::chrono::nanoseconds timeout, const CheckOptions& options) {
  return CheckAsync(scene, candidates, timeout, options).get();
}

std::future<Result<DrivableMask>> Client::GetDrivableAreaAsync(const Scene& scene, std::chrono::nanoseconds timeout) {
  if (impl_->options.read_only) return Ready<DrivableMask>(ReadOnlyError("get_drivable_area"));
  thread_local AreaRequest req;  // as in CheckAsync
  req.request_id(impl_->NextId());
  msgs::ToWire(scene, &req.scene());
  const double deadline_s =
      std::chrono::duration<double>((Clock::now() + timeout).time_since_epoch()).count();
  req.deadline(msgs::TimeToWire(deadline_s));
  const auto give_up = impl_->GiveUp(timeout);
  auto future = impl_->area->Send(req, give_up);
  impl_->WakeReaper(give_up);
  return future;
}

Result<DrivableMask> Client::GetDrivableArea(const Scene& scene, std::chrono::nanoseconds timeout) {
  return GetDrivableAreaAsync(scene, timeout).get();
}

Status Client::PublishScene(const Scene& scene) {
  if (impl_->options.read_only) return ReadOnlyError("rt/curb/scene");
  msgs::wire::Scene wire;
  msgs::ToWire(scene, &wire);
  std::lock_guard<std::mutex> lock(impl_->scene_mu);
  if (!impl_->scene_writer->write(&wire)) return UnavailableError("rt/curb/scene: write failed");
  return Status::Ok();
}

Result<int> Client::SubscribeDrivableArea(std::function<void(const DrivableMask&)> callback) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lock(s.sub_mu);
  const int id = s.next_sub++;
  s.callbacks[id] = std::move(callback);
  if (s.area_reader == nullptr) {
    Impl* impl = &s;
    s.area_listener = std::make_unique<ReaderListener>([impl](fdds::DataReader* r) { impl->OnAreas(r); });
    auto reader = s.participant->CreateReader(msgs::Endpoint::kDrivableArea, s.area_listener.get());
    if (!reader.ok()) {
      s.callbacks.erase(id);
      return reader.status();
    }
    s.area_reader = *reader;
    // Give discovery a moment so that the next area curbd publishes reaches this reader.
    const auto until = SteadyClock::now() + s.options.subscribe_match_timeout;
    fdds::SubscriptionMatchedStatus matched;
    while (s.area_reader->get_subscription_matched_status(matched) == ReturnCode_t::RETCODE_OK &&
           matched.current_count == 0 && SteadyClock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  return id;
}

void Client::Unsubscribe(int subscription_id) {
  std::lock_guard<std::mutex> lock(impl_->sub_mu);
  impl_->callbacks.erase(subscription_id);
}

std::uint64_t Client::samples_rejected() const { return impl_->participant->samples_rejected(); }

std::uint64_t Client::unmatched_replies() const {
  return impl_->check->unmatched_replies() + impl_->area->unmatched_replies();
}

Result<ServiceHealth> Client::GetHealth(std::chrono::nanoseconds timeout) {
  // The chosen replica's latest report (a read-only client, which chooses none: any replica's).
  Impl& s = *impl_;
  std::unique_lock<std::mutex> lock(s.health_mu);
  const auto report = [&s]() -> const ServiceHealth* {
    if (s.chosen) {
      auto it = s.replicas.find(*s.chosen);
      return it == s.replicas.end() ? nullptr : &it->second;
    }
    return s.options.read_only && s.latest_health ? &*s.latest_health : nullptr;
  };
  if (!s.health_cv.wait_for(lock, timeout, [&] { return report() != nullptr; })) {
    return UnavailableError("no health report from curbd on domain " + std::to_string(s.options.domain_id));
  }
  return *report();
}

RemoteOracle::RemoteOracle(std::shared_ptr<Client> client, std::chrono::nanoseconds timeout)
    : client_(std::move(client)), timeout_(timeout) {}

Result<std::vector<TrajectoryVerdict>> RemoteOracle::Check(const Scene& scene, const RoadModel& road,
                                                           const std::vector<Trajectory>& trajectories,
                                                           const CheckOptions& options) {
  CURB_ASSIGN_OR_RETURN(CheckReply reply, client_->Check(scene, trajectories, timeout_, options));
  if (reply.verdicts.size() != trajectories.size()) {
    return InternalError("curbd answered " + std::to_string(reply.verdicts.size()) + " verdicts for " +
                         std::to_string(trajectories.size()) + " trajectories");
  }
  return std::move(reply.verdicts);
}

Result<DrivableMask> RemoteOracle::DrivableArea(const Scene& scene, const RoadModel& road) {
  return client_->GetDrivableArea(scene, timeout_);
}

}  // namespace curb::client
