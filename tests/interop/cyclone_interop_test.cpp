// curbd (Fast DDS) and Cyclone DDS programs (C, types built with idlc from the same IDL) on
// loopback, both directions:
// - a Cyclone reader receives the latched nav_msgs/OccupancyGrid and curb_msgs/DrivableArea, and
//   they carry what curbd computed (compared with the in-process oracle's mask);
// - a Cyclone requester in rmw_cyclonedds's service mapping (request header in the payload)
//   calls both services while a curb client calls check_trajectories in the sample-identity
//   mapping, and publishes a scene: every reply reaches its requester in its requester's mapping
//   with the oracle's verdicts, and curbd's mask of the Cyclone scene is the oracle's.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <future>
#include <mutex>
#include <sstream>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/occupancy_grid.hpp"
#include "curb/msgs/participant.hpp"
#include "curb_msgs/srv/CheckTrajectories.h"
#include "curb_msgs/srv/GetDrivableArea.h"
#include <fastdds/dds/publisher/DataWriter.hpp>
#include "curb/planner/rule_based_oracle.hpp"
#include "curbd_process.hpp"

extern char** environ;

namespace curb {
namespace {

using namespace std::chrono_literals;

// Runs a Cyclone program of build/tests to completion with `args`; returns its exit code and
// stdout.
std::pair<int, std::string> RunCycloneProgram(const std::string& name, std::vector<std::string> args) {
  const std::string out_path = testing::WriteTempFile(name + ".out", "");
  const std::string exe = std::string(CURB_BINARY_DIR) + "/tests/" + name;
  args.insert(args.begin(), exe);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::string(*e).rfind("CYCLONEDDS_URI=", 0) != 0) env.emplace_back(*e);
  }
  env.push_back("CYCLONEDDS_URI=file://" + std::string(CURB_SOURCE_DIR) + "/config/cyclonedds_loopback.xml");
  std::vector<char*> envp;
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return {-1, "spawn failed"};
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream in(out_path);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

std::pair<int, std::string> RunCycloneListener(int domain, double timeout_s) {
  return RunCycloneProgram("curb_cyclone_listener", {std::to_string(domain), std::to_string(timeout_s)});
}

// A curb client on `domain` (loopback profile) that has reached curbd.
Result<std::unique_ptr<client::Client>> ConnectedClient(int domain) {
  client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = testing::LoopbackProfile();
  CURB_ASSIGN_OR_RETURN(auto client, client::Client::Create(o));
  CURB_RETURN_IF_ERROR(client->WaitForServer(10s));
  return client;
}

std::string Field(const std::string& line, const std::string& key) {
  const auto at = line.find(" " + key + "=");
  if (at == std::string::npos) return "";
  const auto start = at + key.size() + 2;
  return line.substr(start, line.find(' ', start) - start);
}

std::string LineStarting(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(prefix, 0) == 0) return line;
  }
  return "";
}

TEST(CycloneInterop, CycloneReadsTheLatchedGridAndDrivableArea) {
  const int domain = 130;
  auto server = testing::CurbdProcess::Start(domain);
  ASSERT_TRUE(server.ok());
  auto client = ConnectedClient(domain);
  ASSERT_TRUE(client.ok()) << client.status().ToString() << "\n" << server->Log();

  auto cases = testing::LoadSceneCases(1);
  ASSERT_TRUE(cases.ok()) << cases.status().ToString();
  const Scene& scene = cases->front().scene;
  std::mutex mu;
  std::condition_variable cv;
  bool got = false;
  auto sub = (*client)->SubscribeDrivableArea([&](const DrivableMask&) {
    std::lock_guard<std::mutex> lock(mu);
    got = true;
    cv.notify_all();
  });
  ASSERT_TRUE(sub.ok());
  ASSERT_TRUE((*client)->PublishScene(scene).ok());
  {
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return got; })) << server->Log();
  }

  // Cyclone joins late: transient local delivers the latest grid and area.
  const auto [rc, out] = RunCycloneListener(domain, 15.0);
  ASSERT_EQ(rc, 0) << out << "\ncurbd log:\n" << server->Log();

  auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  ASSERT_TRUE(cfg.ok());
  auto oracle = RuleBasedOracle::Create(*cfg);
  ASSERT_TRUE(oracle.ok());
  auto road = RoadModel::Create(scene.road);
  ASSERT_TRUE(road.ok());
  auto mask = oracle->DrivableArea(scene, *road);
  ASSERT_TRUE(mask.ok());
  msgs::wire::OccupancyGrid grid;
  ASSERT_TRUE(msgs::ToOccupancyGrid(*mask, 0, 0.5, &grid).ok());
  long long sum = 0;
  int occupied = 0;
  for (int8_t v : grid.data()) {
    sum += v;
    occupied += v == 100;
  }

  const std::string g = LineStarting(out, "GRID");
  ASSERT_FALSE(g.empty()) << out;
  EXPECT_EQ(Field(g, "frame"), "map");
  EXPECT_EQ(std::stoul(Field(g, "w")), grid.info().width());
  EXPECT_EQ(std::stoul(Field(g, "h")), grid.info().height());
  EXPECT_NEAR(std::stod(Field(g, "res")), grid.info().resolution(), 1e-6);
  EXPECT_NEAR(std::stod(Field(g, "ox")), grid.info().origin().position().x(), 1e-5);
  EXPECT_NEAR(std::stod(Field(g, "oy")), grid.info().origin().position().y(), 1e-5);
  EXPECT_NEAR(std::stod(Field(g, "qz")), grid.info().origin().orientation().z(), 1e-5);
  EXPECT_EQ(std::stoll(Field(g, "sum")), sum);
  EXPECT_EQ(std::stoi(Field(g, "occupied")), occupied);
  EXPECT_GT(occupied, 0) << "a real scene has occupied cells";

  long long sum0 = 0;
  long long sum_all = 0;
  for (size_t k = 0; k < mask->slices.size(); ++k) {
    for (uint8_t v : mask->slices[k].free_probability) {
      sum_all += v;
      if (k == 0) sum0 += v;
    }
  }
  const std::string a = LineStarting(out, "AREA");
  ASSERT_FALSE(a.empty()) << out;
  EXPECT_EQ(Field(a, "frame"), "map");
  EXPECT_EQ(std::stoi(Field(a, "rows")), mask->spec.rows);
  EXPECT_EQ(std::stoi(Field(a, "cols")), mask->spec.cols);
  EXPECT_EQ(std::stoi(Field(a, "slices")), static_cast<int>(mask->slices.size()));
  EXPECT_NEAR(std::stod(Field(a, "t_last")), mask->slices.back().t_s, 1e-9);
  EXPECT_EQ(std::stoll(Field(a, "sum0")), sum0);
  EXPECT_EQ(std::stoll(Field(a, "sum")), sum_all);
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

