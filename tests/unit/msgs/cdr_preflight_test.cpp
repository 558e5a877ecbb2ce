// The preflight walk and the guarded decoder (idl/src/cdr_preflight.cpp, sample_decoder.cpp) on
// real samples: real NGSIM scenes, the reference planner's candidates and the rule-based
// drivable area, serialized by the generated type supports. No DDS participant is created.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstring>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <vector>

#include "curb/msgs/cdr_preflight.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/occupancy_grid.hpp"
#include "curb/msgs/sample_decoder.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/msg/DrivableAreaPubSubTypes.h"
#include "curb_msgs/msg/HealthPubSubTypes.h"
#include "curb_msgs/msg/ScenePubSubTypes.h"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curb_msgs/srv/GetDrivableAreaPubSubTypes.h"
#include "curbd_process.hpp"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"

namespace curb::msgs {
namespace {

using Bytes = std::vector<std::uint8_t>;
using CheckRequest = curb_msgs::srv::dds_::CheckTrajectories_Request_;
using CheckResponse = curb_msgs::srv::dds_::CheckTrajectories_Response_;
using AreaRequest = curb_msgs::srv::dds_::GetDrivableArea_Request_;
using AreaResponse = curb_msgs::srv::dds_::GetDrivableArea_Response_;

// What the generated type support puts on the wire for `value`.
template <typename PubSubType, typename T>
Bytes Serialize(const T& value) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&value))());
  EXPECT_TRUE(type.serialize(const_cast<T*>(&value), &payload));
  return Bytes(payload.data, payload.data + payload.length);
}

// One real sample of every endpoint's type, from real scenes.
struct Samples {
  std::vector<std::pair<Endpoint, Bytes>> all;
  Bytes scene, check_request;
};

const Samples& RealSamples() {
  static const Samples samples = [] {
    Samples s;
    auto cases = testing::LoadSceneCases(3);
    EXPECT_TRUE(cases.ok()) << cases.status().ToString();
    if (!cases.ok()) return s;
    auto config = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
    EXPECT_TRUE(config.ok()) << config.status().ToString();
    auto oracle = RuleBasedOracle::Create(*config);
    EXPECT_TRUE(oracle.ok()) << oracle.status().ToString();
    for (const auto& c : *cases) {
      wire::Scene scene;
      ToWire(c.scene, &scene);
      s.scene = Serialize<curb_msgs::msg::dds_::Scene_PubSubType>(scene);
      s.all.emplace_back(Endpoint::kScene, s.scene);

      CheckRequest check;
      check.request_id("planner-42.1-7");
      check.scene(scene);
      ToWire(c.candidates, &check.candidates());
      check.deadline(TimeToWire(c.scene.stamp_s + 0.2));
      s.check_request = Serialize<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(check);
      s.all.emplace_back(Endpoint::kCheckRequest, s.check_request);

      AreaRequest area_request;
      area_request.request_id("planner-42.1-8");
      area_request.scene(scene);
      s.all.emplace_back(Endpoint::kGetAreaRequest,
                         Serialize<curb_msgs::srv::dds_::GetDrivableArea_Request_PubSubType>(area_request));

      auto road = RoadModel::Create(c.scene.road);
      EXPECT_TRUE(road.ok());
      auto verdicts = oracle->Check(c.scene, *road, c.candidates, {});
      EXPECT_TRUE(verdicts.ok()) << verdicts.status().ToString();
      CheckResponse check_reply;
      check_reply.request_id(check.request_id());
      ToWire(Status::Ok(), &check_reply.status());
      ToWire(*verdicts, &check_reply.verdicts());
      check_reply.queue_time_s(1e-4);
      check_reply.compute_time_s(3e-4);
      s.all.emplace_back(Endpoint::kCheckReply,
                         Serialize<curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType>(check_reply));

      auto mask = oracle->DrivableArea(c.scene, *road);
      EXPECT_TRUE(mask.ok()) << mask.status().ToString();
      AreaResponse area_reply;
      area_reply.request_id(area_request.request_id());
      ToWire(Status::Ok(), &area_reply.status());
      ToWire(*mask, &area_reply.area());
      s.all.emplace_back(Endpoint::kGetAreaReply,
                         Serialize<curb_msgs::srv::dds_::GetDrivableArea_Response_PubSubType>(area_reply));
      s.all.emplace_back(Endpoint::kDrivableArea,
                         Serialize<curb_msgs::msg::dds_::DrivableArea_PubSubType>(area_reply.area()));
      wire::OccupancyGrid grid;
      EXPECT_TRUE(ToOccupancyGrid(*mask, 0, 0.5, &grid).ok());
      s.all.emplace_back(Endpoint::kDrivableAreaGrid, Serialize<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>(grid));
    }
    ServiceHealth h;
    h.state = ServiceHealth::State::kActive;
    h.backend = "learned";
    h.model = "models/default";
    h.requests_ok = 12;
    h.samples_rejected = 3;
    h.uptime_s = 5.5;
    wire::Health health;
    ToWire(h, &health);
    s.all.emplace_back(Endpoint::kHealth, Serialize<curb_msgs::msg::dds_::Health_PubSubType>(health));
    return s;
  }();
  return samples;
}

