// Test support: runs build/bin/curbd as a child process (stderr captured in a file), and loads
// real NGSIM scenes with the planner's candidates. Used by the integration tests and the
// service benchmark. Every DDS participant uses config/fastdds_loopback.xml.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"

namespace curb::testing {

/// The loopback profile every test participant uses.
std::string LoopbackProfile();

/// A running curbd.
class CurbdProcess {
 public:
  /// Starts curbd with `--config config_path --domain domain --profile <loopback>` plus `extra`
  /// arguments, in the source directory (`domain` < 0: no --domain flag). It inherits the test
  /// process's environment. `config_path` "" is RuleBasedCurbdConfig(): tests compare with the
  /// in-process rule-based oracle, whatever backend config/curbd.yaml ships. kInternal when the
  /// process cannot be spawned.
  static Result<CurbdProcess> Start(int domain, const std::string& config_path = "",
                                    const std::vector<std::string>& extra = {});
  CurbdProcess(CurbdProcess&& other) noexcept;
  CurbdProcess& operator=(CurbdProcess&&) = delete;
  /// Kills the process (SIGKILL) if it is still running.
  ~CurbdProcess();

  /// Sends `signal` and waits up to `timeout` for the exit; returns the exit code, or -1 when
  /// the process did not exit (it is then killed) or died of a signal.
  int Stop(int signal, std::chrono::milliseconds timeout = std::chrono::milliseconds(10000));
  /// Waits for the process to exit by itself (no signal); the exit code or -1 as above.
  int Wait(std::chrono::milliseconds timeout);
  /// True while the process runs.
  bool Running();
  /// Everything the process wrote to stderr so far.
  std::string Log() const;
  pid_t pid() const { return pid_; }

 private:
  CurbdProcess() = default;
  pid_t pid_ = -1;
  std::string log_path_;
  std::optional<int> exit_code_;
};

/// Writes `text` to a fresh file in the test's temporary directory and returns its path.
std::string WriteTempFile(const std::string& name, const std::string& text);

/// config/curbd.yaml with the given top-level keys replaced (values as YAML text), and the
/// backend rule_based unless `overrides` names another.
std::string CurbdConfigWith(const std::map<std::string, std::string>& overrides);

/// The path of a file holding CurbdConfigWith({}): the shipped config with the rule-based backend.
std::string RuleBasedCurbdConfig();

/// A real scene and the reference planner's candidates for it.
struct SceneCase {
  std::string window;
  std::int64_t vehicle_id = 0;
  int frame = 0;
  Scene scene;
  std::vector<Trajectory> candidates;  ///< The 91 FrenetPlanner candidates.
};

/// At least `count` scenes from the bundled NGSIM windows (deterministic order: windows by name,
/// vehicles by id, every `frame_step`-th frame), each with its planner candidates.
Result<std::vector<SceneCase>> LoadSceneCases(int count, int frame_step = 20);

}  // namespace curb::testing
