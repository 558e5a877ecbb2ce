// The DDS commands of the curb tool (check, query, replay) against a curbd child process.
#include <gtest/gtest.h>
#include <signal.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <regex>

#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curbd_process.hpp"

namespace curb {
namespace {

using namespace std::chrono_literals;

struct Output {
  int exit_code;
  std::string out;
};

Output RunCurb(const std::string& args) {
  const std::string cmd = "cd " + std::string(CURB_SOURCE_DIR) + " && " + std::string(CURB_BINARY_DIR) +
                          "/bin/curb " + args + " --profile " + testing::LoopbackProfile() + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (pipe != nullptr && fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  const int status = pipe != nullptr ? pclose(pipe) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class Cli : public ::testing::Test {
 protected:
  // Each test its own domain (CTest runs them in parallel, each with its own curbd).
  static int DomainOfThisTest() {
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    if (name == "CheckPrintsOneVerdictPerCandidateAsTheLocalOracle") return 122;
    if (name == "QueryWritesTheMaskAsAPicture") return 160;
    if (name == "ReplayGetsADrivableAreaPerScene") return 161;
    ADD_FAILURE() << name << ": give this test a domain of its own";
    return 162;
  }
  void SetUp() override {
    domain_ = DomainOfThisTest();
    auto p = testing::CurbdProcess::Start(domain_);
    ASSERT_TRUE(p.ok());
    server_.emplace(std::move(p).value());
    auto rec = LoadRecording(std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_02.csv");
    ASSERT_TRUE(rec.ok()) << rec.status().ToString();
    // The longest track of the window.
    const Track* best = nullptr;
    for (const auto& t : rec->tracks) {
      if (best == nullptr || t.samples.size() > best->samples.size()) best = &t;
    }
    vehicle_ = best->vehicle_id;
    frame_ = best->first_frame() + 5;
    recording_.emplace(std::move(rec).value());
  }
  void TearDown() override {
    if (server_) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0) << server_->Log();
    }
  }
  std::string SceneFlags() const {
    return "--data data/ngsim/us101_crwin_02.csv --vehicle " + std::to_string(vehicle_) + " --domain " +
           std::to_string(domain_);
  }
  int domain_ = 0;
  std::optional<testing::CurbdProcess> server_;
  std::optional<Recording> recording_;
  std::int64_t vehicle_ = 0;
  int frame_ = 0;
};

TEST_F(Cli, CheckPrintsOneVerdictPerCandidateAsTheLocalOracle) {
  const Output r = RunCurb("check " + SceneFlags() + " --frame " + std::to_string(frame_));
  ASSERT_EQ(r.exit_code, 0) << r.out << server_->Log();
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex(R"((\d+) of 91 candidates allowed)"))) << r.out;
  const int remote_allowed = std::stoi(m[1].str());
  int rows = 0, arc_rows = 0;
  std::istringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    std::smatch row;
    if (!std::regex_search(line, row, std::regex(R"(^\s+\d+\s+\d+\s+(time|arc)\s+-?\d)"))) continue;
    ++rows;
    arc_rows += row[1].str() == "arc";
  }
  EXPECT_EQ(rows, 91);

  auto scene = SceneAt(*recording_, vehicle_, frame_, DemonstrationConfig{});
  ASSERT_TRUE(scene.ok());
  auto road = RoadModel::Create(scene->road);
  auto pc = LoadPlannerConfig(std::string(CURB_SOURCE_DIR) + "/config/planner.yaml");
  auto planner = FrenetPlanner::Create(*pc);
  auto candidates = planner->Candidates(*scene, *road);
  ASSERT_TRUE(candidates.ok());
  std::vector<Trajectory> trajectories;
  int local_arc = 0;
  for (const auto& c : *candidates) {
    trajectories.push_back(c.trajectory);
    local_arc += c.lateral_in_arc_length;
  }
  EXPECT_EQ(arc_rows, local_arc);  // the lateral column names the planner's low-speed mode
  auto rc = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  auto oracle = RuleBasedOracle::Create(*rc);
  auto verdicts = oracle->Check(*scene, *road, trajectories, CheckOptions{});
  ASSERT_TRUE(verdicts.ok());
  int local_allowed = 0;
  for (const auto& v : *verdicts) local_allowed += v.is_valid;
  EXPECT_EQ(remote_allowed, local_allowed);
  // The rule-based backend has no relaxed constraint: --relaxed gets the same verdicts.
  const Output relaxed = RunCurb("check " + SceneFlags() + " --frame " + std::to_string(frame_) + " --relaxed");
  ASSERT_EQ(relaxed.exit_code, 0) << relaxed.out << server_->Log();
  ASSERT_TRUE(std::regex_search(relaxed.out, m, std::regex(R"((\d+) of 91 candidates allowed)"))) << relaxed.out;
  EXPECT_EQ(std::stoi(m[1].str()), local_allowed);
}

TEST_F(Cli, QueryWritesTheMaskAsAPicture) {
  const std::string png = testing::WriteTempFile("mask.png", "");
  const Output r = RunCurb("query " + SceneFlags() + " --frame " + std::to_string(frame_) + " --out " + png +
                           " --slice 2 --scale 3");
  ASSERT_EQ(r.exit_code, 0) << r.out << server_->Log();
  EXPECT_NE(r.out.find("slice 2 (t = 1.0 s)"), std::string::npos) << r.out;
  std::ifstream in(png, std::ios::binary);
  std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 24u);
  EXPECT_EQ(bytes[1], 'P');
  EXPECT_EQ(bytes[2], 'N');
  EXPECT_EQ(bytes[3], 'G');
  const auto be32 = [&](size_t at) {
    return (bytes[at] << 24) | (bytes[at + 1] << 16) | (bytes[at + 2] << 8) | bytes[at + 3];
  };
  EXPECT_EQ(be32(16), 128 * 3);  // IHDR width: columns (forward) to the right
  EXPECT_EQ(be32(20), 32 * 3);   // IHDR height: rows

  const Output bad = RunCurb("query " + SceneFlags() + " --frame " + std::to_string(frame_) + " --out " + png +
                             " --slice 11");
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--slice"), std::string::npos) << bad.out;
}

TEST_F(Cli, ReplayGetsADrivableAreaPerScene) {
  const Output r = RunCurb("replay " + SceneFlags() + " --from " + std::to_string(frame_) + " --to " +
                           std::to_string(frame_ + 19) + " --rate 40");
  ASSERT_EQ(r.exit_code, 0) << r.out << server_->Log();
  EXPECT_NE(r.out.find("published 20 scenes"), std::string::npos) << r.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex(R"(received (\d+) drivable areas)"))) << r.out;
  // Latest wins: curbd may drop scenes when it falls behind, but answers the last one.
  EXPECT_GE(std::stoi(m[1].str()), 1);
  EXPECT_LE(std::stoi(m[1].str()), 20);
  EXPECT_NE(r.out.find("last scene answered: yes"), std::string::npos) << r.out;
}

TEST(CliWithoutServer, CommandsSayUnavailable) {
  const Output r = RunCurb("check --data data/ngsim/us101_crwin_02.csv --vehicle 493 --frame 5 --domain 123 --wait 0.3");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("UNAVAILABLE"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace curb
