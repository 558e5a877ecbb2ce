// curbd end to end over real DDS traffic on loopback: every test starts its own curbd on its own
// domain (config/fastdds_loopback.xml) and talks to it through curb::client.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <thread>

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "curb/client/client.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/diagnostics.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/msgs/service.hpp"
#include "curb/msgs/wire.hpp"
#include "curb_msgs/msg/ScenePubSubTypes.h"
#include "curbd_process.hpp"
#include "expect_same_verdicts.hpp"
#include "raw_writer.hpp"

namespace curb {
namespace {

using namespace std::chrono_literals;
using testing::CurbdProcess;
using testing::SceneCase;
using testing::ExpectSameVerdicts;

std::unique_ptr<client::Client> Connect(int domain) {
  client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = testing::LoopbackProfile();
  auto c = client::Client::Create(o);
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  if (!c.ok()) return nullptr;
  return std::move(c).value();
}

RuleBasedOracle LocalOracle() {
  auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  EXPECT_TRUE(cfg.ok()) << cfg.status().ToString();
  auto o = RuleBasedOracle::Create(*cfg);
  EXPECT_TRUE(o.ok());
  return std::move(o).value();
}

const std::vector<SceneCase>& Cases() {
  static const std::vector<SceneCase> cases = [] {
    auto c = testing::LoadSceneCases(120);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    return c.ok() ? std::move(c).value() : std::vector<SceneCase>{};
  }();
  return cases;
}

class Service : public ::testing::Test {
 protected:
  void StartServer(int domain, const std::string& config = "",
                   const std::vector<std::string>& extra = {}) {
    domain_ = domain;
    std::vector<std::string> args = extra;
    args.insert(args.end(), {"--log-level", "debug"});
    auto p = CurbdProcess::Start(domain, config, args);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    server_.emplace(std::move(p).value());
    client_ = Connect(domain);
    ASSERT_NE(client_, nullptr);
    const Status st = client_->WaitForServer(10s);
    ASSERT_TRUE(st.ok()) << st.ToString() << "\ncurbd log:\n" << server_->Log();
  }
  void TearDown() override {
    client_.reset();
    if (server_) {
      const int rc = server_->Stop(SIGTERM);
      EXPECT_EQ(rc, 0) << "curbd log:\n" << server_->Log();
    }
  }
  // The health report once it counts `answered` requests (ok + failed; rt/curb/health is
  // periodic), or the last one received within 5 s.
  std::optional<ServiceHealth> HealthAfter(std::uint64_t answered) {
    const auto until = std::chrono::steady_clock::now() + 5s;
    std::optional<ServiceHealth> health;
    while (std::chrono::steady_clock::now() < until) {
      auto h = client_->GetHealth(2s);
      if (!h.ok()) {
        ADD_FAILURE() << h.status().ToString();
        return std::nullopt;
      }
      health = *h;
      if (health->requests_ok + health->requests_failed >= answered) break;
      std::this_thread::sleep_for(100ms);
    }
    return health;
  }
  int domain_ = 0;
  std::optional<CurbdProcess> server_;
  std::unique_ptr<client::Client> client_;
};

TEST_F(Service, VerdictsEqualTheInProcessOracleOnRealScenes) {
  ASSERT_GE(Cases().size(), 100u);
  StartServer(110);
  RuleBasedOracle local = LocalOracle();
  int invalid = 0;
  int valid = 0;
  for (const auto& c : Cases()) {
    const std::string what = c.window + " vehicle " + std::to_string(c.vehicle_id) + " frame " +
                             std::to_string(c.frame);
    auto road = RoadModel::Create(c.scene.road);
    ASSERT_TRUE(road.ok());
    auto expected = local.Check(c.scene, *road, c.candidates, CheckOptions{});
    ASSERT_TRUE(expected.ok()) << what << ": " << expected.status().ToString();
    auto reply = client_->Check(c.scene, c.candidates, 2s);
    ASSERT_TRUE(reply.ok()) << what << ": " << reply.status().ToString();
    ExpectSameVerdicts(reply->verdicts, *expected, what);
    for (const auto& v : reply->verdicts) (v.is_valid ? valid : invalid) += 1;
    // curbd's own timing is part of the round trip.
    EXPECT_GT(reply->compute_time_s, 0.0) << what;
    EXPECT_GE(reply->queue_time_s, 0.0) << what;
    EXPECT_LT(reply->compute_time_s + reply->queue_time_s, reply->round_trip_s) << what;
  }
  // Real traffic: the rule-based constraints reject some candidates and allow others.
  EXPECT_GT(valid, 0);
  EXPECT_GT(invalid, 0);
  // The rule-based checks are cheap (well under config/curbd.yaml's inline_max_compute_s): after
  // the first one (measured on a worker) they are answered on the receiving thread.
  const auto health = HealthAfter(Cases().size());
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(health->requests_ok, Cases().size());
  EXPECT_GE(health->requests_inline, Cases().size() / 2) << "curbd log:\n" << server_->Log();
  EXPECT_LT(health->requests_inline, health->requests_ok) << "the first request goes to a worker";
  EXPECT_NE(server_->Log().find("on the receiving thread"), std::string::npos);
}

TEST_F(Service, RemotePlannerChoosesWhatTheLocalPlannerChooses) {
  StartServer(111);
  auto pc = LoadPlannerConfig(std::string(CURB_SOURCE_DIR) + "/config/planner.yaml");
  ASSERT_TRUE(pc.ok());
  auto planner = FrenetPlanner::Create(*pc);
  ASSERT_TRUE(planner.ok());
  RuleBasedOracle local = LocalOracle();
  std::shared_ptr<client::Client> shared = std::move(client_);
  client::RemoteOracle remote(shared, 2s);
  for (size_t i = 0; i < Cases().size(); i += 6) {
    const auto& c = Cases()[i];
    auto road = RoadModel::Create(c.scene.road);
    ASSERT_TRUE(road.ok());
    auto a = planner->Plan(c.scene, *road, local);
    auto b = planner->Plan(c.scene, *road, remote);
    ASSERT_TRUE(a.ok() && b.ok()) << a.status().ToString() << " / " << b.status().ToString();
    EXPECT_EQ(a->has_solution, b->has_solution);
    EXPECT_EQ(a->chosen_index, b->chosen_index);
  }
}

// Collects the drivable areas a client's subscription receives.
struct MaskCollector {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<DrivableMask> received;
  std::function<void(const DrivableMask&)> Callback() {
    return [this](const DrivableMask& m) {
      std::lock_guard<std::mutex> lock(mu);
      received.push_back(m);
      cv.notify_all();
    };
  }
};

// Expects `got` to be the in-process rule-based drivable area of `scene`, slice by slice.
void ExpectRuleBasedMaskOf(RuleBasedOracle& local, const Scene& scene, const DrivableMask& got) {
  auto road = RoadModel::Create(scene.road);
  ASSERT_TRUE(road.ok());
  auto expected = local.DrivableArea(scene, *road);
  ASSERT_TRUE(expected.ok());
  EXPECT_EQ(got.spec.rows, expected->spec.rows);
  EXPECT_EQ(got.spec.cols, expected->spec.cols);
  ASSERT_EQ(got.slices.size(), expected->slices.size());
  for (size_t k = 0; k < got.slices.size(); ++k) {
    EXPECT_EQ(got.slices[k].free_probability, expected->slices[k].free_probability) << "slice " << k;
    EXPECT_DOUBLE_EQ(got.slices[k].origin.x_m, expected->slices[k].origin.x_m);
  }
}

TEST_F(Service, AMaskArrivesForEveryPublishedScene) {
  StartServer(112);
  RuleBasedOracle local = LocalOracle();
  MaskCollector masks;
  auto sub = client_->SubscribeDrivableArea(masks.Callback());
  ASSERT_TRUE(sub.ok());
  const int n = 25;
  for (int i = 0; i < n; ++i) {
    const auto& c = Cases()[static_cast<size_t>(i * 4)];
    ASSERT_TRUE(client_->PublishScene(c.scene).ok());
    std::unique_lock<std::mutex> lock(masks.mu);
    ASSERT_TRUE(masks.cv.wait_for(lock, 5s, [&] { return masks.received.size() == static_cast<size_t>(i + 1); }))
        << "no drivable area for published scene " << i << "\ncurbd log:\n"
        << server_->Log();
    EXPECT_NEAR(masks.received.back().stamp_s, c.scene.stamp_s, 1e-6);
    ExpectRuleBasedMaskOf(local, c.scene, masks.received.back());
  }
  auto health = client_->GetHealth(3s);
  ASSERT_TRUE(health.ok());
  EXPECT_EQ(health->backend, "rule_based");
  EXPECT_EQ(health->state, ServiceHealth::State::kActive);
}

TEST_F(Service, ABestEffortScenePublisherIsServed) {
  // A sensor-style publisher: plain Fast DDS, best effort, volatile, keep last 1. curbd's scene
  // reader asks best effort, so it matches (a reliable reader would not) and serves each scene.
  StartServer(134);
  RuleBasedOracle local = LocalOracle();
  MaskCollector masks;
  auto sub = client_->SubscribeDrivableArea(masks.Callback());
  ASSERT_TRUE(sub.ok());
  testing::RawWriters sensor(domain_, "best_effort_scene_publisher");
  ASSERT_TRUE(sensor.ok());
  const msgs::EndpointInfo& info = msgs::Info(msgs::Endpoint::kScene);
  auto* writer = sensor.Writer(info.topic, info.type_name, /*best_effort=*/true);
  ASSERT_NE(writer, nullptr);
  ASSERT_TRUE(testing::WaitMatched(writer, 1, 10s)) << "curbd's scene reader did not match a best-effort writer";
  for (int i = 0; i < 5; ++i) {
    const auto& c = Cases()[static_cast<size_t>(i * 3)];
    msgs::wire::Scene wire;
    msgs::ToWire(c.scene, &wire);
    testing::Bytes bytes = testing::SerializeSample<curb_msgs::msg::dds_::Scene_PubSubType>(wire);
    // Best effort: a scene lost on the way is replaced by the next publication, as a sensor's.
    // (Scenes of different vehicles share stamps: only masks published after this write count.)
    bool served = false;
    for (int attempt = 0; attempt < 3 && !served; ++attempt) {
      std::unique_lock<std::mutex> lock(masks.mu);
      const size_t before = masks.received.size();
      lock.unlock();
      ASSERT_TRUE(writer->write(&bytes));
      lock.lock();
      served = masks.cv.wait_for(lock, 2s, [&] { return masks.received.size() > before; });
    }
    ASSERT_TRUE(served) << "no drivable area for best-effort scene " << i << "\n" << server_->Log();
    std::lock_guard<std::mutex> lock(masks.mu);
    ExpectRuleBasedMaskOf(local, c.scene, masks.received.back());
  }
}

TEST_F(Service, PublishesRos2DiagnosticsBesideHealth) {
  // /diagnostics as ROS 2's diagnostic tools read it: one DiagnosticStatus named after the node,
  // level OK while serving in-distribution scenes, the health counters as key-values.
  StartServer(135);
  msgs::ParticipantOptions po;
  po.domain_id = domain_;
  po.profile_file = testing::LoopbackProfile();
  po.name = "diagnostics_monitor";
  auto monitor = msgs::Participant::Create(po);
  ASSERT_TRUE(monitor.ok()) << monitor.status().ToString();
  std::mutex mu;
  std::condition_variable cv;
  std::vector<msgs::wire::DiagnosticArray> received;
  msgs::ReaderListener listener([&](eprosima::fastdds::dds::DataReader* r) {
    msgs::wire::DiagnosticArray d;
    eprosima::fastdds::dds::SampleInfo info;
    while (msgs::TakeNextDecoded(r, &d, &info, [](const msgs::SampleRejection&) {})) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mu);
      received.push_back(d);
      cv.notify_all();
    }
  });
  auto reader = (*monitor)->CreateReader(msgs::Endpoint::kDiagnostics, &listener);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  for (int i = 0; i < 3; ++i) {
    const auto& c = Cases()[static_cast<size_t>(i)];
    ASSERT_TRUE(client_->Check(c.scene, c.candidates, 2s).ok());
  }
  // Health and diagnostics come from one snapshot every health_period_s (1 s).
  std::map<std::string, std::string> values;
  std::unique_lock<std::mutex> lock(mu);
  ASSERT_TRUE(cv.wait_for(lock, 5s, [&] {
    if (received.empty() || received.back().status().size() != 1) return false;
    values.clear();
    for (const auto& kv : received.back().status()[0].values()) values[kv.key()] = kv.value();
    return values.count("requests_ok") && std::stoull(values["requests_ok"]) >= 3;
  })) << "no diagnostics counting the 3 checks\n" << server_->Log();
  const auto& status = received.back().status()[0];
  EXPECT_EQ(status.name(), "curbd");
  EXPECT_EQ(status.level(), 0) << status.message();
  EXPECT_EQ(status.message(), "serving rule_based");
  char host[256] = {};
  ASSERT_EQ(gethostname(host, sizeof(host) - 1), 0);
  EXPECT_EQ(status.hardware_id(), host);
  EXPECT_EQ(values["backend"], "rule_based");
  EXPECT_EQ(values["state"], "active");
  EXPECT_EQ(values["requests_failed"], "0");
  lock.unlock();
  (*monitor)->Delete(*reader);
}

