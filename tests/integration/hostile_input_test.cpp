// Hostile input over real DDS: a raw Fast DDS writer, registered under Curb's type names,
// publishes malformed bytes on every topic curbd and curb::client read (bad encapsulation,
// truncations, counts and lengths overwritten in real samples, random bytes). curbd and the
// client must survive every sample, count it, and go on answering correctly.
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <cstring>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <fstream>
#include <map>
#include <random>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/sample_decoder.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/msg/DrivableAreaPubSubTypes.h"
#include "curb_msgs/msg/HealthPubSubTypes.h"
#include "curb_msgs/msg/ScenePubSubTypes.h"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curb_msgs/srv/GetDrivableAreaPubSubTypes.h"
#include "curbd_process.hpp"
#include "raw_writer.hpp"

namespace curb {
namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using testing::Bytes;
using testing::RawWriters;
using testing::WaitMatched;

// Malformed variants of a real serialized sample, deterministic (seeded).
std::vector<Bytes> Malformed(const Bytes& real, std::uint32_t seed) {
  std::vector<Bytes> out;
  Bytes b = real;
  b[0] = 0x01;  // the encapsulation that aborted curbd (BadParamException in read_encapsulation)
  out.push_back(b);
  b = real;
  b[1] = 0x07;  // XCDR2
  out.push_back(b);
  out.emplace_back(real.begin(), real.begin() + static_cast<std::ptrdiff_t>(real.size() / 2));  // truncated
  out.emplace_back(real.begin(), real.begin() + 4);                                              // header only
  std::mt19937 rng(seed);
  for (int i = 0; i < 12; ++i) {  // counts and lengths overwritten at random aligned words
    b = real;
    for (int k = 0; k < 3; ++k) {
      const std::size_t word = 1 + rng() % ((b.size() - 4) / 4);
      const std::uint32_t value = (k % 2 == 0) ? 0x7fffffffu : 0x80000000u + rng() % 1000;
      std::memcpy(b.data() + 4 * word, &value, 4);
    }
    out.push_back(b);
  }
  for (int i = 0; i < 4; ++i) {  // random bytes behind a valid header
    Bytes r(200 + rng() % 2000);
    for (auto& x : r) x = static_cast<std::uint8_t>(rng());
    r[0] = 0;
    r[1] = 1;
    out.push_back(r);
  }
  return out;
}

long VmHwmKiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

TEST(HostileInput, MalformedSamplesOnEveryTopicAreDroppedAndCounted) {
  constexpr int kDomain = 150;
  auto cases = testing::LoadSceneCases(4);
  ASSERT_TRUE(cases.ok()) << cases.status().ToString();
  auto server = testing::CurbdProcess::Start(kDomain);
  ASSERT_TRUE(server.ok()) << server.status().ToString();

  client::ClientOptions options;
  options.domain_id = kDomain;
  options.profile_file = testing::LoopbackProfile();
  auto client = client::Client::Create(options);
  ASSERT_TRUE(client.ok()) << client.status().ToString();
  ASSERT_TRUE((*client)->WaitForServer(10s).ok()) << server->Log();
  std::atomic<int> areas{0};
  auto sub = (*client)->SubscribeDrivableArea([&areas](const DrivableMask&) { ++areas; });
  ASSERT_TRUE(sub.ok());

  // Real samples of every type the two sides read.
  const auto& c = (*cases)[0];
  msgs::wire::Scene scene;
  msgs::ToWire(c.scene, &scene);
  curb_msgs::srv::dds_::CheckTrajectories_Request_ check;
  check.request_id("hostile-1");
  check.scene(scene);
  msgs::ToWire(c.candidates, &check.candidates());
  curb_msgs::srv::dds_::GetDrivableArea_Request_ area_request;
  area_request.request_id("hostile-2");
  area_request.scene(scene);
  auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  ASSERT_TRUE(cfg.ok());
  auto oracle = RuleBasedOracle::Create(*cfg);
  ASSERT_TRUE(oracle.ok());
  auto road = RoadModel::Create(c.scene.road);
  ASSERT_TRUE(road.ok());
  auto verdicts = oracle->Check(c.scene, *road, c.candidates, {});
  auto mask = oracle->DrivableArea(c.scene, *road);
  ASSERT_TRUE(verdicts.ok() && mask.ok());
  curb_msgs::srv::dds_::CheckTrajectories_Response_ check_reply;
  msgs::ToWire(*verdicts, &check_reply.verdicts());
  curb_msgs::srv::dds_::GetDrivableArea_Response_ area_reply;
  msgs::ToWire(*mask, &area_reply.area());
  msgs::wire::Health health;
  msgs::ToWire(ServiceHealth{}, &health);

  struct Target {
    msgs::Endpoint endpoint;
    Bytes real;
    bool read_by_curbd;
  };
  const std::vector<Target> targets = {
      {msgs::Endpoint::kScene, testing::SerializeSample<curb_msgs::msg::dds_::Scene_PubSubType>(scene), true},
      {msgs::Endpoint::kCheckRequest, testing::SerializeSample<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(check), true},
      {msgs::Endpoint::kGetAreaRequest,
       testing::SerializeSample<curb_msgs::srv::dds_::GetDrivableArea_Request_PubSubType>(area_request), true},
      {msgs::Endpoint::kCheckReply,
       testing::SerializeSample<curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType>(check_reply), false},
      {msgs::Endpoint::kGetAreaReply,
       testing::SerializeSample<curb_msgs::srv::dds_::GetDrivableArea_Response_PubSubType>(area_reply), false},
      {msgs::Endpoint::kDrivableArea, testing::SerializeSample<curb_msgs::msg::dds_::DrivableArea_PubSubType>(area_reply.area()),
       false},
      {msgs::Endpoint::kHealth, testing::SerializeSample<curb_msgs::msg::dds_::Health_PubSubType>(health), false},
  };

  const long hwm_before = VmHwmKiB(server->pid());
  RawWriters raw(kDomain);
  ASSERT_TRUE(raw.ok());
  std::uint32_t seed = 1;
  std::uint64_t sent_to_curbd_requests = 0;
  std::uint64_t sent_to_curbd_scenes = 0;
  std::uint64_t sent_to_client = 0;
  for (const Target& t : targets) {
    const msgs::EndpointInfo& info = msgs::Info(t.endpoint);
    fdds::DataWriter* w = raw.Writer(info.topic, info.type_name);
    ASSERT_NE(w, nullptr) << info.topic;
    ASSERT_TRUE(WaitMatched(w, 1, 5s)) << info.topic << " found no reader";
    for (Bytes& bytes : Malformed(t.real, seed++)) {
      // Only the variants that cannot be decoded (an overwritten word may also land in a float
      // and leave a decodable sample, which curbd would answer as a request: not this test's
      // subject).
      void* probe = msgs::NewSample(t.endpoint);
      const bool decodable = msgs::DecodeSample(t.endpoint, bytes.data(), bytes.size(), msgs::WireLimits{}, probe).ok();
      msgs::DeleteSample(t.endpoint, probe);
      if (decodable) continue;
      ASSERT_TRUE(w->write(&bytes)) << info.topic;
      if (t.read_by_curbd && t.endpoint != msgs::Endpoint::kScene) ++sent_to_curbd_requests;
      if (t.read_by_curbd && t.endpoint == msgs::Endpoint::kScene) ++sent_to_curbd_scenes;
      if (!t.read_by_curbd) ++sent_to_client;
    }
    ASSERT_EQ(w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0)), ReturnCode_t::RETCODE_OK)
        << info.topic;
  }

  // Both alive, and answering correctly.
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(server->Running()) << server->Log();
  for (int i = 0; i < 4; ++i) {
    const auto& k = (*cases)[i];
    auto r = (*client)->Check(k.scene, k.candidates, 2s);
    ASSERT_TRUE(r.ok()) << r.status().ToString() << "\n" << server->Log();
    auto kr = RoadModel::Create(k.scene.road);
    auto expected = oracle->Check(k.scene, *kr, k.candidates, {});
    ASSERT_EQ(r->verdicts.size(), expected->size());
    for (std::size_t j = 0; j < expected->size(); ++j) {
      EXPECT_EQ(r->verdicts[j].is_valid, (*expected)[j].is_valid) << "scene " << i << " candidate " << j;
    }
  }
  auto a = (*client)->GetDrivableArea(c.scene, 2s);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->slices.size(), mask->slices.size());
  const int areas_before = areas.load();
  ASSERT_TRUE((*client)->PublishScene(c.scene).ok());
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (areas.load() == areas_before && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
  EXPECT_GT(areas.load(), areas_before) << "curbd's scene pipeline still publishes";

  // Counted on both sides: every malformed request reached curbd's reader (depth 64), at least
  // one scene (depth 1: newer samples may replace older ones before they are taken).
  std::optional<ServiceHealth> h;
  const auto health_until = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < health_until) {
    auto hr = (*client)->GetHealth(2s);
    ASSERT_TRUE(hr.ok());
    h = *hr;
    if (h->samples_rejected > sent_to_curbd_requests) break;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_GT(h->samples_rejected, sent_to_curbd_requests);
  EXPECT_LE(h->samples_rejected, sent_to_curbd_requests + sent_to_curbd_scenes);
  EXPECT_GE(sent_to_curbd_requests, 10u);
  EXPECT_GE((*client)->samples_rejected(), 20u) << "of " << sent_to_client << " sent to the client's topics";
  EXPECT_NE(server->Log().find("dropped a sample from"), std::string::npos) << server->Log();
  const long hwm_after = VmHwmKiB(server->pid());
  std::printf("curbd peak RSS %.1f MB before, %.1f MB after the malformed samples; %llu rejected by curbd, %llu by "
              "the client\n",
              hwm_before / 1024.0, hwm_after / 1024.0, static_cast<unsigned long long>(h->samples_rejected),
              static_cast<unsigned long long>((*client)->samples_rejected()));
  EXPECT_LT(hwm_after - hwm_before, 64 * 1024) << "peak RSS grew by more than 64 MiB";

  client->reset();
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

}  // namespace
}  // namespace curb
