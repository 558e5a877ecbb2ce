// Writes that must not lose data: `curb calibrate` killed (SIGKILL) at many moments of its run,
// the model directory loaded afterwards each time: it must hold either the old model.yaml or
// the new one, both loadable with their weights, never a part of one.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "curb/model/learned_oracle.hpp"
#include "curb/model/model_metadata.hpp"

extern char** environ;

namespace curb {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::string Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool SameThresholds(const model::ModelMetadata& a, const model::ModelMetadata& b) {
  return a.free_logit_threshold == b.free_logit_threshold &&
         a.dense_free_logit_threshold == b.dense_free_logit_threshold &&
         a.fallback_free_logit_threshold == b.fallback_free_logit_threshold &&
         a.weight_checksums == b.weight_checksums;
}

// Runs `curb calibrate` on `dir`; kills it after `kill_after` (never when negative). Returns the
// wall time until it ended.
std::chrono::milliseconds RunCalibrate(const std::string& dir, std::chrono::milliseconds kill_after) {
  std::vector<std::string> args = {std::string(CURB_BINARY_DIR) + "/bin/curb", "calibrate", "--model", dir,
                                   "--data", std::string(CURB_SOURCE_DIR) + "/data/ngsim/us101_crwin_27.csv",
                                   "--max-demos", "30"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    const int null_fd = open("/dev/null", O_WRONLY);
    dup2(null_fd, STDOUT_FILENO);
    dup2(null_fd, STDERR_FILENO);
    if (chdir(CURB_SOURCE_DIR) != 0) _exit(127);
    execve(argv[0], argv.data(), environ);
    _exit(127);
  }
  if (kill_after.count() >= 0) {
    std::this_thread::sleep_for(kill_after);
    kill(pid, SIGKILL);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0);
}

TEST(AtomicWrites, CalibrateKilledAtAnyMomentLeavesALoadableModel) {
  const fs::path dir = fs::temp_directory_path() / ("curb_atomic_model_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::copy(std::string(CURB_SOURCE_DIR) + "/models/default", dir, fs::copy_options::recursive);
  const std::string yaml = (dir / "model.yaml").string();
  const std::string original = Read(yaml);

  // One run to the end: how long it takes, when model.yaml changes (polled every ms), and the new
  // model.yaml it writes.
  std::atomic<bool> done{false};
  std::atomic<long long> changed_ms{-1};
  const auto started = std::chrono::steady_clock::now();
  std::thread poll([&] {
    while (!done.load()) {
      if (changed_ms.load() < 0 && Read(yaml) != original) {
        changed_ms = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - started)
                         .count();
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  const auto full = RunCalibrate(dir.string(), std::chrono::milliseconds(-1));
  done = true;
  poll.join();
  ASSERT_GE(changed_ms.load(), 0);
  const std::string calibrated = Read(yaml);
  ASSERT_NE(calibrated, original) << "curb calibrate rewrote nothing";
  auto calibrated_md = model::ReadModelMetadata(dir.string());
  ASSERT_TRUE(calibrated_md.ok()) << calibrated_md.status().ToString();
  ASSERT_TRUE(calibrated_md->recalibration.has_value());
  std::ofstream(yaml, std::ios::binary) << original;

  // Killed at moments spread over the run, more of them near its end (when it writes).
  std::vector<std::chrono::milliseconds> moments;
  // Killed at moments spread over the run and around the moment model.yaml changed.
  for (int k = 1; k <= 2; ++k) moments.push_back(full * k / 3);
  for (int ms : {-50, -10, -3, -1, 0, 1, 3, 10}) {
    moments.push_back(std::max(std::chrono::milliseconds(0), std::chrono::milliseconds(changed_ms.load() + ms)));
  }
  int old_seen = 0;
  int new_seen = 0;
  int temporaries_left = 0;
  for (const auto moment : moments) {
    RunCalibrate(dir.string(), moment);
    const std::string now = Read(yaml);
    auto md = model::ReadModelMetadata(dir.string());
    ASSERT_TRUE(md.ok()) << "killed at " << moment.count() << " ms: " << md.status().ToString();
    if (now == original) {
      ++old_seen;
    } else if (md->recalibration.has_value() && SameThresholds(*md, *calibrated_md)) {
      ++new_seen;  // the new one (its time stamp is this run's)
    } else {
      ADD_FAILURE() << "killed at " << moment.count() << " ms: model.yaml is neither the old nor the new one";
    }
    EXPECT_TRUE(model::VerifyWeightChecksums(dir.string(), *md).ok());
    // A kill between writing and renaming leaves the temporary file (never read by a loader).
    for (const auto& e : fs::directory_iterator(dir)) {
      if (e.path().string().find(".tmp.") != std::string::npos) {
        ++temporaries_left;
        fs::remove(e.path());
      }
    }
    std::ofstream(yaml, std::ios::binary) << original;  // the next run starts from the old model again
  }
  std::printf("curb calibrate (%lld ms, model.yaml replaced at %lld ms) killed at %zu moments: the old model.yaml %d times, the new one %d times, "
              "a temporary file left %d times\n",
              static_cast<long long>(full.count()), changed_ms.load(), moments.size(), old_seen, new_seen,
              temporaries_left);
  EXPECT_EQ(old_seen + new_seen, static_cast<int>(moments.size()));
  // The directory loads as a model for serving.
  auto oracle = model::LoadLearnedOracle(dir.string(), "learned");
  EXPECT_TRUE(oracle.ok()) << oracle.status().ToString();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace curb
