// curbd in the ROS 2 graph: the rmw_dds_common/msg/ParticipantEntitiesInfo sample that every
// ROS 2 participant publishes on `ros_discovery_info`, from which `ros2 node list` and
// `ros2 node info` learn which node owns which readers and writers
// (rmw_dds_common/msg/{Gid,NodeEntitiesInfo,ParticipantEntitiesInfo}.msg; rmw_fastrtps publishes
// it from rmw_fastrtps_shared_cpp/src/participant.cpp with the GUIDs copied into the GIDs).
// The GID's layout depends on the ROS 2 distribution, so the sample is serialized here for the
// one configured, as plain CDR (XCDR1, little endian), not through a generated type.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "curb/core/status.hpp"

namespace eprosima::fastdds::dds {
class DataReader;
class DataWriter;
}  // namespace eprosima::fastdds::dds

namespace curb::msgs {

class Participant;

/// The ROS 2 distributions whose Gid layout curbd speaks.
enum class RosDistribution {
  kHumble,  ///< rmw_dds_common Gid: char[24] data (the 16-byte GUID, then 8 zero bytes).
  kIron,    ///< Gid: uint8[16] data (Iron changed it; Jazzy kept it).
  kJazzy,   ///< Gid: uint8[16] data.
};

/// "humble", "iron", "jazzy" -> the distribution; kInvalidArgument naming `field` otherwise.
Result<RosDistribution> ParseRosDistribution(const std::string& text, const std::string& field);
/// The distribution's name as ParseRosDistribution reads it.
std::string RosDistributionName(RosDistribution distribution);
/// Bytes of one Gid on the wire: 24 (Humble) or 16.
std::size_t GidBytes(RosDistribution distribution);

/// A DDS GUID as 16 bytes: 12 of participant prefix, 4 of entity id.
using Guid16 = std::array<std::uint8_t, 16>;

/// One node of a participant and the GUIDs of its entities.
struct RosNodeEntities {
  std::string node_namespace = "/";  ///< ROS namespace, "/" or "/a/b" (at most 256 bytes).
  std::string node_name;             ///< ROS node name (at most 256 bytes).
  std::vector<Guid16> readers;
  std::vector<Guid16> writers;
};

/// The topic and type of the ROS graph sample (no `rt/` prefix: it is not a ROS topic).
inline constexpr char kRosDiscoveryInfoTopic[] = "ros_discovery_info";
inline constexpr char kParticipantEntitiesInfoType[] = "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_";

/// The serialized ParticipantEntitiesInfo (encapsulation header included) of the participant
/// `participant` with `nodes`. kInvalidArgument when a namespace or name is empty or longer
/// than 256 bytes (the .msg bound).
Result<std::vector<std::uint8_t>> SerializeParticipantEntitiesInfo(RosDistribution distribution,
                                                                   const Guid16& participant,
                                                                   const std::vector<RosNodeEntities>& nodes);

/// Reads such a sample back (the test of what ROS 2 tools see; bounded: at most 64 nodes and
/// 4,096 GIDs per list). kInvalidArgument naming the field when the bytes do not hold one.
Result<std::pair<Guid16, std::vector<RosNodeEntities>>> ParseParticipantEntitiesInfo(
    RosDistribution distribution, const std::vector<std::uint8_t>& bytes);

/// Publishes, latched, the ROS graph's record of `participant`: one node `node_name` in
/// `node_namespace` owning `readers` and `writers` (entities of that participant). Returns the
/// ros_discovery_info writer (owned by the participant).
Result<eprosima::fastdds::dds::DataWriter*> AnnounceRosNode(
    Participant& participant, RosDistribution distribution, const std::string& node_namespace,
    const std::string& node_name, const std::vector<eprosima::fastdds::dds::DataReader*>& readers,
    const std::vector<eprosima::fastdds::dds::DataWriter*>& writers);

}  // namespace curb::msgs
