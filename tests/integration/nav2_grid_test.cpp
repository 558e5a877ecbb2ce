// curbd's grids as Nav2 reads them. A plain Fast DDS reader of rt/curb/drivable_area/grid (and
// of a later slice's .../grid/t<k>) takes curbd's nav_msgs/OccupancyGrid for real NGSIM scenes
// and looks cells up the way Nav2's static layer does: info.origin.position, resolution and
// row-major data from the origin, nothing else. Cells under the other vehicles and beyond the
// road edge must be occupied, the ego's lane just ahead free.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <map>
#include <mutex>

#include "curb/client/client.hpp"
#include "curb/msgs/wire.hpp"
#include "curb/road/road_model.hpp"
#include "curbd_process.hpp"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"

namespace curb {
namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using Grid = nav_msgs::msg::dds_::OccupancyGrid_;

constexpr int kDomain = 138;

// Keeps the grids of one topic by their stamp (sec, nanosec).
class GridListener : public fdds::DataReaderListener {
 public:
  void on_data_available(fdds::DataReader* reader) override {
    Grid g;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&g, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mu_);
      grids_[{g.header().stamp().sec(), g.header().stamp().nanosec()}] = g;
      cv_.notify_all();
    }
  }
  // Forgets the grids received so far (scenes of different egos share stamps).
  void Clear() {
    std::lock_guard<std::mutex> lock(mu_);
    grids_.clear();
  }
  std::optional<Grid> WaitFor(std::int32_t sec, std::uint32_t nanosec, std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(mu_);
    if (!cv_.wait_for(lock, timeout, [&] { return grids_.count({sec, nanosec}) > 0; })) return std::nullopt;
    return grids_[{sec, nanosec}];
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<std::pair<std::int32_t, std::uint32_t>, Grid> grids_;
};

// Nav2's static layer: the cell of (x, y), -2 when the point is off the map.
int Nav2Value(const Grid& g, const Vec2& p) {
  const double r = g.info().resolution();
  const long i = static_cast<long>(std::floor((p.x() - g.info().origin().position().x()) / r));
  const long j = static_cast<long>(std::floor((p.y() - g.info().origin().position().y()) / r));
  if (i < 0 || j < 0 || i >= static_cast<long>(g.info().width()) || j >= static_cast<long>(g.info().height())) return -2;
  return g.data()[static_cast<size_t>(j * static_cast<long>(g.info().width()) + i)];
}