// Sums of a mask's cells: slice 0 and all slices.
std::pair<long long, long long> MaskSums(const DrivableMask& mask) {
  long long sum0 = 0, sum_all = 0;
  for (size_t k = 0; k < mask.slices.size(); ++k) {
    for (uint8_t v : mask.slices[k].free_probability) {
      sum_all += v;
      if (k == 0) sum0 += v;
    }
  }
  return {sum0, sum_all};
}

TEST(CycloneInterop, AnRmwCycloneddsClientAndItsSceneAreServedBesideACurbClient) {
  const int domain = 139;
  auto server = testing::CurbdProcess::Start(domain);
  ASSERT_TRUE(server.ok()) << server.status().ToString();
  auto client = ConnectedClient(domain);
  ASSERT_TRUE(client.ok()) << client.status().ToString() << "\n" << server->Log();

  auto cases = testing::LoadSceneCases(2);
  ASSERT_TRUE(cases.ok()) << cases.status().ToString();
  const testing::SceneCase& cyclone_case = (*cases)[0];
  const testing::SceneCase& curb_case = (*cases)[1];
  auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  ASSERT_TRUE(cfg.ok());
  auto oracle = RuleBasedOracle::Create(*cfg);
  ASSERT_TRUE(oracle.ok());
  auto cyclone_road = RoadModel::Create(cyclone_case.scene.road);
  auto curb_road = RoadModel::Create(curb_case.scene.road);
  ASSERT_TRUE(cyclone_road.ok() && curb_road.ok());
  auto expected_verdicts = oracle->Check(cyclone_case.scene, *cyclone_road, cyclone_case.candidates, CheckOptions{});
  auto curb_expected = oracle->Check(curb_case.scene, *curb_road, curb_case.candidates, CheckOptions{});
  auto expected_mask = oracle->DrivableArea(cyclone_case.scene, *cyclone_road);
  ASSERT_TRUE(expected_verdicts.ok() && curb_expected.ok() && expected_mask.ok());

  // Masks curbd publishes: only the Cyclone program publishes scenes in this test.
  std::mutex mu;
  std::vector<DrivableMask> masks;
  auto sub = (*client)->SubscribeDrivableArea([&](const DrivableMask& m) {
    std::lock_guard<std::mutex> lock(mu);
    masks.push_back(m);
  });
  ASSERT_TRUE(sub.ok());

  // The Cyclone program's inputs, ordinary samples on private topics, republished until it ends
  // (it takes the first of each).
  msgs::ParticipantOptions po;
  po.domain_id = domain;
  po.profile_file = testing::LoopbackProfile();
  po.name = "interop_inputs";
  auto inputs = msgs::Participant::Create(po);
  ASSERT_TRUE(inputs.ok()) << inputs.status().ToString();
  auto scene_in = (*inputs)->CreateWriterOn(msgs::Endpoint::kScene, "curb_interop/scene");
  auto check_in = (*inputs)->CreateWriterOn(msgs::Endpoint::kCheckRequest, "curb_interop/check_request");
  auto area_in = (*inputs)->CreateWriterOn(msgs::Endpoint::kGetAreaRequest, "curb_interop/area_request");
  ASSERT_TRUE(scene_in.ok() && check_in.ok() && area_in.ok());
  const double deadline = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count() + 60;
  msgs::wire::Scene wire_scene;
  msgs::ToWire(cyclone_case.scene, &wire_scene);
  curb_msgs::srv::dds_::CheckTrajectories_Request_ check;
  check.scene(wire_scene);  // request_id stays empty: a ROS 2 client fills none
  msgs::ToWire(cyclone_case.candidates, &check.candidates());
  check.deadline(msgs::TimeToWire(deadline));
  curb_msgs::srv::dds_::GetDrivableArea_Request_ area;
  area.scene(wire_scene);
  area.deadline(msgs::TimeToWire(deadline));

  const std::uint64_t cyclone_client_id = 0x00c0ffee12345678ULL;
  auto requester = std::async(std::launch::async, [&] {
    return RunCycloneProgram("curb_cyclone_requester", {std::to_string(domain), "30", std::to_string(cyclone_client_id)});
  });
  int curb_calls = 0;
  while (requester.wait_for(200ms) != std::future_status::ready) {
    (*scene_in)->write(&wire_scene);
    (*check_in)->write(&check);
    (*area_in)->write(&area);
    // Meanwhile a curb client (sample-identity mapping) checks another scene.
    auto reply = (*client)->Check(curb_case.scene, curb_case.candidates, 5s);
    ASSERT_TRUE(reply.ok()) << reply.status().ToString() << "\n" << server->Log();
    ASSERT_EQ(reply->verdicts.size(), curb_expected->size());
    for (size_t j = 0; j < curb_expected->size(); ++j) {
      EXPECT_EQ(reply->verdicts[j].is_valid, (*curb_expected)[j].is_valid) << "curb client, candidate " << j;
      EXPECT_EQ(reply->verdicts[j].first_violation_index, (*curb_expected)[j].first_violation_index);
    }
    ++curb_calls;
  }
  const auto [rc, out] = requester.get();
  ASSERT_EQ(rc, 0) << out << "\ncurbd log:\n" << server->Log();
  EXPECT_GT(curb_calls, 0);
  EXPECT_EQ((*client)->unmatched_replies(), 0u) << "a Cyclone requester's reply reached the curb client";

  // Both check replies (sequence numbers 1 and 2) echo their header and carry the oracle's verdicts.
  std::string valid, first;
  for (size_t j = 0; j < expected_verdicts->size(); ++j) {
    valid += (*expected_verdicts)[j].is_valid ? '1' : '0';
    first += (j ? "," : "") + std::to_string((*expected_verdicts)[j].first_violation_index);
  }
  std::istringstream lines(out);
  std::string line;
  int checks = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("CHECK", 0) != 0) continue;
    ++checks;
    EXPECT_EQ(Field(line, "seq"), std::to_string(checks)) << line;
    EXPECT_EQ(Field(line, "code"), "0") << line;
    EXPECT_EQ(std::stoul(Field(line, "n")), expected_verdicts->size()) << line;
    EXPECT_EQ(Field(line, "valid"), valid) << line;
    EXPECT_EQ(Field(line, "first"), first) << line;
  }
  EXPECT_EQ(checks, 2) << out;
  EXPECT_NE(valid.find('1'), std::string::npos) << "the real scene has allowed candidates";
  EXPECT_NE(valid.find('0'), std::string::npos) << "and forbidden ones";

  const auto [sum0, sum_all] = MaskSums(*expected_mask);
  const std::string a = LineStarting(out, "AREA");
  ASSERT_FALSE(a.empty()) << out;
  EXPECT_EQ(Field(a, "seq"), "3");
  EXPECT_EQ(Field(a, "code"), "0") << a;
  EXPECT_EQ(std::stoi(Field(a, "rows")), expected_mask->spec.rows);
  EXPECT_EQ(std::stoi(Field(a, "cols")), expected_mask->spec.cols);
  EXPECT_EQ(std::stoi(Field(a, "slices")), static_cast<int>(expected_mask->slices.size()));
  EXPECT_EQ(std::stoll(Field(a, "sum0")), sum0);
  EXPECT_EQ(std::stoll(Field(a, "sum")), sum_all);

  // The scene the Cyclone program published was served: its mask is the oracle's.
  ASSERT_FALSE(LineStarting(out, "SCENE sent").empty()) << out;
  bool served = false;
  for (auto until = std::chrono::steady_clock::now() + 5s; !served && std::chrono::steady_clock::now() < until;) {
    {
      std::lock_guard<std::mutex> lock(mu);
      for (const DrivableMask& m : masks) {
        if (std::abs(m.stamp_s - cyclone_case.scene.stamp_s) > 1e-6) continue;
        served = true;
        EXPECT_EQ(m.spec.rows, expected_mask->spec.rows);
        EXPECT_EQ(m.slices.size(), expected_mask->slices.size());
        EXPECT_EQ(MaskSums(m), MaskSums(*expected_mask));
      }
    }
    if (!served) std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(served) << "no mask of the Cyclone scene\n" << server->Log();
  (*client)->Unsubscribe(*sub);
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

}  // namespace
}  // namespace curb
