#include "curb/msgs/participant.hpp"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/dds/topic/TopicDescription.hpp>
#include <fastdds/rtps/common/WriteParams.h>
#include <cstring>
#include <fstream>
#include <sstream>
#include <set>

#include "curb/msgs/sample_decoder.hpp"
#include "curb/msgs/service.hpp"
#include "curb/msgs/service_mapping.hpp"
#include "curb_msgs/msg/DrivableAreaPubSubTypes.h"
#include "curb_msgs/msg/HealthPubSubTypes.h"
#include "curb_msgs/msg/ScenePubSubTypes.h"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curb_msgs/srv/GetDrivableAreaPubSubTypes.h"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"

namespace curb::msgs {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

// The DDS vendor of every participant discovered (PID_VENDORID of its announcement), which
// decides the service mapping of its requests.
class VendorRegistry final : public fdds::DomainParticipantListener {
 public:
  void on_participant_discovery(fdds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mu_);
    switch (info.status) {
      case rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT:
        vendors_[info.info.m_guid.guidPrefix] = info.info.m_VendorId;
        break;
      case rtps::ParticipantDiscoveryInfo::REMOVED_PARTICIPANT:
      case rtps::ParticipantDiscoveryInfo::DROPPED_PARTICIPANT:
        vendors_.erase(info.info.m_guid.guidPrefix);
        break;
      default:
        break;
    }
  }

  /// The mapping of the requests of `writer`: by its participant's announced vendor, or, for a
  /// participant not (or no longer) known, by the vendor id RTPS 2.3 (9.3.1.5) puts in the first
  /// two bytes of every GUID prefix.
  ServiceMapping MappingOf(const rtps::GUID_t& writer) const {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (auto it = vendors_.find(writer.guidPrefix); it != vendors_.end()) return MappingOfVendor(it->second);
    }
    rtps::VendorId_t from_prefix;
    from_prefix[0] = writer.guidPrefix.value[0];
    from_prefix[1] = writer.guidPrefix.value[1];
    return MappingOfVendor(from_prefix);
  }

 private:
  mutable std::mutex mu_;
  std::map<rtps::GuidPrefix_t, rtps::VendorId_t> vendors_;
};