Status Decode(Endpoint endpoint, const Bytes& bytes, const WireLimits& limits = {}, PreflightInfo* info = nullptr) {
  void* sample = NewSample(endpoint);
  const Status status = DecodeSample(endpoint, bytes.data(), bytes.size(), limits, sample, info);
  DeleteSample(endpoint, sample);
  return status;
}

TEST(CdrPreflight, WalksEveryRealSampleToItsLastByte) {
  ASSERT_EQ(RealSamples().all.size(), 3u * 7u + 1u);
  for (const auto& [endpoint, bytes] : RealSamples().all) {
    PreflightInfo info;
    const Status status = PreflightSample(endpoint, bytes.data(), bytes.size(), WireLimits{}, &info);
    ASSERT_TRUE(status.ok()) << Info(endpoint).topic << ": " << status.ToString();
    // A field missing from (or extra in) the walk would end it elsewhere.
    EXPECT_EQ(info.bytes_walked, bytes.size()) << Info(endpoint).topic;
    EXPECT_TRUE(Decode(endpoint, bytes).ok()) << Info(endpoint).topic;
  }
}

TEST(CdrPreflight, ReadsTheRequestIdOfRequestsAndReplies) {
  PreflightInfo info;
  const Bytes& b = RealSamples().check_request;
  ASSERT_TRUE(PreflightSample(Endpoint::kCheckRequest, b.data(), b.size(), WireLimits{}, &info).ok());
  EXPECT_EQ(info.request_id, "planner-42.1-7");
}

TEST(CdrPreflight, RefusesEveryTruncationOfARealSample) {
  for (const auto& [endpoint, bytes] : RealSamples().all) {
    // Every length up to 2 KB, then every 61st (the samples are up to ~200 KB).
    for (std::size_t n = 0; n < bytes.size(); n += (n < 2048 ? 1 : 61)) {
      const Bytes cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(n));
      const Status status = Decode(endpoint, cut);
      ASSERT_FALSE(status.ok()) << Info(endpoint).topic << " cut at " << n << " of " << bytes.size();
      ASSERT_EQ(status.code(), StatusCode::kInvalidArgument) << status.ToString();
    }
  }
}

TEST(CdrPreflight, RefusesAnEncapsulationOtherThanPlainCdr) {
  Bytes b = RealSamples().scene;
  for (std::uint8_t first : {1, 0x80, 0xff}) {
    b[0] = first;
    const Status status = Decode(Endpoint::kScene, b);
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(status.message().find("encapsulation"), std::string::npos) << status.ToString();
  }
  b[0] = 0;
  b[1] = 7;  // XCDR2 little endian: not what curb's types are written in
  EXPECT_EQ(Decode(Endpoint::kScene, b).code(), StatusCode::kInvalidArgument);
  b[1] = 0;  // big endian: a valid encapsulation, but the little-endian body then reads as garbage
  EXPECT_FALSE(Decode(Endpoint::kScene, b).ok());
}

