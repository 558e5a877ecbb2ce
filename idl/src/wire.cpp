#include "curb/msgs/wire.hpp"

namespace curb::msgs {

const std::vector<EndpointInfo>& Endpoints() {
  // Depths: scenes and areas keep only the latest (a consumer that is behind wants the newest);
  // the grid and health are latched like Nav2's costmap (transient local, depth 1); services
  // keep enough samples for many concurrent requesters.
  static const std::vector<EndpointInfo> table = {
      {Endpoint::kScene, "rt/curb/scene", "curb_msgs::msg::dds_::Scene_", "curb_scene", true, false, 1, true},
      {Endpoint::kDrivableArea, "rt/curb/drivable_area", "curb_msgs::msg::dds_::DrivableArea_",
       "curb_drivable_area", true, true, 1},
      {Endpoint::kDrivableAreaGrid, "rt/curb/drivable_area/grid", "nav_msgs::msg::dds_::OccupancyGrid_",
       "curb_drivable_area_grid", true, true, 1},
      {Endpoint::kHealth, "rt/curb/health", "curb_msgs::msg::dds_::Health_", "curb_health", true, true, 1},
      {Endpoint::kCheckRequest, "rq/curb/check_trajectoriesRequest",
       "curb_msgs::srv::dds_::CheckTrajectories_Request_", "curb_service_request", true, false, 64},
      {Endpoint::kCheckReply, "rr/curb/check_trajectoriesReply",
       "curb_msgs::srv::dds_::CheckTrajectories_Response_", "curb_service_reply", true, false, 64},
      {Endpoint::kGetAreaRequest, "rq/curb/get_drivable_areaRequest",
       "curb_msgs::srv::dds_::GetDrivableArea_Request_", "curb_service_request", true, false, 64},
      {Endpoint::kGetAreaReply, "rr/curb/get_drivable_areaReply",
       "curb_msgs::srv::dds_::GetDrivableArea_Response_", "curb_service_reply", true, false, 64},
      {Endpoint::kDiagnostics, "rt/diagnostics", "diagnostic_msgs::msg::dds_::DiagnosticArray_", "curb_diagnostics",
       true, false, 1},
  };
  return table;
}

const EndpointInfo& Info(Endpoint endpoint) {
  for (const auto& e : Endpoints()) {
    if (e.endpoint == endpoint) return e;
  }
  return Endpoints().front();
}

std::string SliceGridTopic(int k) { return std::string(Info(Endpoint::kDrivableAreaGrid).topic) + "/t" + std::to_string(k); }

}  // namespace curb::msgs
