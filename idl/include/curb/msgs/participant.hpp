// A DDS participant configured the Curb way: an optional Fast DDS XML profile file (transports,
// discovery, endpoint QoS), a domain id that overrides the profile's, one publisher, one
// subscriber, and one topic per Curb endpoint (types registered on first use).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "curb/core/status.hpp"
#include "curb/msgs/wire.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Publisher;
class Subscriber;
class Topic;
class DataWriter;
class DataReader;
class DataWriterListener;
class DataReaderListener;
}  // namespace eprosima::fastdds::dds

namespace curb::msgs {

/// How to create a participant.
struct ParticipantOptions {
  int domain_id = 0;               ///< DDS domain, 0..232.
  /// Fast DDS XML profile file; "" uses Fast DDS's defaults (which send discovery multicast
  /// on every interface: tests always pass config/fastdds_loopback.xml).
  std::string profile_file;
  /// Participant profile within the file; ignored when profile_file is "".
  std::string participant_profile = kParticipantProfile;
  std::string name = "curb";       ///< Participant name seen by discovery tools.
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
  /// A reader on the endpoint's topic with the endpoint's QoS (XML profile or code default).
  Result<eprosima::fastdds::dds::DataReader*> CreateReader(
      Endpoint endpoint, eprosima::fastdds::dds::DataReaderListener* listener = nullptr);
  /// Deletes a writer or reader created here (no-op for nullptr).
  void Delete(eprosima::fastdds::dds::DataWriter* writer);
  void Delete(eprosima::fastdds::dds::DataReader* reader);

  /// The domain id in use.
  int domain_id() const { return domain_id_; }

 private:
  Participant() = default;
  Result<eprosima::fastdds::dds::Topic*> TopicFor(Endpoint endpoint);

  std::mutex mu_;
  int domain_id_ = 0;
  bool use_profiles_ = false;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<Endpoint, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace curb::msgs
