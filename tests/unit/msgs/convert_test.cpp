// Conversion layer (idl/src/convert.cpp) and generated types: round trips through real CDR
// bytes and validation errors that name the field. No DDS participant is created.
#include <gtest/gtest.h>

#include <cmath>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <limits>

#include "curb/msgs/convert.hpp"
#include "curb/msgs/wire.hpp"
#include "curb_msgs/msg/DrivableAreaPubSubTypes.h"
#include "curb_msgs/msg/HealthPubSubTypes.h"
#include "curb_msgs/msg/ScenePubSubTypes.h"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curb_msgs/srv/GetDrivableAreaPubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"

namespace curb::msgs {
namespace {

Scene MakeScene() {
  Scene s;
  s.stamp_s = 1234.5678;
  s.frame_id = "map";
  s.ego.id = 7;
  s.ego.center_m = Vec2(10.0, -1.5);
  s.ego.yaw_rad = 0.05;
  s.ego.velocity_mps = Vec2(12.0, 0.3);
  s.ego.length_m = 4.6;
  s.ego.width_m = 1.9;
  s.ego.object_class = ObjectClass::kCar;
  for (int i = 0; i < 3; ++i) {
    AgentState o;
    o.id = 100 + i;
    o.center_m = Vec2(20.0 + 8.0 * i, 3.7 * (i - 1));
    o.yaw_rad = -0.01 * i;
    o.velocity_mps = Vec2(11.0 + i, 0.0);
    o.length_m = 4.0 + i;
    o.width_m = 1.8;
    o.object_class = i == 2 ? ObjectClass::kTruck : ObjectClass::kCar;
    for (int k = 0; k <= 5; ++k) {
      o.future.points.push_back({0.1 * k, o.center_m.x() + 1.1 * k, o.center_m.y(), o.yaw_rad, 11.0});
    }
    s.objects.push_back(o);
  }
  for (int k = 0; k < 50; ++k) s.road.reference_line_m.push_back(Vec2(2.0 * k, 0.01 * k * k));
  s.road.markings.push_back({{Vec2(0, 1.85), Vec2(100, 1.85)}, MarkingType::kDashed});
  s.road.markings.push_back({{Vec2(0, -1.85), Vec2(100, -1.85)}, MarkingType::kSolid});
  s.road.left_edge_m = {Vec2(0, 5.55), Vec2(100, 5.55)};
  s.road.right_edge_m = {Vec2(0, -5.55), Vec2(100, -5.55)};
  s.road.speed_limit_mps = 29.0;
  return s;
}

// Serializes with the generated type support and reads it back: what goes over the wire.
template <typename PubSubType, typename T>
T ThroughCdr(const T& in) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&in))());
  EXPECT_TRUE(type.serialize(const_cast<T*>(&in), &payload));
  T out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

TEST(Convert, SceneRoundTripsThroughCdr) {
  const Scene scene = MakeScene();
  wire::Scene w;
  ToWire(scene, &w);
  const wire::Scene back = ThroughCdr<curb_msgs::msg::dds_::Scene_PubSubType>(w);
  Scene out;
  ASSERT_TRUE(FromWire(back, WireLimits{}, "scene", &out).ok());
  EXPECT_NEAR(out.stamp_s, scene.stamp_s, 1e-9);
  EXPECT_EQ(out.frame_id, "map");
  EXPECT_EQ(out.ego.id, 7);
  EXPECT_EQ(out.ego.center_m, scene.ego.center_m);
  EXPECT_EQ(out.ego.velocity_mps, scene.ego.velocity_mps);
  EXPECT_DOUBLE_EQ(out.ego.length_m, 4.6);
  ASSERT_EQ(out.objects.size(), 3u);
  EXPECT_EQ(out.objects[2].object_class, ObjectClass::kTruck);
  ASSERT_EQ(out.objects[1].future.points.size(), 6u);
  EXPECT_DOUBLE_EQ(out.objects[1].future.points[5].x_m, scene.objects[1].future.points[5].x_m);
  EXPECT_DOUBLE_EQ(out.objects[1].future.points[5].t_s, 0.5);
  EXPECT_EQ(out.road.reference_line_m, scene.road.reference_line_m);
  ASSERT_EQ(out.road.markings.size(), 2u);
  EXPECT_EQ(out.road.markings[0].type, MarkingType::kDashed);
  EXPECT_EQ(out.road.markings[1].points_m, scene.road.markings[1].points_m);
  EXPECT_EQ(out.road.right_edge_m, scene.road.right_edge_m);
  EXPECT_DOUBLE_EQ(out.road.speed_limit_mps, 29.0);
}