TEST(Nav2Grid, OtherVehiclesAndOffRoadAreOccupiedAndTheLaneAheadIsFree) {
  auto cases = testing::LoadSceneCases(30);
  ASSERT_TRUE(cases.ok()) << cases.status().ToString();
  auto server = testing::CurbdProcess::Start(kDomain);
  ASSERT_TRUE(server.ok());

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  factory->load_XML_profiles_file(testing::LoopbackProfile());
  fdds::DomainParticipantQos pqos;
  factory->get_participant_qos_from_profile(msgs::kParticipantProfile, pqos);
  pqos.name("nav2_like_costmap");
  fdds::DomainParticipant* p = factory->create_participant(kDomain, pqos);
  ASSERT_NE(p, nullptr);
  fdds::TypeSupport type(new nav_msgs::msg::dds_::OccupancyGrid_PubSubType());
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  const msgs::EndpointInfo& info = msgs::Info(msgs::Endpoint::kDrivableAreaGrid);
  ASSERT_EQ(p->register_type(type, info.type_name), ReturnCode_t::RETCODE_OK);
  fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataReaderQos rq = sub->get_default_datareader_qos();
  rq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;  // Nav2's map subscription: reliable,
  rq.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;  // transient local
  rq.history().depth = 1;
  rq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  GridListener slice0, slice4;
  fdds::Topic* t0 = p->create_topic(info.topic, info.type_name, fdds::TOPIC_QOS_DEFAULT);
  fdds::Topic* t4 = p->create_topic(msgs::SliceGridTopic(4), info.type_name, fdds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(sub->create_datareader(t0, rq, &slice0), nullptr);
  ASSERT_NE(sub->create_datareader(t4, rq, &slice4), nullptr);

  client::ClientOptions o;
  o.domain_id = kDomain;
  o.profile_file = testing::LoopbackProfile();
  o.name = "nav2_grid_test_planner";
  auto client = client::Client::Create(o);
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE((*client)->WaitForServer(10s).ok()) << server->Log();

  int vehicles_checked = 0, off_road_checked = 0, lane_ahead_checked = 0;
  for (size_t n = 0; n < cases->size(); n += 3) {
    const Scene& scene = (*cases)[n].scene;
    slice0.Clear();
    slice4.Clear();
    ASSERT_TRUE((*client)->PublishScene(scene).ok());
    const auto stamp = static_cast<std::int64_t>(std::llround(scene.stamp_s * 1e9));
    const auto sec = static_cast<std::int32_t>(stamp / 1000000000);
    const auto nsec = static_cast<std::uint32_t>(stamp % 1000000000);
    auto grid = slice0.WaitFor(sec, nsec, 5s);
    ASSERT_TRUE(grid.has_value()) << "no grid for scene " << n << "\n" << server->Log();
    EXPECT_EQ(grid->header().frame_id(), scene.frame_id);
    EXPECT_DOUBLE_EQ(grid->info().origin().orientation().w(), 1.0);
    EXPECT_DOUBLE_EQ(grid->info().origin().orientation().z(), 0.0);
    const double r = grid->info().resolution();
    EXPECT_NEAR(std::remainder(grid->info().origin().position().x(), r), 0.0, 1e-6);
    EXPECT_NEAR(std::remainder(grid->info().origin().position().y(), r), 0.0, 1e-6);
    // Slice 4 (t = 2 s) on its own topic, stamped 2 s later.
    const auto later = stamp + 2000000000LL;
    EXPECT_TRUE(slice4.WaitFor(static_cast<std::int32_t>(later / 1000000000),
                               static_cast<std::uint32_t>(later % 1000000000), 5s)
                    .has_value())
        << "no slice-4 grid for scene " << n;

    for (const AgentState& other : scene.objects) {
      const int v = Nav2Value(*grid, other.center_m);
      if (v < 0) continue;  // outside the mask's footprint
      EXPECT_EQ(v, 100) << "scene " << n << ": the cell under vehicle " << other.id << " is not occupied";
      ++vehicles_checked;
    }
    auto road = RoadModel::Create(scene.road);
    ASSERT_TRUE(road.ok());
    const FrenetPoint ego = road->reference().ToFrenet(scene.ego.center_m);
    // 1.5 m beyond the left and the right road edge, beside the ego.
    for (const double d : {road->LeftEdgeD(ego.s_m) + 1.5, road->RightEdgeD(ego.s_m) - 1.5}) {
      if (!std::isfinite(d)) continue;
      const int v = Nav2Value(*grid, road->reference().ToCartesian({ego.s_m, d}));
      if (v < 0) continue;
      EXPECT_EQ(v, 100) << "scene " << n << ": off-road cell at d = " << d << " m is not occupied";
      ++off_road_checked;
    }
    // The ego's lane 3 m ahead of its front, when no vehicle is within 8 m of that point.
    const Vec2 ahead = road->reference().ToCartesian({ego.s_m + 0.5 * scene.ego.length_m + 3.0, ego.d_m});
    bool clear = true;
    for (const AgentState& other : scene.objects) clear = clear && (other.center_m - ahead).norm() > 8.0;
    if (clear) {
      const int v = Nav2Value(*grid, ahead);
      EXPECT_EQ(v, 0) << "scene " << n << ": the ego's lane ahead is not free";
      ++lane_ahead_checked;
    }
  }
  EXPECT_GT(vehicles_checked, 5);
  EXPECT_GT(off_road_checked, 5);
  EXPECT_GT(lane_ahead_checked, 3);
  client->reset();
  p->delete_contained_entities();
  factory->delete_participant(p);
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

}  // namespace
}  // namespace curb
