// DDS Security: planner, monitor, plain, intruder and rogue participants against a secure curbd.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "curb/road/road_model.hpp"
#include "expect_same_verdicts.hpp"
#include "security_test_support.hpp"

namespace curb::security_test {
namespace {

using curb::testing::ExpectSameVerdicts;

// =============================================================================================
// The roles against a secure curbd
// =============================================================================================

void ExpectSameMask(const DrivableMask& got, const DrivableMask& expected, const std::string& what) {
  EXPECT_EQ(got.spec.rows, expected.spec.rows) << what;
  EXPECT_EQ(got.spec.cols, expected.spec.cols) << what;
  ASSERT_EQ(got.slices.size(), expected.slices.size()) << what;
  for (size_t k = 0; k < got.slices.size(); ++k) {
    EXPECT_EQ(got.slices[k].free_probability, expected.slices[k].free_probability) << what << " slice " << k;
  }
}

TEST_F(Security, TheAuthorisedPlannerIsServedLikeTheInProcessOracle) {
  StartSecure(170);
  RuleBasedOracle local = LocalOracle();
  for (size_t i = 0; i < 20; ++i) {
    const auto& c = Cases()[i];
    const std::string what = c.window + " vehicle " + std::to_string(c.vehicle_id) + " frame " + std::to_string(c.frame);
    auto road = RoadModel::Create(c.scene.road);
    ASSERT_TRUE(road.ok());
    auto expected = local.Check(c.scene, *road, c.candidates, CheckOptions{});
    ASSERT_TRUE(expected.ok());
    auto reply = planner_->Check(c.scene, c.candidates, 2s);
    ASSERT_TRUE(reply.ok()) << what << ": " << reply.status().ToString();
    ExpectSameVerdicts(reply->verdicts, *expected, what);
    if (i % 4 == 0) {
      auto mask = planner_->GetDrivableArea(c.scene, 2s);
      ASSERT_TRUE(mask.ok()) << mask.status().ToString();
      auto expected_mask = local.DrivableArea(c.scene, *road);
      ASSERT_TRUE(expected_mask.ok());
      ExpectSameMask(*mask, *expected_mask, what);
    }
  }
  // Published scenes: one mask each, equal to the local one.
  std::mutex mu;
  std::condition_variable cv;
  std::vector<DrivableMask> received;
  auto sub = planner_->SubscribeDrivableArea([&](const DrivableMask& m) {
    std::lock_guard<std::mutex> lock(mu);
    received.push_back(m);
    cv.notify_all();
  });
  ASSERT_TRUE(sub.ok());
  for (size_t i = 0; i < 8; ++i) {
    const auto& c = Cases()[i * 2];
    ASSERT_TRUE(planner_->PublishScene(c.scene).ok());
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return received.size() == i + 1; }))
        << "no mask for scene " << i << "\n"
        << server_->Log();
    auto road = RoadModel::Create(c.scene.road);
    auto expected = local.DrivableArea(c.scene, *road);
    ASSERT_TRUE(expected.ok());
    EXPECT_NEAR(received.back().stamp_s, c.scene.stamp_s, 1e-6);
    ExpectSameMask(received.back(), *expected, "published scene " + std::to_string(i));
  }
  planner_->Unsubscribe(*sub);
  auto health = planner_->GetHealth(2s);
  ASSERT_TRUE(health.ok()) << health.status().ToString();
  EXPECT_EQ(health->state, ServiceHealth::State::kActive);
}

