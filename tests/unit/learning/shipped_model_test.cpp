// The shipped model (models/default) on held-out scenes (window 05 was not used in training):
// it loads through the public loader, lets most human trajectories pass and rejects the same
// trajectories shifted onto the vehicle nearest to the ego; a check repeated on the same inputs
// (the planner's relaxed fallback reuses the last forward pass) gives what a computed one gives,
// and g run once per distinct pose gives what g run on every pose gives.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/road/frenet_scene.hpp"

namespace curb {
namespace {

const std::string kModelDir = std::string(CURB_SOURCE_DIR) + "/models/default";

// Window 05 (held out from the shipped model's training) and its demonstrations every `stride` frames.
struct HeldOutWindow {
  Recording recording;
  std::vector<Demonstration> demos;
};
Result<HeldOutWindow> LoadHeldOutWindow(int stride) {
  CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_05.csv"));
  DemonstrationConfig dc;
  dc.frame_stride = stride;
  HeldOutWindow w{std::move(rec), {}};
  w.demos = BuildDemonstrations(w.recording, dc);
  return w;
}

TEST(ShippedModelTest, HumanMostlyFreeAndCollisionsConstrainedOnHeldOutScenes) {
  const std::string& dir = kModelDir;
  ASSERT_TRUE(std::filesystem::exists(dir + "/model.yaml")) << "models/default is part of the repository";
  auto window = LoadHeldOutWindow(10);
  ASSERT_TRUE(window.ok()) << window.status().ToString();
  const Recording* rec = &window->recording;
  const std::vector<Demonstration>& demos = window->demos;
  ASSERT_GE(demos.size(), 20u);
  for (const char* variant : {"learned", "learned_dense", "learned_distilled"}) {
    auto oracle = model::LoadLearnedOracle(dir, variant);
    ASSERT_TRUE(oracle.ok()) << oracle.status().ToString();
    int human_free = 0, shifted_constrained = 0, n = 0;
    for (std::size_t i = 0; i < demos.size() && n < 20; ++i) {
      const Demonstration& demo = demos[i];
      // The other nearest to the ego at t = 0; the human trajectory translated by the offset
      // between the two puts the ego's footprint onto that vehicle at t = 0.
      const AgentState* nearest = nullptr;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& o : demo.scene.objects) {
        const double dist = (o.center_m - demo.scene.ego.center_m).norm();
        if (dist < best) {
          best = dist;
          nearest = &o;
        }
      }
      if (!nearest || best > 15.0) continue;
      Trajectory shifted = demo.expert;
      const Vec2 offset = nearest->center_m - demo.scene.ego.center_m;
      for (auto& p : shifted.points) {
        p.x_m += offset.x();
        p.y_m += offset.y();
      }
      auto v = (*oracle)->Check(demo.scene, rec->road, {demo.expert, shifted}, CheckOptions{});
      ASSERT_TRUE(v.ok()) << v.status().ToString();
      human_free += (*v)[0].is_valid;
      shifted_constrained += !(*v)[1].is_valid;
      ++n;
    }
    ASSERT_GE(n, 10) << variant;
    EXPECT_GE(human_free, n / 2) << variant << ": human trajectories allowed " << human_free << "/" << n;
    EXPECT_GE(shifted_constrained, n * 9 / 10) << variant << ": collisions rejected " << shifted_constrained << "/" << n;
  }
}


// The dense backends keep their last forward pass and reuse it for bit-identical inputs. Here
// oracle `a` sees the planner's sequence (strict, then relaxed on the same candidates, a mask in
// between, strict again), and oracle `b` computes every answer (a check of another scene first,
// so nothing is kept): every verdict, reason, violation index and margin is the same.
// The planner's 91 candidates of `demo` as the futures a check is asked about (empty, and a
// failure, when the planner fails).
std::vector<Trajectory> CandidateFutures(const FrenetPlanner& planner, const Demonstration& demo, const RoadModel& road) {
  std::vector<Trajectory> out;
  auto c = planner.Candidates(demo.scene, road);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  if (c.ok()) {
    for (const auto& cand : *c) out.push_back(PlannedFuture(cand.trajectory));
  }
  return out;
}

TEST(ShippedModelTest, ARepeatedCheckOfTheSameInputsEqualsAComputedOne) {
  const std::string& dir = kModelDir;
  auto window = LoadHeldOutWindow(25);
  ASSERT_TRUE(window.ok()) << window.status().ToString();
  const Recording* rec = &window->recording;
  const std::vector<Demonstration>& demos = window->demos;
  ASSERT_GE(demos.size(), 8u);
  auto planner = FrenetPlanner::Create(PlannerConfig{});
  ASSERT_TRUE(planner.ok()) << planner.status().ToString();
  CheckOptions strict, relaxed;
  relaxed.relaxed = true;
  for (const char* variant : {"learned_dense", "learned_distilled"}) {
    auto a = model::LoadLearnedOracle(dir, variant);
    auto b = model::LoadLearnedOracle(dir, variant);
    ASSERT_TRUE(a.ok() && b.ok()) << variant;
    int compared = 0, allowed_strict = 0, allowed_relaxed = 0;
    for (std::size_t i = 0; i < 8; ++i) {
      const Demonstration& demo = demos[i];
      const Demonstration& other = demos[(i + 1) % 8];
      const std::vector<Trajectory> trajectories = CandidateFutures(*planner, demo, rec->road);
      const std::vector<Trajectory> other_trajectories = CandidateFutures(*planner, other, rec->road);
      ASSERT_EQ(trajectories.size(), 91u);
      const auto computed = [&](const CheckOptions& options) {
        EXPECT_TRUE((*b)->Check(other.scene, rec->road, other_trajectories, options).ok());
        return (*b)->Check(demo.scene, rec->road, trajectories, options);
      };
      const auto expect_same = [&](const Result<std::vector<TrajectoryVerdict>>& got,
                                   const Result<std::vector<TrajectoryVerdict>>& want, const char* step) {
        ASSERT_TRUE(got.ok() && want.ok()) << variant << " " << step;
        ASSERT_EQ(got->size(), want->size());
        for (std::size_t t = 0; t < got->size(); ++t) {
          const TrajectoryVerdict& g = (*got)[t];
          const TrajectoryVerdict& w = (*want)[t];
          EXPECT_EQ(g.is_valid, w.is_valid) << variant << " " << step << " demo " << i << " candidate " << t;
          EXPECT_EQ(g.reason, w.reason) << variant << " " << step << " demo " << i << " candidate " << t;
          EXPECT_EQ(g.first_violation_index, w.first_violation_index) << variant << " " << step << " candidate " << t;
          EXPECT_EQ(g.margin, w.margin) << variant << " " << step << " demo " << i << " candidate " << t;
          ++compared;
        }
      };
      const auto s1 = (*a)->Check(demo.scene, rec->road, trajectories, strict);
      const auto r1 = (*a)->Check(demo.scene, rec->road, trajectories, relaxed);
      ASSERT_TRUE((*a)->DrivableArea(demo.scene, rec->road).ok());
      const auto s2 = (*a)->Check(demo.scene, rec->road, trajectories, strict);
      const auto r2 = (*a)->Check(demo.scene, rec->road, trajectories, relaxed);
      const auto want_strict = computed(strict);
      const auto want_relaxed = computed(relaxed);
      expect_same(s1, want_strict, "strict");
      expect_same(r1, want_relaxed, "relaxed after strict");
      expect_same(s2, want_strict, "strict after a mask");
      expect_same(r2, want_relaxed, "relaxed again");
      for (std::size_t t = 0; t < want_strict->size(); ++t) {
        allowed_strict += (*want_strict)[t].is_valid;
        allowed_relaxed += (*want_relaxed)[t].is_valid;
      }
    }
    EXPECT_EQ(compared, 4 * 8 * 91) << variant;
    // The relaxed threshold is lower: it allows at least as much, and the scenes are not trivial.
    EXPECT_GE(allowed_relaxed, allowed_strict) << variant;
    EXPECT_GT(allowed_strict, 0) << variant;
    EXPECT_LT(allowed_strict, 8 * 91) << variant;
  }
}

// The planner checking in order of cost, 8 candidates per check, chooses what one check of all
// 91 chooses with each learned backend (the dense ones reuse their forward pass across the
// batches of a scene; g checks fewer pairs).
TEST(ShippedModelTest, PlansInCostOrderBatchesChooseAsOneCheck) {
  const std::string& dir = kModelDir;
  auto window = LoadHeldOutWindow(40);
  ASSERT_TRUE(window.ok()) << window.status().ToString();
  const Recording* rec = &window->recording;
  const std::vector<Demonstration>& demos = window->demos;
  ASSERT_GE(demos.size(), 10u);
  auto pc = LoadPlannerConfig(std::string(CURB_SOURCE_DIR) + "/config/planner.yaml");
  ASSERT_TRUE(pc.ok()) << pc.status().ToString();
  auto all = FrenetPlanner::Create(*pc);
  PlannerConfig batched_config = *pc;
  batched_config.check_batch_candidates = 8;
  auto batched = FrenetPlanner::Create(batched_config);
  ASSERT_TRUE(all.ok() && batched.ok());
  for (const char* variant : {"learned", "learned_dense", "learned_distilled"}) {
    auto oracle = model::LoadLearnedOracle(dir, variant);
    ASSERT_TRUE(oracle.ok()) << oracle.status().ToString();
    int solved = 0, partly_checked = 0;
    const std::size_t n = std::string(variant) == "learned" ? 6 : 10;
    for (std::size_t i = 0; i < n; ++i) {
      auto want = all->Plan(demos[i].scene, rec->road, **oracle);
      auto got = batched->Plan(demos[i].scene, rec->road, **oracle);
      ASSERT_TRUE(want.ok() && got.ok()) << variant;
      EXPECT_EQ(got->chosen_index, want->chosen_index) << variant << " demo " << i;
      EXPECT_EQ(got->relaxed_check, want->relaxed_check) << variant << " demo " << i;
      solved += got->has_solution;
      int checked = 0;
      for (std::size_t t = 0; t < got->checked.size(); ++t) {
        checked += got->checked[t];
        if (got->checked[t]) {
          EXPECT_EQ(got->verdicts[t].is_valid, want->verdicts[t].is_valid) << variant << " " << t;
        }
      }
      partly_checked += checked < static_cast<int>(got->candidates.size());
    }
    EXPECT_GT(solved, 0) << variant;
    EXPECT_GT(partly_checked, 0) << variant << ": some scene stops before the last batch";
  }
}

// g once per distinct (pose, slice): every candidate starts at the ego's pose, so slice 0 holds
// one pose for all 91. Sharing its logit gives the verdicts, reasons and violation indices that
// running every pose gives, checking every pose, stopping at the first violation and relaxed.
// Margins agree within 1e-4 logits, not bit for bit: libtorch's convolutions give a sample
// results that differ in the seventh digit with the size of its batch (measured: up to 3e-7).
TEST(ShippedModelTest, GOnDistinctPosesEqualsGOnEveryPose) {
  auto window = LoadHeldOutWindow(40);
  ASSERT_TRUE(window.ok()) << window.status().ToString();
  const Recording* rec = &window->recording;
  ASSERT_GE(window->demos.size(), 4u);
  auto planner = FrenetPlanner::Create(PlannerConfig{});
  ASSERT_TRUE(planner.ok()) << planner.status().ToString();
  model::LearnedOracleOptions every_pose;
  every_pose.deduplicate_poses = false;
  auto distinct = model::LoadLearnedOracle(kModelDir, "learned", grid::GridConfig{});
  auto every = model::LoadLearnedOracle(kModelDir, "learned", grid::GridConfig{}, every_pose);
  ASSERT_TRUE(distinct.ok() && every.ok());
  CheckOptions every_pose_checked, first_violation, relaxed;
  every_pose_checked.stop_at_first_violation = false;
  first_violation.stop_at_first_violation = true;
  relaxed.relaxed = true;
  int compared = 0, allowed = 0, rejected = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const Demonstration& demo = window->demos[i * (window->demos.size() / 4)];
    const std::vector<Trajectory> trajectories = CandidateFutures(*planner, demo, rec->road);
    ASSERT_EQ(trajectories.size(), 91u);
    for (const CheckOptions* options : {&every_pose_checked, &first_violation, &relaxed}) {
      auto got = (*distinct)->Check(demo.scene, rec->road, trajectories, *options);
      auto want = (*every)->Check(demo.scene, rec->road, trajectories, *options);
      ASSERT_TRUE(got.ok() && want.ok());
      ASSERT_EQ(got->size(), want->size());
      for (std::size_t t = 0; t < got->size(); ++t) {
        const TrajectoryVerdict& g = (*got)[t];
        const TrajectoryVerdict& w = (*want)[t];
        EXPECT_EQ(g.is_valid, w.is_valid) << "demo " << i << " candidate " << t;
        EXPECT_EQ(g.reason, w.reason) << "demo " << i << " candidate " << t;
        EXPECT_EQ(g.first_violation_index, w.first_violation_index) << "demo " << i << " candidate " << t;
        EXPECT_NEAR(g.margin, w.margin, 1e-4) << "demo " << i << " candidate " << t;
        allowed += w.is_valid;
        rejected += !w.is_valid;
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 4 * 3 * 91);
  EXPECT_GT(allowed, 0);
  EXPECT_GT(rejected, 0);
}

}  // namespace
}  // namespace curb