TEST_F(Service, GetDrivableAreaEqualsInProcess) {
  StartServer(113);
  RuleBasedOracle local = LocalOracle();
  for (size_t i = 0; i < 10; ++i) {
    const auto& c = Cases()[i * 7];
    auto mask = client_->GetDrivableArea(c.scene, 2s);
    ASSERT_TRUE(mask.ok()) << mask.status().ToString();
    auto road = RoadModel::Create(c.scene.road);
    auto expected = local.DrivableArea(c.scene, *road);
    ASSERT_TRUE(expected.ok());
    ASSERT_EQ(mask->slices.size(), expected->slices.size());
    for (size_t k = 0; k < mask->slices.size(); ++k) {
      EXPECT_EQ(mask->slices[k].free_probability, expected->slices[k].free_probability);
    }
  }
}

// The loopback profile carries user data over shared memory between Fast DDS participants:
// curbd listens on a shared-memory port (a /dev/shm/fastrtps_port* segment it maps), and a
// check still works. (An explicit UDP defaultUnicastLocatorList in the profile would leave
// curbd with no shared-memory port at all.)
TEST_F(Service, LoopbackProfileCarriesUserDataOverUdpLoopbackOnly) {
  StartServer(127);
  auto reply = client_->Check(Cases()[0].scene, Cases()[0].candidates, 2s);
  ASSERT_TRUE(reply.ok()) << reply.status().ToString();
  // No shared-memory port (docs/service.md: it does not survive a SIGKILLed peer).
  std::ifstream maps("/proc/" + std::to_string(server_->pid()) + "/maps");
  ASSERT_TRUE(maps.good());
  const std::string text((std::istreambuf_iterator<char>(maps)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("/dev/shm/fastrtps_port"), std::string::npos) << "curbd maps a shared-memory port:\n" << text;
}

TEST_F(Service, DeadlinesAndStatusCodes) {
  StartServer(114);
  const auto& c = Cases()[3];
  // A 1 us deadline has passed when curbd takes the request: the server says so.
  auto late = client_->Check(c.scene, c.candidates, 1us);
  ASSERT_FALSE(late.ok());
  EXPECT_EQ(late.status().code(), StatusCode::kDeadlineExceeded);
  EXPECT_NE(late.status().message().find("curbd: the deadline passed"), std::string::npos)
      << late.status().message();
  auto late_area = client_->GetDrivableArea(c.scene, 1us);
  EXPECT_EQ(late_area.status().code(), StatusCode::kDeadlineExceeded);

  // NaN in a scene field: INVALID_ARGUMENT naming it.
  Scene bad = c.scene;
  ASSERT_FALSE(bad.objects.empty());
  bad.objects[0].center_m.x() = std::numeric_limits<double>::quiet_NaN();
  auto r = client_->Check(bad, c.candidates, 2s);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("scene.objects[0].x_m"), std::string::npos) << r.status().message();

  // NaN in a candidate point.
  auto bad_candidates = c.candidates;
  bad_candidates[3].points[2].y_m = std::numeric_limits<double>::infinity();
  r = client_->Check(c.scene, bad_candidates, 2s);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("candidates[3].points[2].y_m"), std::string::npos) << r.status().message();

  // A road without a reference line.
  bad = c.scene;
  bad.road.reference_line_m.resize(1);
  r = client_->Check(bad, c.candidates, 2s);
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("scene.road.reference_line"), std::string::npos) << r.status().message();

  // Too many candidates (limit 1024 in config/curbd.yaml).
  std::vector<Trajectory> many;
  while (many.size() < 1100) many.insert(many.end(), c.candidates.begin(), c.candidates.end());
  r = client_->Check(c.scene, many, 5s);
  EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted) << "curbd log:\n" << server_->Log();
  EXPECT_NE(r.status().message().find("candidates"), std::string::npos) << r.status().message();

  // The server is still fine afterwards.
  auto ok = client_->Check(c.scene, c.candidates, 2s);
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->verdicts.size(), c.candidates.size());
  EXPECT_FALSE(ok->request_id.empty());
}

