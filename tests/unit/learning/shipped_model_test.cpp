// The shipped model (models/default) on held-out scenes (window 05 was not used in training):
// it loads through the public loader, lets most human trajectories pass and rejects the same
// trajectories shifted onto the vehicle nearest to the ego.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/road/frenet_scene.hpp"

namespace curb {
namespace {

TEST(ShippedModelTest, HumanMostlyFreeAndCollisionsConstrainedOnHeldOutScenes) {
  const std::string dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  ASSERT_TRUE(std::filesystem::exists(dir + "/model.yaml")) << "models/default is part of the repository";
  auto rec = LoadRecording(std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_05.csv");
  ASSERT_TRUE(rec.ok()) << rec.status().ToString();
  DemonstrationConfig dc;
  dc.frame_stride = 10;
  const std::vector<Demonstration> demos = BuildDemonstrations(*rec, dc);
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

}  // namespace
}  // namespace curb
