// Fast DDS (curbd) -> Cyclone DDS (a C reader built with idlc from the same IDL) on loopback:
// the latched nav_msgs/OccupancyGrid and curb_msgs/DrivableArea arrive and carry what curbd
// computed (compared with the in-process oracle's mask).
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
#include <mutex>
#include <sstream>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/occupancy_grid.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curbd_process.hpp"

extern char** environ;

namespace curb {
namespace {

using namespace std::chrono_literals;

// Runs the Cyclone listener to completion; returns its exit code and stdout.
std::pair<int, std::string> RunCycloneListener(int domain, double timeout_s) {
  const std::string out_path = testing::WriteTempFile("cyclone_listener.out", "");
  const std::string exe = std::string(CURB_BINARY_DIR) + "/tests/curb_cyclone_listener";
  std::vector<std::string> args = {exe, std::to_string(domain), std::to_string(timeout_s)};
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
  client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = testing::LoopbackProfile();
  auto client = client::Client::Create(o);
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE((*client)->WaitForServer(10s).ok()) << server->Log();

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

}  // namespace
}  // namespace curb