TEST_F(Service, AFullQueueAnswersResourceExhausted) {
  const std::string cfg = testing::WriteTempFile(
      "curbd_small_queue.yaml",
      testing::CurbdConfigWith({{"worker_threads", "1"}, {"queue_capacity", "1"}, {"inline_max_compute_s", "0"},
                                {"shed_wait_factor", "0"}}));
  StartServer(115, cfg);
  const auto& c = Cases()[5];
  std::vector<std::future<Result<client::CheckReply>>> futures;
  for (int i = 0; i < 40; ++i) futures.push_back(client_->CheckAsync(c.scene, c.candidates, 5s));
  int ok = 0;
  int exhausted = 0;
  for (auto& f : futures) {
    auto r = f.get();
    if (r.ok()) {
      ++ok;
    } else {
      EXPECT_EQ(r.status().code(), StatusCode::kResourceExhausted) << r.status().ToString();
      EXPECT_NE(r.status().message().find("queue is full"), std::string::npos);
      ++exhausted;
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(exhausted, 0);
  EXPECT_EQ(ok + exhausted, 40);
  const auto health = HealthAfter(40);
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(health->requests_inline, 0u) << "inline_max_compute_s 0: every request goes to the worker";
}

TEST_F(Service, ManyClientsEachGetTheirOwnReplies) {
  // Every call must be answered with verdicts: no admission by expected wait here.
  StartServer(116, testing::WriteTempFile("curbd_no_shed.yaml", testing::CurbdConfigWith({{"shed_wait_factor", "0"}})));
  RuleBasedOracle local = LocalOracle();
  const int kClients = 6;
  const int kRequests = 8;
  std::vector<std::unique_ptr<client::Client>> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.push_back(Connect(domain_));
    ASSERT_TRUE(clients.back()->WaitForServer(10s).ok());
  }
  // Expected verdicts computed up front (the local oracle is used from this thread only).
  std::vector<std::vector<TrajectoryVerdict>> expected(static_cast<size_t>(kClients * kRequests));
  for (int i = 0; i < kClients * kRequests; ++i) {
    const auto& c = Cases()[static_cast<size_t>(i) % Cases().size()];
    auto road = RoadModel::Create(c.scene.road);
    auto v = local.Check(c.scene, *road, c.candidates, CheckOptions{});
    ASSERT_TRUE(v.ok());
    expected[static_cast<size_t>(i)] = *v;
  }
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kClients; ++t) {
    threads.emplace_back([&, t] {
      for (int k = 0; k < kRequests; ++k) {
        const int i = t * kRequests + k;
        const auto& c = Cases()[static_cast<size_t>(i) % Cases().size()];
        auto r = clients[static_cast<size_t>(t)]->Check(c.scene, c.candidates, 5s);
        if (!r.ok() || r->verdicts.size() != expected[static_cast<size_t>(i)].size()) {
          ADD_FAILURE() << "client " << t << " request " << k << ": " << r.status().ToString();
          ++failures;
          continue;
        }
        for (size_t j = 0; j < r->verdicts.size(); ++j) {
          if (r->verdicts[j].is_valid != expected[static_cast<size_t>(i)][j].is_valid ||
              r->verdicts[j].first_violation_index != expected[static_cast<size_t>(i)][j].first_violation_index) {
            ++failures;
            break;
          }
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0) << server_->Log();
  // Each reply is addressed to its requester's reply reader (curb/msgs/service_mapping.hpp):
  // no client receives another's.
  for (int t = 0; t < kClients; ++t) {
    EXPECT_EQ(clients[static_cast<size_t>(t)]->unmatched_replies(), 0u) << "client " << t;
  }
  // Health counts the served requests (handshakes are not counted).
  const auto health = HealthAfter(static_cast<std::uint64_t>(kClients * kRequests));
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(health->requests_ok, static_cast<std::uint64_t>(kClients * kRequests));
  EXPECT_EQ(health->requests_failed, 0u);
  EXPECT_EQ(health->queue_capacity, 64u);
  EXPECT_EQ(health->state, ServiceHealth::State::kActive);
}

TEST(Curbd, SigintAlsoExitsZero) {
  auto p = CurbdProcess::Start(117);
  ASSERT_TRUE(p.ok());
  auto c = Connect(117);
  ASSERT_TRUE(c->WaitForServer(10s).ok()) << p->Log();
  c.reset();
  EXPECT_EQ(p->Stop(SIGINT), 0) << p->Log();
  EXPECT_NE(p->Log().find("received SIGINT"), std::string::npos);
}

TEST(Curbd, NotifiesSystemdWhenReady) {
  // A NOTIFY_SOCKET as systemd provides it: curbd sends READY=1 once it serves.
  const std::string path = testing::WriteTempFile("notify.sock", "");
  unlink(path.c_str());
  const int fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof(addr.sun_path), "%s", path.c_str());
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  timeval tv{20, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  setenv("NOTIFY_SOCKET", path.c_str(), 1);
  auto p = CurbdProcess::Start(126);
  unsetenv("NOTIFY_SOCKET");
  ASSERT_TRUE(p.ok());
  char buf[512] = {};
  const ssize_t n = recv(fd, buf, sizeof(buf) - 1, 0);
  ASSERT_GT(n, 0) << p->Log();
  const std::string msg(buf, static_cast<size_t>(n));
  EXPECT_NE(msg.find("READY=1"), std::string::npos) << msg;
  EXPECT_NE(p->Log().find("active on domain 126"), std::string::npos) << p->Log();
  EXPECT_EQ(p->Stop(SIGTERM), 0);
  const ssize_t m = recv(fd, buf, sizeof(buf) - 1, 0);
  ASSERT_GT(m, 0);
  EXPECT_NE(std::string(buf, static_cast<size_t>(m)).find("STOPPING=1"), std::string::npos);
  close(fd);
  unlink(path.c_str());
}

TEST(Curbd, FollowsRosDomainIdUnlessADomainIsGiven) {
  // As a ROS 2 node: ROS_DOMAIN_ID when no --domain is given (config/curbd.yaml says 0).
  setenv("ROS_DOMAIN_ID", "132", 1);
  auto from_env = CurbdProcess::Start(-1);
  auto from_flag = CurbdProcess::Start(133);
  setenv("ROS_DOMAIN_ID", "13x", 1);
  auto bad = CurbdProcess::Start(-1);
  unsetenv("ROS_DOMAIN_ID");
  ASSERT_TRUE(from_env.ok() && from_flag.ok() && bad.ok());
  auto c = Connect(132);
  ASSERT_TRUE(c->WaitForServer(10s).ok()) << from_env->Log();
  const auto& sc = Cases()[0];
  EXPECT_TRUE(c->Check(sc.scene, sc.candidates, 2s).ok());
  EXPECT_NE(from_env->Log().find("active on domain 132"), std::string::npos) << from_env->Log();
  auto d = Connect(133);
  ASSERT_TRUE(d->WaitForServer(10s).ok()) << from_flag->Log();
  EXPECT_NE(from_flag->Log().find("active on domain 133"), std::string::npos) << from_flag->Log();
  EXPECT_EQ(bad->Wait(30s), 1) << bad->Log();
  EXPECT_NE(bad->Log().find("ROS_DOMAIN_ID: '13x' is not an integer in 0..232"), std::string::npos) << bad->Log();
  c.reset();
  d.reset();
  EXPECT_EQ(from_env->Stop(SIGTERM), 0);
  EXPECT_EQ(from_flag->Stop(SIGTERM), 0);
}

TEST(Curbd, WithoutServerTheClientSaysUnavailable) {
  auto c = Connect(118);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->WaitForServer(200ms).code(), StatusCode::kUnavailable);
  const auto& sc = Cases()[0];
  EXPECT_EQ(c->Check(sc.scene, sc.candidates, 100ms).status().code(), StatusCode::kUnavailable);
}

TEST(Curbd, BadConfigExitsNonZeroNamingTheKey) {
  struct Case {
    std::string config;
    std::vector<std::string> extra;
    int exit_code;
    std::string named;  // what stderr must name
  };
  const std::vector<Case> cases = {
      {testing::WriteTempFile("unknown_key.yaml", testing::CurbdConfigWith({{"wrker_threads", "2"}})), {}, 1,
       "wrker_threads"},
      {testing::WriteTempFile("range.yaml", testing::CurbdConfigWith({{"worker_threads", "0"}})), {}, 1,
       "worker_threads"},
      {testing::WriteTempFile("type.yaml", testing::CurbdConfigWith({{"default_deadline_s", "soon"}})), {}, 1,
       "default_deadline_s"},
      {testing::WriteTempFile("backend.yaml", testing::CurbdConfigWith({{"backend", "magic"}})), {}, 1, "backend"},
      {testing::WriteTempFile("inline.yaml", testing::CurbdConfigWith({{"inline_max_compute_s", "-0.001"}})), {}, 1,
       "inline_max_compute_s"},
      {"config/does_not_exist.yaml", {}, 1, "does_not_exist.yaml"},
      {"config/curbd.yaml", {"--domain", "999"}, 2, "--domain"},
      {"config/curbd.yaml", {"--bogus", "1"}, 2, "--bogus"},
  };
  // Started together: each curbd takes a moment to load its libraries.
  std::vector<CurbdProcess> procs;
  for (const auto& c : cases) {
    auto p = CurbdProcess::Start(119, c.config, c.extra);
    ASSERT_TRUE(p.ok());
    procs.push_back(std::move(p).value());
  }
  for (size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(procs[i].Wait(30s), cases[i].exit_code) << cases[i].named << ": " << procs[i].Log();
    EXPECT_NE(procs[i].Log().find(cases[i].named), std::string::npos) << procs[i].Log();
    EXPECT_EQ(procs[i].Log().find("serving on domain"), std::string::npos) << procs[i].Log();
  }
}

TEST(Curbd, MissingModelExitsBeforeCreatingDdsEntities) {
  // A missing model directory, and a corrupt one (a file where the directory should be).
  const std::string corrupt = testing::WriteTempFile("corrupt_model", "");
  auto p = CurbdProcess::Start(120, "config/curbd.yaml", {"--backend", "learned", "--model-dir", "/nonexistent/model"});
  auto q = CurbdProcess::Start(120, "config/curbd.yaml", {"--backend", "learned_dense", "--model-dir", corrupt});
  ASSERT_TRUE(p.ok() && q.ok());
  EXPECT_EQ(p->Wait(30s), 1);
  const std::string log = p->Log();
  EXPECT_NE(log.find("cannot load backend learned"), std::string::npos) << log;
  EXPECT_NE(log.find("/nonexistent/model"), std::string::npos) << log;
  EXPECT_EQ(log.find("serving on domain"), std::string::npos) << log;
  EXPECT_EQ(q->Wait(30s), 1);
  EXPECT_NE(q->Log().find("cannot load backend learned_dense"), std::string::npos) << q->Log();
  EXPECT_EQ(q->Log().find("serving on domain"), std::string::npos) << q->Log();
}

}  // namespace
}  // namespace curb