TEST(Convert, NegativeAndFractionalTimes) {
  for (double t : {0.0, 0.1, 1.999999999, -0.25, -3.0, 1e6 + 0.5}) {
    const wire::Time w = TimeToWire(t);
    EXPECT_LT(w.nanosec(), 1000000000u) << t;
    EXPECT_NEAR(TimeFromWire(w), t, 1e-9) << t;
  }
}

TEST(Convert, NonFiniteFieldIsNamed) {
  Scene scene = MakeScene();
  scene.objects[1].future.points[2].x_m = std::numeric_limits<double>::quiet_NaN();
  wire::Scene w;
  ToWire(scene, &w);
  Scene out;
  const Status st = FromWire(w, WireLimits{}, "scene", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("scene.objects[1].predicted_path[2].x_m"), std::string::npos) << st.message();

  scene = MakeScene();
  scene.ego.velocity_mps.y() = std::numeric_limits<double>::infinity();
  ToWire(scene, &w);
  const Status st2 = FromWire(w, WireLimits{}, "scene", &out);
  EXPECT_EQ(st2.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st2.message().find("scene.ego.vy_mps"), std::string::npos) << st2.message();
}

TEST(Convert, OversizedIsResourceExhausted) {
  Scene scene = MakeScene();
  wire::Scene w;
  ToWire(scene, &w);
  WireLimits limits;
  limits.max_objects = 2;
  Scene out;
  const Status st = FromWire(w, limits, "scene", &out);
  EXPECT_EQ(st.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(st.message().find("scene.objects"), std::string::npos) << st.message();

  std::vector<Trajectory> candidates(5, Trajectory{{{0.0, 0, 0, 0, 0}, {0.5, 5, 0, 0, 10}}});
  std::vector<wire::Trajectory> wc;
  ToWire(candidates, &wc);
  limits = WireLimits{};
  limits.max_candidates = 4;
  std::vector<Trajectory> back;
  const Status st2 = FromWire(wc, limits, "candidates", &back);
  EXPECT_EQ(st2.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(st2.message().find("candidates"), std::string::npos);
  limits.max_candidates = 5;
  limits.max_trajectory_points = 1;
  const Status st3 = FromWire(wc, limits, "candidates", &back);
  EXPECT_EQ(st3.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(st3.message().find("candidates[0].points"), std::string::npos) << st3.message();
}

TEST(Convert, InconsistentSceneFields) {
  Scene scene = MakeScene();
  scene.road.reference_line_m.resize(1);
  wire::Scene w;
  ToWire(scene, &w);
  Scene out;
  Status st = FromWire(w, WireLimits{}, "scene", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("scene.road.reference_line"), std::string::npos) << st.message();

  ToWire(MakeScene(), &w);
  w.header().stamp().nanosec(1500000000u);
  st = FromWire(w, WireLimits{}, "scene", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("scene.header.stamp.nanosec"), std::string::npos);

  ToWire(MakeScene(), &w);
  w.objects()[0].width_m(0.0);
  st = FromWire(w, WireLimits{}, "scene", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("scene.objects[0].width_m"), std::string::npos);

  ToWire(MakeScene(), &w);
  w.road().markings()[1].type(9);
  st = FromWire(w, WireLimits{}, "scene", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("scene.road.markings[1].type"), std::string::npos);
}

DrivableMask MakeMask() {
  DrivableMask m;
  m.stamp_s = 42.25;
  m.frame_id = "map";
  m.spec = GridSpec{4, 6, 0.5};
  for (int k = 0; k < 3; ++k) {
    MaskSlice s;
    s.t_s = 0.5 * k;
    s.origin = {10.0 + k, -2.0, 0.3};
    for (int i = 0; i < 24; ++i) s.free_probability.push_back(static_cast<uint8_t>((i * 11 + k) % 256));
    m.slices.push_back(s);
  }
  m.ood_score = 0.125;
  m.out_of_distribution = true;
  return m;
}

TEST(Convert, DrivableAreaRoundTripsAndChecksSizes) {
  const DrivableMask mask = MakeMask();
  wire::DrivableArea w;
  ToWire(mask, &w);
  const wire::DrivableArea back = ThroughCdr<curb_msgs::msg::dds_::DrivableArea_PubSubType>(w);
  DrivableMask out;
  ASSERT_TRUE(FromWire(back, WireLimits{}, "area", &out).ok());
  EXPECT_EQ(out.spec.rows, 4);
  EXPECT_EQ(out.spec.cols, 6);
  ASSERT_EQ(out.slices.size(), 3u);
  EXPECT_EQ(out.slices[2].free_probability, mask.slices[2].free_probability);
  EXPECT_DOUBLE_EQ(out.slices[1].origin.x_m, 11.0);
  EXPECT_TRUE(out.out_of_distribution);
  EXPECT_DOUBLE_EQ(out.ood_score, 0.125);

  w.slices()[1].free_probability().pop_back();
  const Status st = FromWire(w, WireLimits{}, "area", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("area.slices[1].free_probability: 23 values, expected rows * cols = 24"),
            std::string::npos)
      << st.message();
  WireLimits small;
  small.max_grid_cells = 10;
  ToWire(mask, &w);
  EXPECT_EQ(FromWire(w, small, "area", &out).code(), StatusCode::kResourceExhausted);
}

TEST(Convert, VerdictsAndStatus) {
  std::vector<TrajectoryVerdict> v(2);
  v[1] = {false, 4, 0.4, ViolationReason::kCollision, -0.3};
  v[0].margin = std::numeric_limits<double>::infinity();
  std::vector<wire::Verdict> w;
  ToWire(v, &w);
  std::vector<TrajectoryVerdict> out;
  ASSERT_TRUE(FromWire(w, "verdicts", &out).ok());
  EXPECT_TRUE(out[0].is_valid);
  EXPECT_TRUE(std::isinf(out[0].margin));
  EXPECT_FALSE(out[1].is_valid);
  EXPECT_EQ(out[1].first_violation_index, 4);
  EXPECT_EQ(out[1].reason, ViolationReason::kCollision);
  w[1].reason(77);
  EXPECT_EQ(FromWire(w, "verdicts", &out).code(), StatusCode::kInvalidArgument);

  wire::Status ws;
  ToWire(Status::Ok(), &ws);
  EXPECT_EQ(ws.code(), curb_msgs::msg::dds_::Status_Constants::OK);
  EXPECT_EQ(ws.message(), "request processed");
  ToWire(InvalidArgumentError("scene.ego.x_m: bad"), &ws);
  EXPECT_EQ(ws.code(), curb_msgs::msg::dds_::Status_Constants::INVALID_ARGUMENT);
  const Status back = FromWire(ws);
  EXPECT_EQ(back.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(back.message(), "scene.ego.x_m: bad");
}

TEST(Convert, HealthRoundTripsThroughCdrAndChecksFields) {
  ServiceHealth h;
  h.state = ServiceHealth::State::kShuttingDown;
  h.backend = "learned_dense";
  h.model = "models/default";
  h.scenes_received = 1ull << 40;
  h.scenes_dropped = 17;
  h.areas_published = 99;
  h.requests_ok = 12345;
  h.requests_failed = 6;
  h.requests_rejected = 2;
  h.requests_inline = 5;
  h.samples_rejected = 6;
  h.queue_depth = 3;
  h.queue_capacity = 64;
  h.uptime_s = 42.25;
  h.stamp_s = 1.7e9 + 0.125;
  wire::Health w;
  ToWire(h, &w);
  const auto back = ThroughCdr<curb_msgs::msg::dds_::Health_PubSubType>(w);
  EXPECT_EQ(back.header().frame_id(), "");
  ServiceHealth out;
  ASSERT_TRUE(FromWire(back, WireLimits{}, "health", &out).ok());
  EXPECT_EQ(out.state, ServiceHealth::State::kShuttingDown);
  EXPECT_EQ(out.backend, "learned_dense");
  EXPECT_EQ(out.model, "models/default");
  EXPECT_EQ(out.scenes_received, 1ull << 40);
  EXPECT_EQ(out.scenes_dropped, 17u);
  EXPECT_EQ(out.areas_published, 99u);
  EXPECT_EQ(out.requests_ok, 12345u);
  EXPECT_EQ(out.requests_failed, 6u);
  EXPECT_EQ(out.requests_rejected, 2u);
  EXPECT_EQ(out.requests_inline, 5u);
  EXPECT_EQ(out.samples_rejected, 6u);
  EXPECT_EQ(out.queue_depth, 3u);
  EXPECT_EQ(out.queue_capacity, 64u);
  EXPECT_DOUBLE_EQ(out.uptime_s, 42.25);
  EXPECT_NEAR(out.stamp_s, 1.7e9 + 0.125, 1e-6);

  wire::Health bad = back;
  bad.state(3);
  Status st = FromWire(bad, WireLimits{}, "health", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("health.state"), std::string::npos) << st.message();
  bad = back;
  bad.uptime_s(std::nan(""));
  st = FromWire(bad, WireLimits{}, "health", &out);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("health.uptime_s"), std::string::npos) << st.message();
  bad = back;
  bad.backend(std::string(300, 'x'));
  st = FromWire(bad, WireLimits{}, "health", &out);
  EXPECT_EQ(st.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(st.message().find("health.backend"), std::string::npos) << st.message();
}

// The wire constants are curb::StatusCode's numbering.
TEST(Convert, StatusConstantsMatchStatusCode) {
  namespace C = curb_msgs::msg::dds_::Status_Constants;
  EXPECT_EQ(C::OK, static_cast<int>(StatusCode::kOk));
  EXPECT_EQ(C::INVALID_ARGUMENT, static_cast<int>(StatusCode::kInvalidArgument));
  EXPECT_EQ(C::DEADLINE_EXCEEDED, static_cast<int>(StatusCode::kDeadlineExceeded));
  EXPECT_EQ(C::RESOURCE_EXHAUSTED, static_cast<int>(StatusCode::kResourceExhausted));
  EXPECT_EQ(C::FAILED_PRECONDITION, static_cast<int>(StatusCode::kFailedPrecondition));
  EXPECT_EQ(C::INTERNAL, static_cast<int>(StatusCode::kInternal));
  EXPECT_EQ(C::UNAVAILABLE, static_cast<int>(StatusCode::kUnavailable));
  EXPECT_EQ(C::DATA_LOSS, static_cast<int>(StatusCode::kDataLoss));
  namespace R = curb_msgs::msg::dds_::Verdict_Constants;
  EXPECT_EQ(R::REASON_LEARNED_CONSTRAINT, static_cast<int>(ViolationReason::kLearnedConstraint));
  EXPECT_EQ(R::REASON_INVALID_INPUT, static_cast<int>(ViolationReason::kInvalidInput));
  namespace H = curb_msgs::msg::dds_::Health_Constants;
  EXPECT_EQ(H::STATE_CONFIGURING, static_cast<int>(ServiceHealth::State::kConfiguring));
  EXPECT_EQ(H::STATE_ACTIVE, static_cast<int>(ServiceHealth::State::kActive));
  EXPECT_EQ(H::STATE_SHUTTING_DOWN, static_cast<int>(ServiceHealth::State::kShuttingDown));
}

// Type names follow rmw_fastrtps (pkg::msg::dds_::Name_) and the endpoint table.
TEST(Wire, TypeNamesFollowRos2Conventions) {
  EXPECT_EQ(std::string(curb_msgs::msg::dds_::Scene_PubSubType().getName()), Info(Endpoint::kScene).type_name);
  EXPECT_EQ(std::string(nav_msgs::msg::dds_::OccupancyGrid_PubSubType().getName()),
            "nav_msgs::msg::dds_::OccupancyGrid_");
  EXPECT_EQ(std::string(curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType().getName()),
            Info(Endpoint::kCheckRequest).type_name);
  EXPECT_EQ(std::string(curb_msgs::srv::dds_::GetDrivableArea_Response_PubSubType().getName()),
            Info(Endpoint::kGetAreaReply).type_name);
  EXPECT_EQ(std::string(Info(Endpoint::kDrivableAreaGrid).topic), "rt/curb/drivable_area/grid");
  EXPECT_EQ(std::string(Info(Endpoint::kCheckRequest).topic), "rq/curb/check_trajectoriesRequest");
  EXPECT_EQ(std::string(Info(Endpoint::kCheckReply).topic), "rr/curb/check_trajectoriesReply");
  EXPECT_TRUE(Info(Endpoint::kDrivableAreaGrid).transient_local);
  EXPECT_EQ(Info(Endpoint::kDrivableAreaGrid).depth, 1);
}

TEST(Wire, CheckRequestRoundTripsThroughCdr) {
  curb_msgs::srv::dds_::CheckTrajectories_Request_ req;
  req.request_id("abc-1");
  ToWire(MakeScene(), &req.scene());
  std::vector<Trajectory> candidates(91);
  for (int c = 0; c < 91; ++c) {
    for (int k = 0; k <= 10; ++k) candidates[c].points.push_back({0.5 * k, 10.0 + 6.0 * k, 0.1 * c, 0.0, 12.0});
  }
  ToWire(candidates, &req.candidates());
  req.deadline(TimeToWire(1e9 + 0.25));
  const auto back = ThroughCdr<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(req);
  EXPECT_EQ(back.request_id(), "abc-1");
  std::vector<Trajectory> out;
  ASSERT_TRUE(FromWire(back.candidates(), WireLimits{}, "candidates", &out).ok());
  ASSERT_EQ(out.size(), 91u);
  EXPECT_DOUBLE_EQ(out[90].points[10].y_m, 9.0);
  EXPECT_NEAR(TimeFromWire(back.deadline()), 1e9 + 0.25, 1e-6);
}

}  // namespace
}  // namespace curb::msgs