TEST_F(Security, TheMonitorReadsMasksGridsAndHealthButCanWriteNothing) {
  StartSecure(171);
  auto monitor = Probe::Create(171, kSecureLoopback, kMonitorRole, kAllEndpoints);
  ASSERT_TRUE(monitor.ok()) << monitor.status().ToString();
  Probe& m = **monitor;
  // Readers: granted on the three curbd topics, refused elsewhere (the planner's scenes and
  // requests, and the replies meant for planners).
  for (Endpoint e : {Endpoint::kDrivableArea, Endpoint::kDrivableAreaGrid, Endpoint::kHealth, Endpoint::kDiagnostics}) {
    EXPECT_TRUE(m.HasReader(e)) << msgs::Info(e).topic << ": " << m.Refused(e).ToString();
  }
  for (Endpoint e : {Endpoint::kScene, Endpoint::kCheckRequest, Endpoint::kGetAreaRequest, Endpoint::kCheckReply,
                     Endpoint::kGetAreaReply}) {
    EXPECT_FALSE(m.HasReader(e)) << msgs::Info(e).topic << ": the monitor may not read it";
  }
  // Writers: none at all, so it can neither publish a scene nor call a service.
  for (Endpoint e : kAllEndpoints) {
    auto w = m.participant().CreateWriter(e);
    EXPECT_FALSE(w.ok()) << msgs::Info(e).topic << ": the monitor created a writer";
    if (!w.ok()) {
      EXPECT_EQ(w.status().code(), StatusCode::kUnavailable);
    }
  }
  // A curb::client::Client with the monitor's permissions: only as a read-only client (a full
  // one creates request and scene writers up front, which the permissions refuse).
  auto as_client = MakeClient(171, kSecureLoopback, kMonitorRole);
  ASSERT_FALSE(as_client.ok());
  EXPECT_EQ(as_client.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(as_client.status().message().find("rq/curb/check_trajectoriesRequest"), std::string::npos)
      << as_client.status().ToString();
  client::ClientOptions ro;
  ro.domain_id = 171;
  ro.profile_file = kSecureLoopback;
  ro.participant_profile = kMonitorRole;
  ro.name = "security_test_read_only_monitor";
  ro.read_only = true;
  // Subscribing returns once curbd's area writer is matched; under load the secure handshake
  // can take longer than the default 1 s, and a reader matched later than the planner's first
  // scenes gets only the latest mask of them (latched, depth 1).
  ro.subscribe_match_timeout = 15s;
  auto read_only = client::Client::Create(ro);
  ASSERT_TRUE(read_only.ok()) << read_only.status().ToString();
  std::atomic<int> ro_masks{0};
  ASSERT_TRUE((*read_only)->SubscribeDrivableArea([&ro_masks](const DrivableMask&) { ++ro_masks; }).ok());
  EXPECT_EQ((*read_only)->Check(Cases()[0].scene, Cases()[0].candidates, 200ms).status().code(),
            StatusCode::kFailedPrecondition);
  EXPECT_EQ((*read_only)->PublishScene(Cases()[0].scene).code(), StatusCode::kFailedPrecondition);

  // Once authenticated (its first health report), the planner's scenes reach the monitor as
  // masks and grids.
  const auto authenticated = std::chrono::steady_clock::now() + 15s;
  while (!m.last_health() && std::chrono::steady_clock::now() < authenticated) std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(m.last_health().has_value()) << "the monitor got no health report\n" << server_->Log();
  // The read-only client reads health too.
  auto ro_health = (*read_only)->GetHealth(15s);
  ASSERT_TRUE(ro_health.ok()) << ro_health.status().ToString();
  EXPECT_EQ(ro_health->backend, "rule_based");
  const int latched = m.Samples(Endpoint::kDrivableAreaGrid);
  EXPECT_GE(PlannerTraffic(6), 6);
  const auto until = std::chrono::steady_clock::now() + 5s;
  while ((m.Samples(Endpoint::kDrivableAreaGrid) < latched + 6 || m.Samples(Endpoint::kDrivableArea) < latched + 6 ||
          ro_masks.load() < 6) &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_GE(m.Samples(Endpoint::kDrivableAreaGrid), latched + 6);
  EXPECT_GE(m.Samples(Endpoint::kDrivableArea), latched + 6);
  EXPECT_EQ(m.last_grid_frame_id(), Cases()[5].scene.frame_id);
  EXPECT_GE(m.Samples(Endpoint::kHealth), 1);
  EXPECT_GE(m.Samples(Endpoint::kDiagnostics), 1);
  ASSERT_TRUE(m.last_health().has_value());
  EXPECT_EQ(m.last_health()->state, ServiceHealth::State::kActive);
  EXPECT_EQ(m.last_health()->backend, "rule_based");
  // The read-only client got the same masks.
  EXPECT_GE(ro_masks.load(), 6);
}

// Phase 1: eavesdroppers on every curb topic while the planner works (the plain one may read
// anything; the intruder's own CA grants itself everything). Phase 2 (the eavesdroppers gone,
// else they would match the outsiders' own writers): outsider clients try every call.
TEST_F(Security, PlainAndIntruderParticipantsGetNothing) {
  StartSecure(172);
  const std::string intruder_file =
      VariantProfile(kSecureLoopback, kPlannerRole, "curb_test_intruder_planner",
                     {{"file://build/pki/", "file://build/pki/intruder/"}}, false);
  {
    auto plain_probe = Probe::Create(172, testing::LoopbackProfile(), "curb_participant", kAllEndpoints);
    auto intruder_probe = Probe::Create(172, intruder_file, "curb_test_intruder_planner", kAllEndpoints);
    ASSERT_TRUE(plain_probe.ok()) << plain_probe.status().ToString();
    ASSERT_TRUE(intruder_probe.ok()) << intruder_probe.status().ToString();
    for (Endpoint e : kAllEndpoints) {
      EXPECT_TRUE((*plain_probe)->HasReader(e));
      EXPECT_TRUE((*intruder_probe)->HasReader(e)) << (*intruder_probe)->Refused(e).ToString();
    }
    std::this_thread::sleep_for(2s);  // time to discover curbd (and to fail to authenticate)
    EXPECT_GE(PlannerTraffic(6), 6);
    std::this_thread::sleep_for(1s);
    for (auto* probe : {plain_probe->get(), intruder_probe->get()}) {
      for (Endpoint e : kAllEndpoints) {
        EXPECT_EQ(probe->Samples(e), 0) << msgs::Info(e).topic;
        EXPECT_EQ(probe->EverMatched(e), 0) << msgs::Info(e).topic;
      }
    }
  }
  auto plain_client = MakeClient(172, testing::LoopbackProfile(), "curb_participant");
  auto intruder_client = MakeClient(172, intruder_file, "curb_test_intruder_planner");
  ASSERT_TRUE(plain_client.ok()) << plain_client.status().ToString();
  ASSERT_TRUE(intruder_client.ok()) << intruder_client.status().ToString();
  const auto before = HealthAfter(*planner_, NowS());
  ASSERT_TRUE(before.has_value());
  std::atomic<int> outsider_masks{0};
  for (auto* c : {plain_client->get(), intruder_client->get()}) {
    ASSERT_TRUE(c->SubscribeDrivableArea([&](const DrivableMask&) { ++outsider_masks; }).ok());
  }
  std::this_thread::sleep_for(1s);
  for (int i = 0; i < 5; ++i) {
    for (auto* c : {plain_client->get(), intruder_client->get()}) {
      const auto& sc = Cases()[static_cast<size_t>(i)];
      EXPECT_TRUE(c->PublishScene(sc.scene).ok());  // a write with no matched reader
      EXPECT_EQ(c->Check(sc.scene, sc.candidates, 300ms).status().code(), StatusCode::kUnavailable);
      EXPECT_EQ(c->GetDrivableArea(sc.scene, 300ms).status().code(), StatusCode::kUnavailable);
    }
  }
  for (auto* c : {plain_client->get(), intruder_client->get()}) {
    EXPECT_EQ(c->WaitForServer(1s).code(), StatusCode::kUnavailable);
    EXPECT_EQ(c->GetHealth(300ms).status().code(), StatusCode::kUnavailable);
    EXPECT_EQ(c->samples_rejected(), 0u);
    EXPECT_EQ(c->unmatched_replies(), 0u);
  }
  EXPECT_EQ(outsider_masks.load(), 0);
  // curbd computed nothing for them.
  const auto after = HealthAfter(*planner_, NowS() + 0.5);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->scenes_received, before->scenes_received);
  EXPECT_EQ(after->areas_published, before->areas_published);
  EXPECT_EQ(after->requests_ok, before->requests_ok);
  EXPECT_EQ(after->requests_failed, before->requests_failed);
  EXPECT_EQ(after->samples_rejected, 0u);
}

TEST_F(Security, ForgedPermissionsCannotMakeCurbdComputeAnything) {
  StartSecure(173);
  // The real monitor identity with a self-made grant of every topic (signed by an unrelated CA
  // that this participant trusts besides the real permissions CA): locally it may create every
  // endpoint and it accepts curbd, so only curbd's validation stands in its way.
  const std::string rogue_file = VariantProfile(
      kSecureLoopback, kMonitorRole, "curb_test_rogue_monitor",
      {{"file://build/pki/permissions_ca.pem", "file://build/pki/test-only/permissions_ca_bundle.pem"},
       {"file://build/pki/monitor/permissions.p7s", "file://build/pki/test-only/monitor_forged_permissions.p7s"}},
      false);
  {
    // As an eavesdropper on every topic while the planner works.
    auto probe = Probe::Create(173, rogue_file, "curb_test_rogue_monitor", kAllEndpoints);
    ASSERT_TRUE(probe.ok()) << probe.status().ToString();
    for (Endpoint e : kAllEndpoints) EXPECT_TRUE((*probe)->HasReader(e)) << (*probe)->Refused(e).ToString();
    std::this_thread::sleep_for(2s);
    EXPECT_GE(PlannerTraffic(4), 4);
    std::this_thread::sleep_for(1s);
    for (Endpoint e : kAllEndpoints) {
      EXPECT_EQ((*probe)->Samples(e), 0) << msgs::Info(e).topic;
      EXPECT_EQ((*probe)->EverMatched(e), 0) << msgs::Info(e).topic;
    }
  }
  // As a client: scenes and calls.
  auto rogue = MakeClient(173, rogue_file, "curb_test_rogue_monitor");
  ASSERT_TRUE(rogue.ok()) << "the rogue could not create its endpoints locally: " << rogue.status().ToString();
  const auto before = HealthAfter(*planner_, NowS());
  ASSERT_TRUE(before.has_value());
  std::atomic<int> rogue_masks{0};
  ASSERT_TRUE((*rogue)->SubscribeDrivableArea([&](const DrivableMask&) { ++rogue_masks; }).ok());
  std::this_thread::sleep_for(1s);
  for (int i = 0; i < 10; ++i) {
    const auto& c = Cases()[static_cast<size_t>(i)];
    EXPECT_TRUE((*rogue)->PublishScene(c.scene).ok());
    EXPECT_EQ((*rogue)->Check(c.scene, c.candidates, 200ms).status().code(), StatusCode::kUnavailable);
    EXPECT_EQ((*rogue)->GetDrivableArea(c.scene, 200ms).status().code(), StatusCode::kUnavailable);
  }
  EXPECT_EQ((*rogue)->WaitForServer(2s).code(), StatusCode::kUnavailable);
  EXPECT_EQ((*rogue)->GetHealth(300ms).status().code(), StatusCode::kUnavailable);
  const auto after = HealthAfter(*planner_, NowS() + 0.5);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->scenes_received, before->scenes_received);
  EXPECT_EQ(after->areas_published, before->areas_published);
  EXPECT_EQ(after->requests_ok, before->requests_ok);
  EXPECT_EQ(after->requests_failed, before->requests_failed);
  EXPECT_EQ(after->samples_rejected, before->samples_rejected);
  EXPECT_EQ(rogue_masks.load(), 0);
  // It was curbd that refused the forged permissions (Fast DDS's security log goes to curbd's
  // stderr with the secure profiles).
  EXPECT_NE(server_->Log().find("Error validating remote permissions"), std::string::npos) << server_->Log();

  // Control: the same counters do move for the planner's scene.
  ASSERT_TRUE(planner_->PublishScene(Cases()[0].scene).ok());
  const auto until = std::chrono::steady_clock::now() + 5s;
  std::optional<ServiceHealth> later;
  while (std::chrono::steady_clock::now() < until) {
    later = HealthAfter(*planner_, NowS());
    if (later && later->scenes_received > before->scenes_received) break;
  }
  ASSERT_TRUE(later.has_value());
  EXPECT_EQ(later->scenes_received, before->scenes_received + 1);
}

}  // namespace
}  // namespace curb::security_test
