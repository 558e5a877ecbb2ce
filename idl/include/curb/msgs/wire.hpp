// Curb's wire conventions: the DDS endpoints (ROS 2 / rmw_fastrtps names: "rt/" topics,
// "rq/<service>Request" and "rr/<service>Reply"), their type names and their QoS.
//
// QoS: each endpoint has a default in code (the interface contract below); an XML profile file
// may override it with a <data_writer>/<data_reader> profile named "<profile>_writer" /
// "<profile>_reader" (config/fastdds_*.xml define all of them with the same values).
#pragma once

#include <string>
#include <vector>

namespace curb::msgs {

/// The endpoints of Curb's DDS interface.
enum class Endpoint {
  kScene,             ///< rt/curb/scene: planners -> curbd.
  kDrivableArea,      ///< rt/curb/drivable_area: curbd -> planners, one per scene.
  kDrivableAreaGrid,  ///< rt/curb/drivable_area/grid: slice 0 as nav_msgs/OccupancyGrid.
  kHealth,            ///< rt/curb/health: curbd's periodic status.
  kCheckRequest,      ///< rq/curb/check_trajectoriesRequest.
  kCheckReply,        ///< rr/curb/check_trajectoriesReply.
  kGetAreaRequest,    ///< rq/curb/get_drivable_areaRequest.
  kGetAreaReply,      ///< rr/curb/get_drivable_areaReply.
  kDiagnostics,       ///< rt/diagnostics: curbd's health as diagnostic_msgs/DiagnosticArray.
};

/// Names and QoS of one endpoint.
struct EndpointInfo {
  Endpoint endpoint;
  const char* topic;      ///< DDS topic name.
  const char* type_name;  ///< DDS type name (ROS 2 convention pkg::msg::dds_::Name_).
  const char* profile;    ///< Base name of the XML QoS profiles ("<profile>_writer"/"_reader").
  bool reliable;          ///< RELIABLE (else BEST_EFFORT).
  bool transient_local;   ///< TRANSIENT_LOCAL (else VOLATILE).
  int depth;              ///< KEEP_LAST depth.
  /// Readers ask BEST_EFFORT whatever `reliable` says, so that best-effort writers (sensor-style
  /// publishers) match as well as reliable ones.
  bool reader_best_effort = false;
};

/// The topic of the grid of time slice k >= 1: "rt/curb/drivable_area/grid/t<k>" (slice 0 is
/// Endpoint::kDrivableAreaGrid's own topic). Same type and QoS as that endpoint.
std::string SliceGridTopic(int k);

/// The table of endpoints.
const std::vector<EndpointInfo>& Endpoints();
/// The entry of one endpoint.
const EndpointInfo& Info(Endpoint endpoint);

/// Default XML participant profile name used by curbd and the client.
inline constexpr const char* kParticipantProfile = "curb_participant";

/// The reply text of a successful request.
inline constexpr const char* kOkMessage = "request processed";

}  // namespace curb::msgs
