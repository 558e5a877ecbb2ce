// A DDS participant configured the Curb way: an optional Fast DDS XML profile file (transports,
// discovery, endpoint QoS), a domain id that overrides the profile's, one publisher, one
// subscriber, and one topic per Curb endpoint (types registered on first use). Its type supports
// decode every received sample through DecodeSample (curb/msgs/sample_decoder.hpp): a sample that
// fails is never handed over as data; TakeNextSample reports it and samples_rejected() counts it.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "curb/core/status.hpp"
#include "curb/msgs/wire.hpp"
#include "curb/msgs/wire_limits.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
class TopicDescription;
class ContentFilteredTopic;
class DataWriter;
class DataReader;
class DataWriterListener;
class DataReaderListener;
struct SampleInfo;
}  // namespace eprosima::fastdds::dds

namespace curb::msgs {

struct ReplyAddress;
class VendorRegistry;

/// How to create a participant.
struct ParticipantOptions {
  int domain_id = 0;               ///< DDS domain, 0..232.
  /// Fast DDS XML profile file; "" uses Fast DDS's defaults (which send discovery multicast
  /// on every interface: tests always pass config/fastdds_loopback.xml).
  std::string profile_file;
  /// Participant profile within the file; ignored when profile_file is "".
  std::string participant_profile = kParticipantProfile;
  std::string name = "curb";       ///< Participant name seen by discovery tools.
  /// DDS partition of every reader and writer ("" = the default partition): endpoints meet only
  /// endpoints of the same partition, so replicas of curbd on one domain serve disjoint sets of
  /// planners. A name (IsPartitionName), never a wildcard pattern.
  std::string partition;
  /// Limits every received sample is decoded under (sample size, counts, strings).
  WireLimits limits;
};

/// True when `name` may be a partition: 1..64 characters of letters, digits, '_', '-', '.' and
/// '/' (no DDS wildcard '*', '?', '[', so that a partition matches itself alone).
bool IsPartitionName(const std::string& name);

/// What TakeNextSample found.
enum class TakeResult {
  kNone,      ///< The reader holds no more samples.
  kSample,    ///< A sample (check SampleInfo::valid_data) was taken into the data object.
  kRejected,  ///< A sample was taken but could not be decoded: see the SampleRejection.
};

/// Why a received sample was dropped.
struct SampleRejection {
  Status status;           ///< kInvalidArgument / kResourceExhausted naming the field or cause.
  std::string request_id;  ///< The request_id of a request, when the preflight read it.
};

/// Owns a DomainParticipant and every entity created through it. Thread-safe.
class Participant {
 public:
  /// Loads the profile file (once per process and path), creates the participant, its
  /// publisher and subscriber. kInvalidArgument naming the file or profile when they cannot
  /// be used, kUnavailable when Fast DDS refuses to create an entity.
  static Result<std::unique_ptr<Participant>> Create(const ParticipantOptions& options);

  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  /// Deletes every entity (readers and writers first). Owners must delete their readers (which
  /// stops their listeners) before destroying the listener objects.
  ~Participant();

  /// A writer on the endpoint's topic with the endpoint's QoS (XML profile or code default).
  Result<eprosima::fastdds::dds::DataWriter*> CreateWriter(
      Endpoint endpoint, eprosima::fastdds::dds::DataWriterListener* listener = nullptr);
  /// A writer with the endpoint's type and QoS on the topic `topic_name` instead of the
  /// endpoint's own (the time slices of the grid: rt/curb/drivable_area/grid/t<k>).
  Result<eprosima::fastdds::dds::DataWriter*> CreateWriterOn(Endpoint endpoint, const std::string& topic_name);
  /// A reader on the endpoint's topic with the endpoint's QoS (XML profile or code default).
  Result<eprosima::fastdds::dds::DataReader*> CreateReader(
      Endpoint endpoint, eprosima::fastdds::dds::DataReaderListener* listener = nullptr);
  /// A reader of a service's replies (kCheckReply, kGetAreaReply) that receives only the replies
  /// addressed to it (curb/msgs/service_mapping.hpp): its topic is a content-filtered topic of
  /// class kReplyFilterClass, so a Fast DDS curbd sends it no other requester's reply. Writers
  /// that do not filter send it every reply: the requester must check the related identity
  /// itself (curb's client does), as Fast DDS 2.9 did not evaluate the filter on the reader's
  /// side when measured (curb/msgs/replica_choice.hpp). The requester names this reader in its
  /// requests' related_sample_identity.
  Result<eprosima::fastdds::dds::DataReader*> CreateReplyReader(
      Endpoint endpoint, eprosima::fastdds::dds::DataReaderListener* listener = nullptr);
  /// A writer of pre-serialized samples (a std::vector<std::uint8_t> holding the encapsulation
  /// header and the CDR bytes) on a topic outside Curb's endpoints, for samples whose layout is
  /// chosen at run time (the ROS graph's ParticipantEntitiesInfo, curb/msgs/ros_graph.hpp).
  /// Reliable, keep last 1; `transient_local` as asked. Payloads up to 64 KiB.
  Result<eprosima::fastdds::dds::DataWriter*> CreateSerializedWriter(const std::string& topic,
                                                                     const std::string& type_name,
                                                                     bool transient_local);
  /// Deletes a writer or reader created here (no-op for nullptr).
  void Delete(eprosima::fastdds::dds::DataWriter* writer);
  void Delete(eprosima::fastdds::dds::DataReader* reader);

