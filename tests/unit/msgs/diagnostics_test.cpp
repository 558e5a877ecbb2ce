// curbd's health as ROS 2 diagnostics (curb/msgs/diagnostics.hpp): the level, the message and
// the key-values, and the bytes on the wire read back through the guarded decoder.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "curb/msgs/diagnostics.hpp"
#include "curb/msgs/sample_decoder.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"

namespace curb::msgs {
namespace {

ServiceHealth Active() {
  ServiceHealth h;
  h.state = ServiceHealth::State::kActive;
  h.backend = "learned_dense";
  h.model = "models/default";
  h.scenes_received = 120;
  h.areas_published = 118;
  h.requests_ok = 40;
  h.requests_failed = 3;
  h.samples_rejected = 2;
  h.queue_capacity = 64;
  h.uptime_s = 12.5;
  h.stamp_s = 1700000000.25;
  return h;
}

std::map<std::string, std::string> Values(const wire::DiagnosticArray& d) {
  std::map<std::string, std::string> out;
  for (const auto& kv : d.status().at(0).values()) out[kv.key()] = kv.value();
  return out;
}

TEST(Diagnostics, TheLevelSaysStaleWarnOrOk) {
  DiagnosticsReport report;
  report.scenes_in_period = 20;
  EXPECT_EQ(LevelOf(Active(), report), DiagnosticLevel::kOk);
  report.out_of_distribution_in_period = 1;
  EXPECT_EQ(LevelOf(Active(), report), DiagnosticLevel::kWarn);
  ServiceHealth stopping = Active();
  stopping.state = ServiceHealth::State::kShuttingDown;
  EXPECT_EQ(LevelOf(stopping, report), DiagnosticLevel::kStale);
}

TEST(Diagnostics, OneStatusCarriesEveryCounter) {
  DiagnosticsReport report;
  report.name = "curbd";
  report.hardware_id = "vehicle-computer-1";
  report.scenes_in_period = 20;
  report.out_of_distribution_in_period = 3;
  wire::DiagnosticArray d;
  ToWire(Active(), report, &d);
  EXPECT_EQ(d.header().stamp().sec(), 1700000000);
  EXPECT_EQ(d.header().stamp().nanosec(), 250000000u);
  ASSERT_EQ(d.status().size(), 1u);
  const auto& s = d.status()[0];
  EXPECT_EQ(s.level(), 1);  // WARN
  EXPECT_EQ(s.name(), "curbd");
  EXPECT_EQ(s.hardware_id(), "vehicle-computer-1");
  EXPECT_NE(s.message().find("3 of 20 scenes"), std::string::npos) << s.message();
  const auto v = Values(d);
  EXPECT_EQ(v.at("state"), "active");
  EXPECT_EQ(v.at("backend"), "learned_dense");
  EXPECT_EQ(v.at("requests_ok"), "40");
  EXPECT_EQ(v.at("requests_failed"), "3");
  EXPECT_EQ(v.at("samples_rejected"), "2");
  EXPECT_EQ(v.at("areas_published"), "118");
  EXPECT_EQ(v.at("queue_capacity"), "64");
  EXPECT_EQ(v.at("uptime_s"), "12.5");
  EXPECT_EQ(v.at("out_of_distribution_in_period"), "3");
  EXPECT_EQ(v.size(), 17u);
}

TEST(Diagnostics, TheSerializedSampleDecodesThroughTheGuard) {
  wire::DiagnosticArray d;
  ToWire(Active(), DiagnosticsReport{}, &d);
  diagnostic_msgs::msg::dds_::DiagnosticArray_PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&d)());
  ASSERT_TRUE(type.serialize(&d, &payload));
  wire::DiagnosticArray back;
  ASSERT_TRUE(DecodeSample(Endpoint::kDiagnostics, payload.data, payload.length, WireLimits{}, &back).ok());
  EXPECT_EQ(back.status().at(0).message(), "serving learned_dense");
  EXPECT_EQ(Values(back), Values(d));
  // Truncated: an error naming the field, never an exception.
  const Status cut = DecodeSample(Endpoint::kDiagnostics, payload.data, payload.length / 2, WireLimits{}, &back);
  EXPECT_EQ(cut.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(cut.message().find("diagnostics"), std::string::npos) << cut.message();
}

}  // namespace
}  // namespace curb::msgs
