// The one conversion layer between Curb's domain types (curb/core, curb/planner) and the DDS
// types generated from idl/curb_msgs (namespace curb_msgs::msg::dds_ etc.). Used by curbd
// (server/dds) and by the client library (client/client/src); never part of a public header.
//
// Every FromWire validates what it reads: non-finite numbers and inconsistent sizes are
// kInvalidArgument, sizes above WireLimits are kResourceExhausted; both name the field by its
// path in the message (e.g. "scene.objects[3].predicted_path[2].x_m"). Nothing here throws.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/service_health.hpp"
#include "curb/core/status.hpp"
#include "curb/core/verdict.hpp"
#include "curb/msgs/wire_limits.hpp"
#include "curb_msgs/msg/DrivableArea.h"
#include "curb_msgs/msg/Health.h"
#include "curb_msgs/msg/Scene.h"
#include "curb_msgs/msg/Status.h"
#include "curb_msgs/msg/Trajectory.h"
#include "curb_msgs/msg/Verdict.h"
#include "nav_msgs/msg/OccupancyGrid.h"

namespace curb::msgs {

namespace wire {
using Time = builtin_interfaces::msg::dds_::Time_;
using Scene = curb_msgs::msg::dds_::Scene_;
using ObjectState = curb_msgs::msg::dds_::ObjectState_;
using TrajectoryPoint = curb_msgs::msg::dds_::TrajectoryPoint_;
using Trajectory = curb_msgs::msg::dds_::Trajectory_;
using Point2 = curb_msgs::msg::dds_::Point2_;
using RoadGeometry = curb_msgs::msg::dds_::RoadGeometry_;
using DrivableArea = curb_msgs::msg::dds_::DrivableArea_;
using Status = curb_msgs::msg::dds_::Status_;
using Verdict = curb_msgs::msg::dds_::Verdict_;
using Health = curb_msgs::msg::dds_::Health_;
using OccupancyGrid = nav_msgs::msg::dds_::OccupancyGrid_;
}  // namespace wire

/// Seconds (may be negative) <-> builtin_interfaces/Time (sec, nanosec in 0..999999999).
wire::Time TimeToWire(double t_s);
double TimeFromWire(const wire::Time& t);

/// Scene.
void ToWire(const Scene& scene, wire::Scene* out);
Status FromWire(const wire::Scene& in, const WireLimits& limits, const std::string& field, Scene* out);

/// Candidate trajectories (CheckTrajectories_Request.candidates).
void ToWire(const std::vector<Trajectory>& candidates, std::vector<wire::Trajectory>* out);
Status FromWire(const std::vector<wire::Trajectory>& in, const WireLimits& limits,
                const std::string& field, std::vector<Trajectory>* out);

/// Drivable area.
void ToWire(const DrivableMask& mask, wire::DrivableArea* out);
Status FromWire(const wire::DrivableArea& in, const WireLimits& limits, const std::string& field,
                DrivableMask* out);

/// Verdicts (CheckTrajectories_Response.verdicts).
void ToWire(const std::vector<TrajectoryVerdict>& verdicts, std::vector<wire::Verdict>* out);
Status FromWire(const std::vector<wire::Verdict>& in, const std::string& field,
                std::vector<TrajectoryVerdict>* out);

/// Server health <-> curb_msgs/Health (header.stamp = stamp_s, frame_id ""). FromWire rejects
/// an unknown state, a stamp with nanosec >= 1e9 and a non-finite uptime (kInvalidArgument
/// naming the field) and strings above limits.max_string_length (kResourceExhausted).
void ToWire(const ServiceHealth& health, wire::Health* out);
Status FromWire(const wire::Health& in, const WireLimits& limits, const std::string& field, ServiceHealth* out);

/// Status <-> curb_msgs/Status: OK travels as code 0 with message "request processed".
void ToWire(const Status& status, wire::Status* out);
Status FromWire(const wire::Status& in);

}  // namespace curb::msgs
