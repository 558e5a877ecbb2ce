// Two curbd replicas on one domain in different DDS partitions (curbd's `partition` key, the
// client's ClientOptions::partition): each client is served by its partition's replica only, a
// client of the default partition by neither, and a client whose replica died is not served by
// the other partition's. Replicas are told apart by the queue capacity their health reports.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curbd_process.hpp"

namespace curb {
namespace {

using namespace std::chrono_literals;
constexpr int kDomain = 141;

std::unique_ptr<client::Client> Connect(const std::string& partition) {
  client::ClientOptions o;
  o.domain_id = kDomain;
  o.profile_file = testing::LoopbackProfile();
  o.partition = partition;
  auto c = client::Client::Create(o);
  return c.ok() ? std::move(c).value() : nullptr;
}

TEST(Partitions, EachClientIsServedByItsPartitionsReplicaOnly) {
  auto a = testing::CurbdProcess::Start(
      kDomain, testing::WriteTempFile("curbd_fleet_a.yaml",
                                      testing::CurbdConfigWith({{"partition", "fleet_a"}, {"queue_capacity", "17"}})));
  auto b = testing::CurbdProcess::Start(
      kDomain, testing::WriteTempFile("curbd_fleet_b.yaml",
                                      testing::CurbdConfigWith({{"partition", "fleet_b"}, {"queue_capacity", "23"}})));
  ASSERT_TRUE(a.ok() && b.ok());
  auto client_a = Connect("fleet_a");
  auto client_b = Connect("fleet_b");
  auto client_default = Connect("");
  ASSERT_TRUE(client_a && client_b && client_default);
  ASSERT_TRUE(client_a->WaitForServer(30s).ok()) << a->Log();
  ASSERT_TRUE(client_b->WaitForServer(30s).ok()) << b->Log();
  EXPECT_NE(a->Log().find("partition fleet_a"), std::string::npos) << a->Log();

  auto health_a = client_a->GetHealth(5s);
  auto health_b = client_b->GetHealth(5s);
  ASSERT_TRUE(health_a.ok() && health_b.ok());
  EXPECT_EQ(health_a->queue_capacity, 17u);
  EXPECT_EQ(health_b->queue_capacity, 23u);
  EXPECT_FALSE(client_default->WaitForServer(2s).ok()) << "no replica serves the default partition";

  auto cases = testing::LoadSceneCases(1);
  ASSERT_TRUE(cases.ok());
  const testing::SceneCase& sc = cases->front();
  auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  ASSERT_TRUE(cfg.ok());
  auto oracle = RuleBasedOracle::Create(*cfg);
  auto road = RoadModel::Create(sc.scene.road);
  ASSERT_TRUE(oracle.ok() && road.ok());
  auto expected = oracle->Check(sc.scene, *road, sc.candidates, CheckOptions{});
  ASSERT_TRUE(expected.ok());
  for (client::Client* c : {client_a.get(), client_b.get()}) {
    auto reply = c->Check(sc.scene, sc.candidates, 5s);
    ASSERT_TRUE(reply.ok()) << reply.status().ToString();
    ASSERT_EQ(reply->verdicts.size(), expected->size());
    for (size_t j = 0; j < expected->size(); ++j) EXPECT_EQ(reply->verdicts[j].is_valid, (*expected)[j].is_valid);
  }

  // fleet_a's replica dies: its client is not served by fleet_b's.
  ASSERT_EQ(a->Stop(SIGKILL), -1);
  std::this_thread::sleep_for(1500ms);  // the client's liveness lease (1 s) runs out
  auto orphan = client_a->Check(sc.scene, sc.candidates, 1s);
  EXPECT_FALSE(orphan.ok());
  EXPECT_EQ(orphan.status().code(), StatusCode::kUnavailable) << orphan.status().ToString();
  std::this_thread::sleep_for(1200ms);  // a health report (1 s period) after the orphaned call
  auto after_b = client_b->GetHealth(5s);
  ASSERT_TRUE(after_b.ok());
  EXPECT_EQ(after_b->requests_ok, 1u) << "fleet_b's replica answered a request of fleet_a's client";
  EXPECT_EQ(after_b->requests_failed, 0u);
  EXPECT_EQ(b->Stop(SIGTERM), 0) << b->Log();
}

TEST(Partitions, AWildcardOrMalformedPartitionIsAnErrorNamingTheKey) {
  auto p = testing::CurbdProcess::Start(
      kDomain, testing::WriteTempFile("curbd_bad_partition.yaml", testing::CurbdConfigWith({{"partition", "\"fleet*\""}})));
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->Wait(30s), 1) << p->Log();
  EXPECT_NE(p->Log().find("partition: 'fleet*'"), std::string::npos) << p->Log();
  client::ClientOptions o;
  o.domain_id = kDomain;
  o.profile_file = testing::LoopbackProfile();
  o.partition = "fleet?";
  auto c = client::Client::Create(o);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(c.status().message().find("partition 'fleet?'"), std::string::npos) << c.status().ToString();
}

}  // namespace
}  // namespace curb