namespace {

// The rejection of the last sample this thread's take decoded (Fast DDS deserializes inside
// take_next_sample, on the calling thread).
struct ThreadRejection {
  bool pending = false;
  SampleRejection rejection;
};
ThreadRejection& LastRejection() {
  thread_local ThreadRejection r;
  return r;
}

bool IsRequest(Endpoint endpoint) {
  return endpoint == Endpoint::kCheckRequest || endpoint == Endpoint::kGetAreaRequest;
}
bool IsReply(Endpoint endpoint) { return endpoint == Endpoint::kCheckReply || endpoint == Endpoint::kGetAreaReply; }

// The last request sample this thread's take deserialized, kept until TakeNextSample knows its
// writer: a request of a Cyclone DDS writer carries rmw_cyclonedds's header
// (curb/msgs/service_mapping.hpp) and is decoded again without it.
struct ThreadRequest {
  bool pending = false;
  Endpoint endpoint = Endpoint::kCheckRequest;
  const WireLimits* limits = nullptr;
  std::atomic<std::uint64_t>* rejected = nullptr;
  const VendorRegistry* vendors = nullptr;
  std::vector<std::uint8_t> bytes;
  Status plain;            // the decode as an ordinary sample
  std::string request_id;  // read by that decode's preflight
};
ThreadRequest& LastRequest() {
  thread_local ThreadRequest r;
  return r;
}

// The header the next reply this thread serializes starts with (WriteReply).
struct ThreadReplyHeader {
  bool pending = false;
  RequestHeader header;
};
ThreadReplyHeader& NextReplyHeader() {
  thread_local ThreadReplyHeader h;
  return h;
}

// The generated type support with its deserializer replaced by DecodeSample: the generated one
// lets fastcdr's exceptions escape into the reader's thread (aborting the process). A sample
// that fails is reported as deserialized (a default-constructed value), with the rejection left
// for TakeNextSample on this thread: Fast DDS would otherwise drop it without its SampleInfo, and
// a request could not be answered with the reason. A request is decoded as an ordinary sample and
// its bytes kept for TakeNextSample, which decides by its writer's vendor; a reply is written with
// the request header WriteReply put in front, if any.
template <typename Generated>
class GuardedType final : public Generated {
 public:
  GuardedType(Endpoint endpoint, const WireLimits* limits, std::atomic<std::uint64_t>* rejected,
              const VendorRegistry* vendors)
      : endpoint_(endpoint), limits_(limits), rejected_(rejected), vendors_(vendors) {}

  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    PreflightInfo info;
    Status status = DecodeSample(endpoint_, payload->data, payload->length, *limits_, data, &info);
    if (IsRequest(endpoint_)) {
      ThreadRequest& last = LastRequest();
      last.pending = true;
      last.endpoint = endpoint_;
      last.limits = limits_;
      last.rejected = rejected_;
      last.vendors = vendors_;
      last.bytes.assign(payload->data, payload->data + payload->length);
      last.plain = std::move(status);
      last.request_id = std::move(info.request_id);
      return true;
    }
    if (status.ok()) return true;
    rejected_->fetch_add(1);
    ThreadRejection& last = LastRejection();
    last.pending = true;
    last.rejection.status = std::move(status);
    last.rejection.request_id = std::move(info.request_id);
    return true;
  }

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    if (!Generated::serialize(data, payload)) return false;
    ThreadReplyHeader& next = NextReplyHeader();
    if (!IsReply(endpoint_) || !next.pending) return true;
    return InsertRequestHeader(next.header, payload->data, &payload->length, payload->max_size).ok();
  }

  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    std::function<std::uint32_t()> plain = Generated::getSerializedSizeProvider(data);
    if (!IsReply(endpoint_) || !NextReplyHeader().pending) return plain;
    return [plain] { return plain() + static_cast<std::uint32_t>(kRequestHeaderBytes); };
  }

 private:
  Endpoint endpoint_;
  const WireLimits* limits_;
  std::atomic<std::uint64_t>* rejected_;
  const VendorRegistry* vendors_;
};

// A type support that writes the bytes it is given (a std::vector<std::uint8_t>: encapsulation
// header and CDR) and reads nothing (CreateSerializedWriter has no reader).
class SerializedBytesType final : public fdds::TopicDataType {
 public:
  static constexpr std::uint32_t kMaxBytes = 64 * 1024;
  explicit SerializedBytesType(const std::string& type_name) {
    setName(type_name.c_str());
    m_typeSize = kMaxBytes;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* bytes = static_cast<const std::vector<std::uint8_t>*>(data);
    if (bytes->size() < 4 || bytes->size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes->data(), bytes->size());
    payload->length = static_cast<std::uint32_t>(bytes->size());
    payload->encapsulation = (*bytes)[1] == 1 ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<std::vector<std::uint8_t>*>(data)->size()); };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<std::uint8_t>*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