  /// The domain id in use.
  int domain_id() const { return domain_id_; }
  /// Samples received by any reader of this participant that could not be decoded.
  std::uint64_t samples_rejected() const { return samples_rejected_.load(); }

 private:
  Participant() = default;
  Result<eprosima::fastdds::dds::Topic*> TopicFor(Endpoint endpoint);
  Result<eprosima::fastdds::dds::DataWriter*> CreateWriterFor(Endpoint endpoint, eprosima::fastdds::dds::Topic* topic,
                                                              eprosima::fastdds::dds::DataWriterListener* listener);
  Result<eprosima::fastdds::dds::DataReader*> CreateReaderOn(Endpoint endpoint,
                                                             eprosima::fastdds::dds::TopicDescription* topic,
                                                             eprosima::fastdds::dds::DataReaderListener* listener);

  std::mutex mu_;
  int domain_id_ = 0;
  WireLimits limits_;
  std::atomic<std::uint64_t> samples_rejected_{0};
  bool use_profiles_ = false;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::unique_ptr<VendorRegistry> vendors_;  // the participant's listener: outlives it
  std::map<Endpoint, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> extra_topics_;  // CreateWriterOn's
  /// The content-filtered topic of each reply reader, deleted with it.
  std::map<eprosima::fastdds::dds::DataReader*, eprosima::fastdds::dds::ContentFilteredTopic*> reply_topics_;
  int next_reply_topic_ = 0;
};

/// The rate limit of the log lines about rejected samples (curbd's and the client's): at most one
/// line a second; a line says how many rejections went unlogged since the previous one.
/// Thread-safe.
class RejectionLog {
 public:
  /// The line for a sample rejected on `reader` ("<topic>: dropped a sample from <writer GUID>:
  /// <status> (N more since the last line)"), or "" when a line was given less than a second ago.
  std::string Line(eprosima::fastdds::dds::DataReader* reader, const eprosima::fastdds::dds::SampleInfo& info,
                   const Status& status);

 private:
  std::mutex mu_;
  std::chrono::steady_clock::time_point next_{};
  std::uint64_t unlogged_ = 0;
};

/// Takes the next sample of `reader` (created by a Participant) into `data`, an object of the
/// endpoint's generated type. kRejected: the sample was removed from the reader but could not be
/// decoded; `data` is default-constructed, `info` describes the sample (its writer in
/// info->sample_identity), `rejection` says why. With `reply_to`, also where the reply to the
/// sample goes (curb/msgs/service_mapping.hpp): for a request, in its writer's service mapping,
/// whose request header, if any, was stripped before decoding (so requests must be taken through
/// this function: a plain take_next_sample decodes every request as an ordinary sample). Never
/// throws.
TakeResult TakeNextSample(eprosima::fastdds::dds::DataReader* reader, void* data,
                          eprosima::fastdds::dds::SampleInfo* info, SampleRejection* rejection,
                          ReplyAddress* reply_to = nullptr);

/// Takes samples of `reader` into `data` until one decodes (true) or none is left (false);
/// `on_rejected` runs for each sample that could not be decoded (`info` describes it, `reply_to`
/// its reply's address).
bool TakeNextDecoded(eprosima::fastdds::dds::DataReader* reader, void* data, eprosima::fastdds::dds::SampleInfo* info,
                     const std::function<void(const SampleRejection&)>& on_rejected,
                     ReplyAddress* reply_to = nullptr);

/// Writes `reply` (of the writer's reply type) with `address`: its related_sample_identity is
/// address.related and, in the kRequestHeader mapping, its payload starts with address.header.
/// False when Fast DDS refused the write.
bool WriteReply(eprosima::fastdds::dds::DataWriter* writer, void* reply, const ReplyAddress& address);

}  // namespace curb::msgs
