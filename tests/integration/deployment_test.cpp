// Deployment shapes on loopback. curbd replicas on one domain (told apart by the queue capacity
// their health reports):
// - in different DDS partitions (curbd's `partition` key, the client's ClientOptions::partition):
//   each client is served by its partition's replica only, a client of the default partition by
//   neither, and a client whose replica died is not served by the other partition's;
// - in one partition: the clients spread over the replicas (each chooses one by rendezvous
//   hashing, curb/msgs/replica_choice.hpp), every request is computed and answered once, and when
//   a replica is SIGKILLed its clients move to the other one.
// And one curbd next to its planner with config/fastdds_local.xml (shared memory + UDP on
// 127.0.0.1).
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curbd_process.hpp"

namespace curb {
namespace {

using namespace std::chrono_literals;
constexpr int kDomain = 141;

std::unique_ptr<client::Client> Connect(const std::string& partition, int domain = kDomain) {
  client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = testing::LoopbackProfile();
  o.partition = partition;
  auto c = client::Client::Create(o);
  return c.ok() ? std::move(c).value() : nullptr;
}

// The rule-based oracle's verdicts for `sc`: what every curbd of these tests answers.
Result<std::vector<TrajectoryVerdict>> OracleVerdicts(const testing::SceneCase& sc) {
  CURB_ASSIGN_OR_RETURN(auto cfg, LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml"));
  CURB_ASSIGN_OR_RETURN(auto oracle, RuleBasedOracle::Create(cfg));
  CURB_ASSIGN_OR_RETURN(auto road, RoadModel::Create(sc.scene.road));
  return oracle.Check(sc.scene, road, sc.candidates, CheckOptions{});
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
  auto expected = OracleVerdicts(sc);
  ASSERT_TRUE(expected.ok()) << expected.status().ToString();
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

TEST(Replicas, ClientsSpreadOverAPartitionsReplicasAndMoveWhenOneDies) {
  constexpr int kReplicaDomain = 143;
  constexpr int kClients = 12;
  auto r1 = testing::CurbdProcess::Start(
      kReplicaDomain, testing::WriteTempFile("curbd_r1.yaml", testing::CurbdConfigWith(
                                                                  {{"partition", "fleet"}, {"queue_capacity", "31"}})));
  auto r2 = testing::CurbdProcess::Start(
      kReplicaDomain, testing::WriteTempFile("curbd_r2.yaml", testing::CurbdConfigWith(
                                                                  {{"partition", "fleet"}, {"queue_capacity", "32"}})));
  ASSERT_TRUE(r1.ok() && r2.ok());
  auto cases = testing::LoadSceneCases(1);
  ASSERT_TRUE(cases.ok());
  const testing::SceneCase& sc = cases->front();
  auto expected = OracleVerdicts(sc);
  ASSERT_TRUE(expected.ok()) << expected.status().ToString();
  auto check = [&](client::Client& c, std::chrono::milliseconds timeout) -> Status {
    auto reply = c.Check(sc.scene, sc.candidates, timeout);
    if (!reply.ok()) return reply.status();
    EXPECT_EQ(reply->verdicts.size(), expected->size());
    for (size_t j = 0; j < expected->size() && j < reply->verdicts.size(); ++j) {
      EXPECT_EQ(reply->verdicts[j].is_valid, (*expected)[j].is_valid) << "candidate " << j;
    }
    return Status::Ok();
  };

  std::vector<std::unique_ptr<client::Client>> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(Connect("fleet", kReplicaDomain));
    ASSERT_NE(clients.back(), nullptr);
  }
  // Both replicas known to every client before it chooses for good (a client that saw one
  // replica's health first may move once the other's arrives).
  std::this_thread::sleep_for(1500ms);
  std::map<std::uint32_t, std::vector<client::Client*>> by_replica;  // queue capacity -> clients
  for (auto& c : clients) {
    ASSERT_TRUE(c->WaitForServer(30s).ok()) << r1->Log() << r2->Log();
    for (int k = 0; k < 3; ++k) {
      const Status st = check(*c, 5s);
      ASSERT_TRUE(st.ok()) << st.ToString();
    }
    auto h = c->GetHealth(5s);
    ASSERT_TRUE(h.ok());
    by_replica[h->queue_capacity].push_back(c.get());
  }
  ASSERT_EQ(by_replica.size(), 2u) << "12 clients all chose one replica (probability 2^-11)";
  // Each request computed once, by one replica or the other: curbd reports its health once a
  // period, so wait (up to 10 s, for slow builds such as the sanitized one) for reports that
  // count every check, then one more period: the sum must stay exactly the number of checks.
  // (Per replica the counts can differ from its clients' number: a client that saw the other
  // replica's health only after its first checks moved once, as the comment above says.)
  const auto served = [&]() -> Result<std::uint64_t> {  // the latest count of each replica, summed
    std::map<std::uint32_t, std::uint64_t> latest;
    for (auto& c : clients) {
      CURB_ASSIGN_OR_RETURN(ServiceHealth h, c->GetHealth(5s));
      latest[h.queue_capacity] = std::max(latest[h.queue_capacity], h.requests_ok);
    }
    std::uint64_t sum = 0;
    for (const auto& [capacity, ok] : latest) sum += ok;
    return sum;
  };
  const std::uint64_t checks = 3 * clients.size();
  const auto until = std::chrono::steady_clock::now() + 10s;
  for (;;) {
    auto sum = served();
    ASSERT_TRUE(sum.ok()) << sum.status().ToString();
    if (*sum >= checks || std::chrono::steady_clock::now() > until) break;
    std::this_thread::sleep_for(200ms);
  }
  std::this_thread::sleep_for(1200ms);
  auto sum = served();
  ASSERT_TRUE(sum.ok()) << sum.status().ToString();
  EXPECT_EQ(*sum, checks) << "every request computed once by one of the replicas";
  std::uint64_t unmatched = 0;
  for (auto& c : clients) unmatched += c->unmatched_replies();
  EXPECT_EQ(unmatched, 0u) << "a request was answered twice";

  // r1 (queue capacity 31) dies: its clients move to r2.
  const auto killed = std::chrono::steady_clock::now();
  ASSERT_EQ(r1->Stop(SIGKILL), -1);
  double worst_s = 0;
  for (client::Client* c : by_replica[31]) {
    Status last = UnavailableError("not tried");
    while (std::chrono::steady_clock::now() - killed < 10s) {
      last = check(*c, 500ms);
      if (last.ok()) break;
      EXPECT_TRUE(last.code() == StatusCode::kUnavailable || last.code() == StatusCode::kDeadlineExceeded)
          << last.ToString();
      std::this_thread::sleep_for(20ms);
    }
    ASSERT_TRUE(last.ok()) << "a client of the killed replica was not served again: " << last.ToString();
    worst_s = std::max(worst_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count());
    auto h = c->GetHealth(5s);
    ASSERT_TRUE(h.ok());
    EXPECT_EQ(h->queue_capacity, 32u);
  }
  std::printf("failover: the last client of the killed replica was served again %.2f s after SIGKILL\n", worst_s);
  EXPECT_LT(worst_s, 3.0) << "documented failover bound (docs/deployment.md)";
  for (client::Client* c : by_replica[32]) EXPECT_TRUE(check(*c, 5s).ok());
  EXPECT_EQ(r2->Stop(SIGTERM), 0) << r2->Log();
}

TEST(LocalProfile, SharedMemoryAndLoopbackServeAPlanner) {
  constexpr int kLocalDomain = 146;
  const std::string profile = std::string(CURB_SOURCE_DIR) + "/config/fastdds_local.xml";
  auto server = testing::CurbdProcess::Start(kLocalDomain, "", {"--profile", profile});
  ASSERT_TRUE(server.ok());
  client::ClientOptions o;
  o.domain_id = kLocalDomain;
  o.profile_file = profile;
  auto c = client::Client::Create(o);
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  ASSERT_TRUE((*c)->WaitForServer(30s).ok()) << server->Log();
  auto cases = testing::LoadSceneCases(3);
  ASSERT_TRUE(cases.ok());
  for (const auto& sc : *cases) {
    auto expected = OracleVerdicts(sc);
    auto reply = (*c)->Check(sc.scene, sc.candidates, 5s);
    ASSERT_TRUE(expected.ok() && reply.ok()) << reply.status().ToString();
    ASSERT_EQ(reply->verdicts.size(), expected->size());
    for (size_t j = 0; j < expected->size(); ++j) {
      EXPECT_EQ(reply->verdicts[j].is_valid, (*expected)[j].is_valid);
      EXPECT_EQ(reply->verdicts[j].first_violation_index, (*expected)[j].first_violation_index);
    }
  }
  EXPECT_NE(server->Log().find("fastdds_local.xml"), std::string::npos) << server->Log();
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

}  // namespace
}  // namespace curb
