// Test support: a raw Fast DDS writer that puts arbitrary bytes on any of Curb's topics under
// Curb's type names (an outsider's participant: malformed samples, or valid requests from a
// requester without reply readers). Loopback profile only.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "curbd_process.hpp"

namespace curb::testing {

namespace fdds_raw = eprosima::fastdds::dds;
using Bytes = std::vector<std::uint8_t>;

/// A type support that puts whatever bytes it is given on the wire, under another type's name.
class RawBytesType : public fdds_raw::TopicDataType {
 public:
  explicit RawBytesType(const std::string& type_name) {
    setName(type_name.c_str());
    m_typeSize = 1 << 20;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* bytes = static_cast<Bytes*>(data);
    if (bytes->size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes->data(), bytes->size());
    payload->length = static_cast<std::uint32_t>(bytes->size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<Bytes*>(data)->size()); };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

/// One participant with a raw writer per topic (reliable, transient local: it matches every
/// reader of Curb's QoS).
class RawWriters {
 public:
  explicit RawWriters(int domain, const std::string& name = "raw_writer") {
    auto* factory = fdds_raw::DomainParticipantFactory::get_instance();
    factory->load_XML_profiles_file(testing::LoopbackProfile());
    fdds_raw::DomainParticipantQos qos;
    factory->get_participant_qos_from_profile("curb_participant", qos);
    qos.name(name);
    participant_ = factory->create_participant(static_cast<fdds_raw::DomainId_t>(domain), qos);
    if (participant_ != nullptr) publisher_ = participant_->create_publisher(fdds_raw::PUBLISHER_QOS_DEFAULT);
  }
  ~RawWriters() {
    if (participant_ == nullptr) return;
    participant_->delete_contained_entities();
    fdds_raw::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  bool ok() const { return publisher_ != nullptr; }

  /// The writer of `topic_name` (created on first use): reliable, transient local, keep all;
  /// `best_effort`: best effort, volatile, keep last 1, as a sensor-style publisher.
  fdds_raw::DataWriter* Writer(const std::string& topic_name, const std::string& type_name, bool best_effort = false) {
    auto it = writers_.find(topic_name);
    if (it != writers_.end()) return it->second;
    fdds_raw::TypeSupport type(new RawBytesType(type_name));
    type->auto_fill_type_information(false);
    type->auto_fill_type_object(false);
    if (participant_->register_type(type) != ReturnCode_t::RETCODE_OK) return nullptr;
    fdds_raw::Topic* topic = participant_->create_topic(topic_name, type_name, fdds_raw::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) return nullptr;
    fdds_raw::DataWriterQos wq = publisher_->get_default_datawriter_qos();
    wq.reliability().kind = fdds_raw::RELIABLE_RELIABILITY_QOS;
    wq.durability().kind = fdds_raw::TRANSIENT_LOCAL_DURABILITY_QOS;
    wq.history().kind = fdds_raw::KEEP_ALL_HISTORY_QOS;
    if (best_effort) {
      wq.reliability().kind = fdds_raw::BEST_EFFORT_RELIABILITY_QOS;
      wq.durability().kind = fdds_raw::VOLATILE_DURABILITY_QOS;
      wq.history().kind = fdds_raw::KEEP_LAST_HISTORY_QOS;
      wq.history().depth = 1;
    }
    wq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
    wq.data_sharing().off();
    fdds_raw::DataWriter* w = publisher_->create_datawriter(topic, wq);
    writers_[topic_name] = w;
    return w;
  }

 private:
  fdds_raw::DomainParticipant* participant_ = nullptr;
  fdds_raw::Publisher* publisher_ = nullptr;
  std::map<std::string, fdds_raw::DataWriter*> writers_;
};

/// Waits until `w` has matched at least `readers` readers; false after `timeout`.
inline bool WaitMatched(fdds_raw::DataWriter* w, int readers, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  fdds_raw::PublicationMatchedStatus s;
  while (std::chrono::steady_clock::now() < until) {
    w->get_publication_matched_status(s);
    if (s.current_count >= readers) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

/// What the generated type support `PubSubType` puts on the wire for `value`.
template <typename PubSubType, typename T>
Bytes SerializeSample(const T& value) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&value))());
  type.serialize(const_cast<T*>(&value), &payload);
  return Bytes(payload.data, payload.data + payload.length);
}

}  // namespace curb::testing
