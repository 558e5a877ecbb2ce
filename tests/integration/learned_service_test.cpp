// curbd with the learned backends: its verdicts and masks equal those of the in-process learned
// oracles on real scenes. The model is models/default when present, else a small model trained
// once with config/train_ci.yaml on two bundled windows (cached in the build directory).
#include <gtest/gtest.h>
#include <signal.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <future>
#include <optional>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curbd_process.hpp"
#include "expect_same_verdicts.hpp"

namespace curb {
namespace {

using namespace std::chrono_literals;
using testing::ExpectSameVerdicts;

// A model directory both curbd and this process can load, or "" (with a test failure).
std::string ModelDir() {
  const std::string default_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  if (std::filesystem::exists(default_dir + "/model.yaml") && model::LoadLearnedOracle(default_dir, "learned").ok()) {
    return default_dir;
  }
  const std::string cached = std::string(CURB_BINARY_DIR) + "/test_models/ci_model";
  if (std::filesystem::exists(cached + "/model.yaml") && model::LoadLearnedOracle(cached, "learned").ok()) {
    return cached;
  }
  std::filesystem::remove_all(cached);
  std::filesystem::create_directories(std::filesystem::path(cached).parent_path());
  const std::string cmd = "cd " + std::string(CURB_SOURCE_DIR) + " && " + std::string(CURB_BINARY_DIR) +
                          "/bin/curb train --config config/train_ci.yaml --data data/ngsim/us101_crwin_02.csv "
                          "data/ngsim/us101_crwin_03.csv --out " + cached + " > " + cached + ".log 2>&1";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << "curb train failed, see " << cached << ".log";
  return rc == 0 ? cached : "";
}

TEST(LearnedService, VerdictsAndMasksEqualTheInProcessLearnedOracles) {
  const std::string model_dir = ModelDir();
  ASSERT_FALSE(model_dir.empty());
  auto cases = testing::LoadSceneCases(100);
  ASSERT_TRUE(cases.ok()) << cases.status().ToString();

  struct Variant {
    const char* name;
    int domain;
    size_t scenes;  // learned_dense checks are slower per request
  };
  std::vector<Variant> variants = {Variant{"learned", 124, 100}, Variant{"learned_dense", 125, 4}};
  // g's distilled student, where the model has one (models/default does; curb distill).
  if (std::filesystem::exists(model_dir + "/distilled.pt")) variants.push_back(Variant{"learned_distilled", 147, 4});
  for (const Variant v : variants) {
    SCOPED_TRACE(v.name);
    auto server = testing::CurbdProcess::Start(v.domain, "config/curbd.yaml",
                                               {"--backend", v.name, "--model-dir", model_dir});
    ASSERT_TRUE(server.ok());
    client::ClientOptions o;
    o.domain_id = v.domain;
    o.profile_file = testing::LoopbackProfile();
    auto client = client::Client::Create(o);
    ASSERT_TRUE(client.ok());
    ASSERT_TRUE((*client)->WaitForServer(60s).ok()) << server->Log();
    auto local = model::LoadLearnedOracle(model_dir, v.name);
    ASSERT_TRUE(local.ok()) << local.status().ToString();
    auto md = model::ReadModelMetadata(model_dir);
    ASSERT_TRUE(md.ok()) << md.status().ToString();
    int valid = 0;
    int total = 0;
    for (size_t i = 0; i < v.scenes; ++i) {
      const auto& c = (*cases)[i];
      const std::string what = c.window + " vehicle " + std::to_string(c.vehicle_id) + " frame " +
                               std::to_string(c.frame);
      auto road = RoadModel::Create(c.scene.road);
      ASSERT_TRUE(road.ok());
      auto expected = (*local)->Check(c.scene, *road, c.candidates, CheckOptions{});
      ASSERT_TRUE(expected.ok()) << what << ": " << expected.status().ToString();
      auto reply = (*client)->Check(c.scene, c.candidates, 30s);
      ASSERT_TRUE(reply.ok()) << what << ": " << reply.status().ToString();
      ExpectSameVerdicts(reply->verdicts, *expected, what, 1e-4);
      for (const auto& verdict : reply->verdicts) valid += verdict.is_valid;
      total += static_cast<int>(reply->verdicts.size());
      if (i >= 4) continue;
      // The relaxed check travels as well: the model's fallback threshold, here and in curbd.
      CheckOptions relaxed;
      relaxed.relaxed = true;
      auto expected_relaxed = (*local)->Check(c.scene, *road, c.candidates, relaxed);
      ASSERT_TRUE(expected_relaxed.ok()) << what << ": " << expected_relaxed.status().ToString();
      auto reply_relaxed = (*client)->Check(c.scene, c.candidates, 30s, relaxed);
      ASSERT_TRUE(reply_relaxed.ok()) << what << ": " << reply_relaxed.status().ToString();
      ExpectSameVerdicts(reply_relaxed->verdicts, *expected_relaxed, what + " (relaxed)", 1e-4);
      // Over all slices, relaxed margins are the strict ones plus strict - fallback threshold,
      // and every trajectory valid strictly is valid relaxed.
      CheckOptions all_strict, all_relaxed;
      all_strict.stop_at_first_violation = all_relaxed.stop_at_first_violation = false;
      all_relaxed.relaxed = true;
      auto strict_all = (*local)->Check(c.scene, *road, c.candidates, all_strict);
      auto relaxed_all = (*local)->Check(c.scene, *road, c.candidates, all_relaxed);
      ASSERT_TRUE(strict_all.ok() && relaxed_all.ok()) << what;
      const auto variant = model::ParseLearnedVariant(v.name);
      ASSERT_TRUE(variant.has_value());
      const double shift =
          model::FreeLogitThreshold(*md, *variant) - model::FallbackFreeLogitThreshold(*md, *variant);
      for (size_t k = 0; k < strict_all->size(); ++k) {
        const TrajectoryVerdict& a = (*strict_all)[k];
        const TrajectoryVerdict& b = (*relaxed_all)[k];
        if (a.is_valid) {
          EXPECT_TRUE(b.is_valid) << what << " candidate " << k;
        }
        if (a.reason == ViolationReason::kLearnedConstraint || a.reason == ViolationReason::kNone) {
          EXPECT_NEAR(b.margin, a.margin + shift, 1e-9 * (1.0 + std::abs(a.margin))) << what << " candidate " << k;
          if (b.reason == ViolationReason::kLearnedConstraint || b.reason == ViolationReason::kNone) {
            EXPECT_EQ(b.is_valid, b.margin >= 0.0) << what << " candidate " << k;
          }
        }
      }
    }
    EXPECT_GT(total, 0);
    // The drivable area of one scene, through the service and in process.
    const auto& c = (*cases)[7];
    auto road = RoadModel::Create(c.scene.road);
    auto expected = (*local)->DrivableArea(c.scene, *road);
    ASSERT_TRUE(expected.ok()) << expected.status().ToString();
    auto mask = (*client)->GetDrivableArea(c.scene, 30s);
    ASSERT_TRUE(mask.ok()) << mask.status().ToString();
    ASSERT_EQ(mask->slices.size(), expected->slices.size());
    for (size_t k = 0; k < mask->slices.size(); ++k) {
      ASSERT_EQ(mask->slices[k].free_probability.size(), expected->slices[k].free_probability.size());
      int differing = 0;
      for (size_t j = 0; j < mask->slices[k].free_probability.size(); ++j) {
        differing += std::abs(mask->slices[k].free_probability[j] - expected->slices[k].free_probability[j]) > 1;
      }
      EXPECT_EQ(differing, 0) << "slice " << k;
    }
    EXPECT_NEAR(mask->ood_score, expected->ood_score, 1e-6 * (1.0 + expected->ood_score));
    EXPECT_EQ(mask->out_of_distribution, expected->out_of_distribution);
    auto health = (*client)->GetHealth(5s);
    ASSERT_TRUE(health.ok());
    EXPECT_EQ(health->backend, v.name);
    EXPECT_EQ(health->model, model_dir);
    client->reset();
    EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
  }
}

// A burst of checks at a busy curbd (one worker, g at tens of ms per check): the ones that would
// wait longer than shed_wait_factor recent compute times are answered RESOURCE_EXHAUSTED at once
// ("busy"), the admitted ones are computed and equal the in-process verdicts, nothing else
// happens, and curbd counts exactly the sheds the client saw.
TEST(LearnedService, ABusyCurbdShedsTheExcessAndAnswersTheAdmitted) {
  const std::string model_dir = ModelDir();
  ASSERT_FALSE(model_dir.empty());
  auto cases = testing::LoadSceneCases(8);
  ASSERT_TRUE(cases.ok()) << cases.status().ToString();
  const std::string cfg = testing::WriteTempFile(
      "curbd_shed.yaml", testing::CurbdConfigWith({{"worker_threads", "1"}, {"inline_max_compute_s", "0"},
                                                   {"shed_wait_factor", "1.0"}}));
  auto server = testing::CurbdProcess::Start(129, cfg, {"--backend", "learned", "--model-dir", model_dir});
  ASSERT_TRUE(server.ok());
  client::ClientOptions o;
  o.domain_id = 129;
  o.profile_file = testing::LoopbackProfile();
  auto client = client::Client::Create(o);
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE((*client)->WaitForServer(60s).ok()) << server->Log();
  auto local = model::LoadLearnedOracle(model_dir, "learned");
  ASSERT_TRUE(local.ok()) << local.status().ToString();
  const auto& c = (*cases)[3];
  auto road = RoadModel::Create(c.scene.road);
  ASSERT_TRUE(road.ok());
  auto expected = (*local)->Check(c.scene, *road, c.candidates, CheckOptions{});
  ASSERT_TRUE(expected.ok()) << expected.status().ToString();
  // Sequential calls first: curbd learns the check's compute time (nothing is shed before).
  for (int i = 0; i < 3; ++i) {
    auto r = (*client)->Check(c.scene, c.candidates, 30s);
    ASSERT_TRUE(r.ok()) << r.status().ToString() << server->Log();
  }
  constexpr int kBurst = 24;
  std::vector<std::future<Result<client::CheckReply>>> futures;
  for (int i = 0; i < kBurst; ++i) futures.push_back((*client)->CheckAsync(c.scene, c.candidates, 30s));
  int ok = 0;
  int shed = 0;
  for (auto& f : futures) {
    auto r = f.get();
    if (r.ok()) {
      ++ok;
      ExpectSameVerdicts(r->verdicts, *expected, "admitted call", 1e-4);
      continue;
    }
    ASSERT_EQ(r.status().code(), StatusCode::kResourceExhausted) << r.status().ToString();
    EXPECT_NE(r.status().message().find("busy"), std::string::npos) << r.status().ToString();
    ++shed;
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(shed, 0) << "one worker, " << kBurst << " checks at once: some must wait too long";
  EXPECT_EQ(ok + shed, kBurst);
  std::optional<ServiceHealth> health;
  for (int attempt = 0; attempt < 50; ++attempt) {
    auto h = (*client)->GetHealth(2s);
    if (h.ok() && h->requests_ok + h->requests_failed >= static_cast<std::uint64_t>(kBurst + 3)) {
      health = *h;
      break;
    }
    std::this_thread::sleep_for(100ms);
  }
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(health->requests_rejected, static_cast<std::uint64_t>(shed));
  EXPECT_EQ(health->requests_ok, static_cast<std::uint64_t>(ok + 3));
  client->reset();
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

}  // namespace
}  // namespace curb