fdds::TypeSupport MakeType(Endpoint endpoint, const WireLimits* limits, std::atomic<std::uint64_t>* rejected,
                           const VendorRegistry* vendors) {
  switch (endpoint) {
    case Endpoint::kScene:
      return fdds::TypeSupport(new GuardedType<curb_msgs::msg::dds_::Scene_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kDrivableArea:
      return fdds::TypeSupport(
          new GuardedType<curb_msgs::msg::dds_::DrivableArea_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kDrivableAreaGrid:
      return fdds::TypeSupport(
          new GuardedType<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kHealth:
      return fdds::TypeSupport(new GuardedType<curb_msgs::msg::dds_::Health_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kCheckRequest:
      return fdds::TypeSupport(
          new GuardedType<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kCheckReply:
      return fdds::TypeSupport(
          new GuardedType<curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kGetAreaRequest:
      return fdds::TypeSupport(
          new GuardedType<curb_msgs::srv::dds_::GetDrivableArea_Request_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kGetAreaReply:
      return fdds::TypeSupport(
          new GuardedType<curb_msgs::srv::dds_::GetDrivableArea_Response_PubSubType>(endpoint, limits, rejected, vendors));
    case Endpoint::kDiagnostics:
      return fdds::TypeSupport(
          new GuardedType<diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType>(endpoint, limits, rejected, vendors));
  }
  return fdds::TypeSupport();
}

// Applies the endpoint's contract to a QoS (reliability, durability, history) and the memory
// policy that unbounded types need (payloads sized per sample, not by the generated maximum).
template <typename Qos>
void ApplyDefaults(const EndpointInfo& info, Qos& qos) {
  qos.reliability().kind = info.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  qos.durability().kind = info.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = info.depth;
}

// Readers a reply writer filters for (ReplyFilterFactory): one per requester, so well above
// Fast DDS's default of 32; a requester beyond it still gets its replies (unfiltered, dropped by
// the other readers' own filters).
constexpr std::size_t kMaxFilteredReplyReaders = 4096;

template <typename Qos>
void ApplyMemoryPolicy(Qos& qos) {
  qos.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  qos.data_sharing().off();
}

std::mutex& ProfilesMutex() {
  static std::mutex mu;
  return mu;
}

// Fast DDS keeps loaded profiles process-wide; load each file once.
Status LoadProfilesOnce(const std::string& path) {
  std::lock_guard<std::mutex> lock(ProfilesMutex());
  static std::set<std::string> loaded;
  if (loaded.count(path)) return Status::Ok();
  if (!std::ifstream(path).good()) {
    return InvalidArgumentError("Fast DDS profile file '" + path + "' cannot be opened");
  }
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) != ReturnCode_t::RETCODE_OK) {
    return InvalidArgumentError("Fast DDS profile file '" + path + "' is not a valid XML profile file");
  }
  loaded.insert(path);
  return Status::Ok();
}

}  // namespace

Result<std::unique_ptr<Participant>> Participant::Create(const ParticipantOptions& options) {
  if (options.domain_id < 0 || options.domain_id > 232) {
    return InvalidArgumentError("domain id " + std::to_string(options.domain_id) + " is outside 0..232");
  }
  if (!options.partition.empty() && !IsPartitionName(options.partition)) {
    return InvalidArgumentError("partition '" + options.partition +
                                "' is not 1..64 letters, digits, '_', '-', '.' or '/'");
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  std::unique_ptr<Participant> p(new Participant());
  p->domain_id_ = options.domain_id;
  p->limits_ = options.limits;
  if (!options.profile_file.empty()) {
    CURB_RETURN_IF_ERROR(LoadProfilesOnce(options.profile_file));
    if (factory->get_participant_qos_from_profile(options.participant_profile, qos) != ReturnCode_t::RETCODE_OK) {
      return InvalidArgumentError("Fast DDS profile file '" + options.profile_file +
                                  "' has no participant profile '" + options.participant_profile + "'");
    }
    p->use_profiles_ = true;
  }
  qos.name(options.name);
  p->vendors_ = std::make_unique<VendorRegistry>();
  p->participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos,
                                                p->vendors_.get(), fdds::StatusMask::none());
  if (p->participant_ == nullptr) {
    return UnavailableError("Fast DDS could not create a participant on domain " +
                            std::to_string(options.domain_id) + " (see Fast DDS log above)");
  }
  if (p->participant_->register_content_filter_factory(kReplyFilterClass, &ReplyFilterFactory::Instance()) !=
      ReturnCode_t::RETCODE_OK) {
    return UnavailableError(std::string("Fast DDS refused the content filter factory ") + kReplyFilterClass);
  }
  fdds::PublisherQos publisher_qos = p->participant_->get_default_publisher_qos();
  fdds::SubscriberQos subscriber_qos = p->participant_->get_default_subscriber_qos();
  if (!options.partition.empty()) {
    publisher_qos.partition().push_back(options.partition.c_str());
    subscriber_qos.partition().push_back(options.partition.c_str());
  }
  p->publisher_ = p->participant_->create_publisher(publisher_qos);
  p->subscriber_ = p->participant_->create_subscriber(subscriber_qos);
  if (p->publisher_ == nullptr || p->subscriber_ == nullptr) {
    return UnavailableError("Fast DDS could not create a publisher or subscriber");
  }
  return p;
}

bool IsPartitionName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.' || c == '/';
    if (!ok) return false;
  }
  return true;
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

Result<fdds::Topic*> Participant::TopicFor(Endpoint endpoint) {
  auto it = topics_.find(endpoint);
  if (it != topics_.end()) return it->second;
  const EndpointInfo& info = Info(endpoint);
  fdds::TypeSupport type = MakeType(endpoint, &limits_, &samples_rejected_, vendors_.get());
  if (type.get_type_name() != info.type_name) {
    return InternalError(std::string("generated type name '") + type.get_type_name() + "' differs from '" +
                         info.type_name + "'");
  }
  // Without type objects (interoperable with Cyclone DDS, see docs/service.md).
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  if (participant_->register_type(type) != ReturnCode_t::RETCODE_OK) {
    return UnavailableError(std::string("cannot register type ") + info.type_name);
  }
  fdds::Topic* topic = participant_->create_topic(info.topic, info.type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) return UnavailableError(std::string("cannot create topic ") + info.topic);
  topics_[endpoint] = topic;
  return topic;
}

Result<fdds::DataWriter*> Participant::CreateWriter(Endpoint endpoint, fdds::DataWriterListener* listener) {
  std::lock_guard<std::mutex> lock(mu_);
  CURB_ASSIGN_OR_RETURN(fdds::Topic * topic, TopicFor(endpoint));
  return CreateWriterFor(endpoint, topic, listener);
}

Result<fdds::DataWriter*> Participant::CreateWriterOn(Endpoint endpoint, const std::string& topic_name) {
  std::lock_guard<std::mutex> lock(mu_);
  CURB_ASSIGN_OR_RETURN(fdds::Topic * base, TopicFor(endpoint));  // registers the type
  (void)base;
  fdds::Topic*& topic = extra_topics_[topic_name];
  if (topic == nullptr) {
    topic = participant_->create_topic(topic_name, Info(endpoint).type_name, fdds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) {
      extra_topics_.erase(topic_name);
      return UnavailableError("cannot create topic " + topic_name);
    }
  }
  return CreateWriterFor(endpoint, topic, nullptr);
}

Result<fdds::DataWriter*> Participant::CreateWriterFor(Endpoint endpoint, fdds::Topic* topic,
                                                       fdds::DataWriterListener* listener) {
  const EndpointInfo& info = Info(endpoint);
  fdds::DataWriterQos qos = publisher_->get_default_datawriter_qos();
  ApplyDefaults(info, qos);
  if (use_profiles_) {
    fdds::DataWriterQos from_profile;
    if (publisher_->get_datawriter_qos_from_profile(std::string(info.profile) + "_writer", from_profile) ==
        ReturnCode_t::RETCODE_OK) {
      qos = from_profile;
    }
  }
  ApplyMemoryPolicy(qos);
  if (endpoint == Endpoint::kCheckReply || endpoint == Endpoint::kGetAreaReply) {
    qos.writer_resource_limits().reader_filters_allocation =
        eprosima::fastrtps::ResourceLimitedContainerConfig(0, kMaxFilteredReplyReaders, 1);
  }
  fdds::DataWriter* writer = publisher_->create_datawriter(topic, qos, listener);
  if (writer == nullptr) return UnavailableError("cannot create a writer on " + topic->get_name());
  return writer;
}

Result<fdds::DataReader*> Participant::CreateReader(Endpoint endpoint, fdds::DataReaderListener* listener) {
  std::lock_guard<std::mutex> lock(mu_);
  CURB_ASSIGN_OR_RETURN(fdds::Topic * topic, TopicFor(endpoint));
  return CreateReaderOn(endpoint, topic, listener);
}

Result<fdds::DataReader*> Participant::CreateReplyReader(Endpoint endpoint, fdds::DataReaderListener* listener) {
  if (endpoint != Endpoint::kCheckReply && endpoint != Endpoint::kGetAreaReply) {
    return InvalidArgumentError(std::string("CreateReplyReader: ") + Info(endpoint).topic + " is not a reply topic");
  }
  std::lock_guard<std::mutex> lock(mu_);
  CURB_ASSIGN_OR_RETURN(fdds::Topic * topic, TopicFor(endpoint));
  // A content-filtered topic's name is local to this participant; the filter travels in discovery
  // with the related topic's name.
  const std::string reader_id = GuidText(participant_->guid()) + "/" + std::to_string(next_reply_topic_++);
  const std::string name = std::string(Info(endpoint).topic) + "/addressed_to_reader_" + reader_id;
  fdds::ContentFilteredTopic* filtered = participant_->create_contentfilteredtopic(
      name, topic, kReplyFilterExpression + reader_id, {}, kReplyFilterClass);
  if (filtered == nullptr) return UnavailableError("cannot create the content-filtered topic " + name);
  Result<fdds::DataReader*> reader = CreateReaderOn(endpoint, filtered, listener);
  if (!reader.ok()) {
    participant_->delete_contentfilteredtopic(filtered);
    return reader;
  }
  reply_topics_[*reader] = filtered;
  return reader;
}

Result<fdds::DataReader*> Participant::CreateReaderOn(Endpoint endpoint, fdds::TopicDescription* topic,
                                                      fdds::DataReaderListener* listener) {
  const EndpointInfo& info = Info(endpoint);
  fdds::DataReaderQos qos = subscriber_->get_default_datareader_qos();
  ApplyDefaults(info, qos);
  if (info.reader_best_effort) qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  if (use_profiles_) {
    fdds::DataReaderQos from_profile;
    if (subscriber_->get_datareader_qos_from_profile(std::string(info.profile) + "_reader", from_profile) ==
        ReturnCode_t::RETCODE_OK) {
      qos = from_profile;
    }
  }
  ApplyMemoryPolicy(qos);
  fdds::DataReader* reader = subscriber_->create_datareader(topic, qos, listener);
  if (reader == nullptr) return UnavailableError(std::string("cannot create a reader on ") + info.topic);
  return reader;
}

Result<fdds::DataWriter*> Participant::CreateSerializedWriter(const std::string& topic_name,
                                                             const std::string& type_name, bool transient_local) {
  std::lock_guard<std::mutex> lock(mu_);
  fdds::TypeSupport type(new SerializedBytesType(type_name));
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  if (participant_->register_type(type) != ReturnCode_t::RETCODE_OK) {
    return UnavailableError("cannot register type " + type_name);
  }
  fdds::Topic* topic = participant_->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) return UnavailableError("cannot create topic " + topic_name);
  fdds::DataWriterQos qos = publisher_->get_default_datawriter_qos();
  qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  qos.durability().kind = transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = 1;
  ApplyMemoryPolicy(qos);
  fdds::DataWriter* writer = publisher_->create_datawriter(topic, qos);
  if (writer == nullptr) return UnavailableError("cannot create a writer on " + topic_name);
  return writer;
}

void Participant::Delete(fdds::DataWriter* writer) {
  if (writer == nullptr) return;
  std::lock_guard<std::mutex> lock(mu_);
  publisher_->delete_datawriter(writer);
}

void Participant::Delete(fdds::DataReader* reader) {
  if (reader == nullptr) return;
  std::lock_guard<std::mutex> lock(mu_);
  reader->set_listener(nullptr);
  subscriber_->delete_datareader(reader);
  if (auto it = reply_topics_.find(reader); it != reply_topics_.end()) {
    participant_->delete_contentfilteredtopic(it->second);
    reply_topics_.erase(it);
  }
}

std::string RejectionLog::Line(fdds::DataReader* reader, const fdds::SampleInfo& info, const Status& status) {
  const auto now = std::chrono::steady_clock::now();
  std::uint64_t suppressed = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (now < next_) {
      ++unlogged_;
      return "";
    }
    next_ = now + std::chrono::seconds(1);
    suppressed = unlogged_;
    unlogged_ = 0;
  }
  std::ostringstream os;
  os << reader->get_topicdescription()->get_name() << ": dropped a sample from " << info.sample_identity.writer_guid()
     << ": " << status.ToString();
  if (suppressed > 0) os << " (" << suppressed << " more since the last line)";
  return os.str();
}

TakeResult TakeNextSample(fdds::DataReader* reader, void* data, fdds::SampleInfo* info, SampleRejection* rejection,
                          ReplyAddress* reply_to) {
  ThreadRejection& last = LastRejection();
  ThreadRequest& request = LastRequest();
  last.pending = false;
  request.pending = false;
  if (reader->take_next_sample(data, info) != ReturnCode_t::RETCODE_OK) return TakeResult::kNone;
  if (request.pending) {
    request.pending = false;
    const ServiceMapping mapping = request.vendors->MappingOf(info->sample_identity.writer_guid());
    RequestHeader header;
    Status status = std::move(request.plain);
    std::string request_id = std::move(request.request_id);
    if (mapping == ServiceMapping::kRequestHeader) {
      status = SplitRequestHeader(request.bytes.data(), request.bytes.size(), &header);
      if (status.ok()) {
        PreflightInfo preflight;
        status = DecodeSample(request.endpoint, request.bytes.data() + kRequestHeaderBytes,
                              request.bytes.size() - kRequestHeaderBytes, *request.limits, data, &preflight);
        request_id = std::move(preflight.request_id);
      }
    }
    if (reply_to != nullptr) *reply_to = ReplyAddressOf(*info, mapping, header);
    if (status.ok()) return TakeResult::kSample;
    request.rejected->fetch_add(1);
    rejection->status = std::move(status);
    rejection->request_id = std::move(request_id);
    return TakeResult::kRejected;
  }
  if (reply_to != nullptr) *reply_to = ReplyAddressOf(*info);
  if (!last.pending) return TakeResult::kSample;
  last.pending = false;
  *rejection = std::move(last.rejection);
  return TakeResult::kRejected;
}

bool TakeNextDecoded(fdds::DataReader* reader, void* data, fdds::SampleInfo* info,
                     const std::function<void(const SampleRejection&)>& on_rejected, ReplyAddress* reply_to) {
  for (;;) {
    SampleRejection rejection;
    switch (TakeNextSample(reader, data, info, &rejection, reply_to)) {
      case TakeResult::kNone:
        return false;
      case TakeResult::kSample:
        return true;
      case TakeResult::kRejected:
        on_rejected(rejection);
        break;
    }
  }
}

bool WriteReply(fdds::DataWriter* writer, void* reply, const ReplyAddress& address) {
  rtps::WriteParams params;
  params.related_sample_identity(address.related);
  ThreadReplyHeader& next = NextReplyHeader();
  next.pending = address.mapping == ServiceMapping::kRequestHeader;
  next.header = address.header;
  const bool written = writer->write(reply, params);
  next.pending = false;
  return written;
}

}  // namespace curb::msgs