// Every aligned 32-bit word of a real scene and check request set to 2^31, then to 0xffffffff:
// the counts and lengths among them must be refused before anything is allocated for them.
TEST(CdrPreflight, BogusCountsAllocateNothing) {
  rusage before{};
  getrusage(RUSAGE_SELF, &before);
  int refused = 0;
  int tried = 0;
  for (const Bytes* original : {&RealSamples().scene, &RealSamples().check_request}) {
    const Endpoint endpoint = original == &RealSamples().scene ? Endpoint::kScene : Endpoint::kCheckRequest;
    const std::size_t words = std::min<std::size_t>((original->size() - 4) / 4, 4000);
    for (std::size_t w = 0; w < words; ++w) {
      for (std::uint32_t value : {0x80000000u, 0xffffffffu}) {
        Bytes b = *original;
        std::memcpy(b.data() + 4 + 4 * w, &value, 4);
        ++tried;
        if (!Decode(endpoint, b).ok()) ++refused;
      }
    }
  }
  rusage after{};
  getrusage(RUSAGE_SELF, &after);
  EXPECT_GT(refused, 0);
  EXPECT_GT(tried, 10000);
  // ru_maxrss is in KiB: the peak grew by less than 64 MiB over all the decodes.
  EXPECT_LT(after.ru_maxrss - before.ru_maxrss, 64 * 1024) << refused << " of " << tried << " refused";
}

TEST(CdrPreflight, NamesTheFieldBeyondALimit) {
  WireLimits small;
  small.max_objects = 1;
  small.max_candidates = 10;
  small.max_polyline_points = 10;
  const Status status = Decode(Endpoint::kCheckRequest, RealSamples().check_request, small);
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted);
  // The first field over a limit in wire order: the scene's objects, else the reference line.
  EXPECT_TRUE(status.message().rfind("scene.objects: ", 0) == 0 ||
              status.message().rfind("scene.road.reference_line: ", 0) == 0)
      << status.ToString();
  small = WireLimits{};
  small.max_candidates = 10;
  const Status candidates = Decode(Endpoint::kCheckRequest, RealSamples().check_request, small);
  EXPECT_EQ(candidates.code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(candidates.message(), "candidates: 91 elements exceed the limit of 10");
  small = WireLimits{};
  small.max_sample_bytes = 1000;
  const Status bytes = Decode(Endpoint::kCheckRequest, RealSamples().check_request, small);
  EXPECT_EQ(bytes.code(), StatusCode::kResourceExhausted);
  EXPECT_NE(bytes.message().find("max_sample_bytes 1000"), std::string::npos) << bytes.ToString();
  PreflightInfo info;
  small = WireLimits{};
  small.max_candidates = 10;
  (void)Decode(Endpoint::kCheckRequest, RealSamples().check_request, small, &info);
  EXPECT_EQ(info.request_id, "planner-42.1-7") << "read before the field that failed";
}

TEST(CdrPreflight, RefusesABooleanThatIsNeitherZeroNorOne) {
  // Where stop_at_first_violation sits: the one byte that differs between two requests that
  // differ only in it.
  CheckRequest a;
  a.request_id("x");
  a.stop_at_first_violation(false);
  CheckRequest b = a;
  b.stop_at_first_violation(true);
  const Bytes ba = Serialize<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(a);
  Bytes bb = Serialize<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(b);
  ASSERT_EQ(ba.size(), bb.size());
  std::size_t at = 0;
  int differing = 0;
  for (std::size_t i = 0; i < ba.size(); ++i) {
    if (ba[i] != bb[i]) {
      at = i;
      ++differing;
    }
  }
  ASSERT_EQ(differing, 1);
  EXPECT_TRUE(Decode(Endpoint::kCheckRequest, bb).ok());
  bb[at] = 2;
  const Status status = Decode(Endpoint::kCheckRequest, bb);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("stop_at_first_violation: boolean byte 2"), std::string::npos) << status.ToString();
}

TEST(CdrPreflight, ADecodeThatFailsLeavesADefaultSample) {
  auto* scene = static_cast<wire::Scene*>(NewSample(Endpoint::kScene));
  const Bytes& good = RealSamples().scene;
  ASSERT_TRUE(DecodeSample(Endpoint::kScene, good.data(), good.size(), WireLimits{}, scene).ok());
  EXPECT_FALSE(scene->road().reference_line().empty());
  const Bytes cut(good.begin(), good.end() - 3);
  EXPECT_FALSE(DecodeSample(Endpoint::kScene, cut.data(), cut.size(), WireLimits{}, scene).ok());
  EXPECT_TRUE(scene->road().reference_line().empty());
  EXPECT_TRUE(scene->objects().empty());
  DeleteSample(Endpoint::kScene, scene);
}

}  // namespace
}  // namespace curb::msgs
