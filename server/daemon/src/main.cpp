// curbd: serves Curb's driving constraints over DDS.
//
//   curbd [--config FILE] [--domain N] [--profile FILE] [--backend NAME]
//         [--model-dir DIR] [--log-level LEVEL] [--partition NAME]
//
// Files (curb/serving/install_paths.hpp): without --config, /etc/curb/curbd.yaml when it exists,
// else <data root>/config/curbd.yaml; relative paths inside the config file are resolved against
// the data root (CURB_DATA_DIR, else <prefix>/share/curb for an installed curbd, else the working
// directory); paths given as flags are relative to the working directory.
//
// Lifecycle (like a ROS 2 lifecycle node): configure (read the config, load the backend: a
// missing, corrupt or incompatible model is reported on stderr and exits 1 BEFORE any DDS entity
// exists), activate (create the DDS entities, serve, tell systemd READY=1 when NOTIFY_SOCKET is
// set, and, when systemd's watchdog is on (WATCHDOG_USEC), WATCHDOG=1 every half period for as
// long as the health thread keeps publishing), and on SIGTERM/SIGINT stop serving, answer what is
// queued and exit 0.
// Domain: --domain, else the environment's ROS_DOMAIN_ID (as a ROS 2 node), else domain_id.
// Exit codes: 0 clean shutdown, 1 configuration/model/DDS error, 2 usage error.
#include <poll.h>
#include <signal.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "curb/serving/backends.hpp"
#include "curb/serving/curbd_config.hpp"
#include "curb/serving/install_paths.hpp"
#include "curb/dds/log.hpp"
#include "curb/dds/server.hpp"

namespace {

constexpr const char* kUsage =
    "usage: curbd [--config FILE] [--domain N] [--profile FILE] [--backend rule_based|learned|learned_dense]\n"
    "             [--model-dir DIR] [--log-level debug|info|warning|error] [--partition NAME]\n"
    "  The config is --config, else /etc/curb/curbd.yaml when it exists, else <data root>/config/curbd.yaml;\n"
    "  its relative paths are resolved against the data root (CURB_DATA_DIR, else <prefix>/share/curb\n"
    "  when installed, else the working directory).\n"
    "  The DDS domain is --domain, else ROS_DOMAIN_ID when set, else the config's domain_id.\n";

struct Flags {
  std::string config;  // "": curb::serving::DefaultCurbdConfigPath
  std::string domain, profile, backend, model_dir, log_level, partition;
  bool partition_given = false;
  bool help = false;
};

bool ParseFlags(int argc, char** argv, Flags* f, std::string* error) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    std::string value;
    const auto eq = a.find('=');
    bool has_inline = false;
    if (a.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
      has_inline = true;
    }
    if (a == "--help" || a == "-h") {
      f->help = true;
      continue;
    }
    std::string* target = nullptr;
    if (a == "--config") target = &f->config;
    else if (a == "--domain") target = &f->domain;
    else if (a == "--profile") target = &f->profile;
    else if (a == "--backend") target = &f->backend;
    else if (a == "--model-dir") target = &f->model_dir;
    else if (a == "--log-level") target = &f->log_level;
    else if (a == "--partition") {
      target = &f->partition;
      f->partition_given = true;
    }
    if (target == nullptr) {
      *error = "unknown argument '" + a + "'";
      return false;
    }
    if (!has_inline) {
      if (i + 1 >= argc) {
        *error = a + ": missing value";
        return false;
      }
      value = argv[++i];
    }
    *target = value;
  }
  return true;
}

// SIGTERM/SIGINT: the handler (on whatever thread the kernel picks; libraries such as OpenBLAS
// start threads before main) writes the signal number to a pipe that main waits on.
int g_signal_pipe[2] = {-1, -1};

extern "C" void OnSignal(int sig) {
  const unsigned char b = static_cast<unsigned char>(sig);
  const ssize_t ignored = write(g_signal_pipe[1], &b, 1);
  (void)ignored;
}

bool InstallSignalHandlers() {
  if (pipe(g_signal_pipe) != 0) return false;
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  return sigaction(SIGTERM, &sa, nullptr) == 0 && sigaction(SIGINT, &sa, nullptr) == 0;
}

// The signal received, or 0 when `timeout_ms` (>= 0) passed first.
int WaitForSignal(int timeout_ms) {
  pollfd fd{g_signal_pipe[0], POLLIN, 0};
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    int wait_ms = -1;
    if (timeout_ms >= 0) {
      wait_ms = static_cast<int>(std::max<long long>(
          0, std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now()).count()));
    }
    const int r = poll(&fd, 1, wait_ms);
    if (r == 0) return 0;
    if (r < 0) {
      if (errno == EINTR) continue;
      return SIGTERM;
    }
    unsigned char b = 0;
    const ssize_t n = read(g_signal_pipe[0], &b, 1);
    if (n == 1) return b;
    if (n < 0 && errno != EINTR) return SIGTERM;
  }
}

int Fail(const std::string& message) {
  std::fprintf(stderr, "curbd: %s\n", message.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  curb::serving::ConfigureServingProcess();
  if (!InstallSignalHandlers()) return Fail(std::string("cannot install signal handlers: ") + std::strerror(errno));

  Flags flags;
  std::string error;
  if (!ParseFlags(argc, argv, &flags, &error)) {
    std::fprintf(stderr, "curbd: %s\n%s", error.c_str(), kUsage);
    return 2;
  }
  if (flags.help) {
    std::printf("%s", kUsage);
    return 0;
  }

  // ---- configure ------------------------------------------------------------------------
  const std::filesystem::path data_root = curb::serving::DataRootOfThisProcess();
  if (flags.config.empty()) flags.config = curb::serving::DefaultCurbdConfigPath(data_root);
  auto loaded = curb::serving::LoadCurbdConfig(flags.config);
  if (!loaded.ok()) return Fail(loaded.status().ToString());
  curb::serving::CurbdConfig config = std::move(loaded).value();
  curb::serving::ResolveConfigPaths(data_root, &config);
  auto ros_domain = curb::serving::RosDomainIdFromEnvironment();
  if (!ros_domain.ok()) return Fail(ros_domain.status().ToString());
  if (ros_domain->has_value()) config.domain_id = **ros_domain;
  if (!flags.domain.empty()) {
    char* end = nullptr;
    const long d = std::strtol(flags.domain.c_str(), &end, 10);
    if (end == flags.domain.c_str() || *end != '\0' || d < 0 || d > 232) {
      std::fprintf(stderr, "curbd: --domain: '%s' is not an integer in 0..232\n%s", flags.domain.c_str(), kUsage);
      return 2;
    }
    config.domain_id = static_cast<int>(d);
  }
  if (!flags.profile.empty()) config.fastdds_profile_file = flags.profile;
  if (!flags.backend.empty()) config.backend = flags.backend;
  if (!flags.model_dir.empty()) config.model_dir = flags.model_dir;
  if (!flags.log_level.empty()) config.log_level = flags.log_level;
  if (flags.partition_given) config.partition = flags.partition;
  if (auto st = curb::serving::ValidateCurbdConfig(config); !st.ok()) return Fail(st.ToString());
  curb::dds::LogLevel level;
  if (!curb::dds::ParseLogLevel(config.log_level, &level)) {
    return Fail("log_level: '" + config.log_level + "' is not debug, info, warning or error");
  }
  curb::dds::SetLogLevel(level);
  using curb::dds::LogInfo;
  LogInfo("curbd", "configuring from " + flags.config + ": backend " + config.backend +
                       (config.backend == "rule_based" ? " (" + config.rule_based_config + ")"
                                                       : " (model " + config.model_dir + ")"));

  LogInfo("curbd", curb::serving::ConfigureBackendProcess(config));
  // One backend instance per worker, one for the scene pipeline and one for inline answers, each
  // warmed up before curbd activates.
  const auto t_load = std::chrono::steady_clock::now();
  const auto load_instance = [&config]() -> curb::Result<std::unique_ptr<curb::ConstraintOracle>> {
    CURB_ASSIGN_OR_RETURN_CTX(std::unique_ptr<curb::ConstraintOracle> oracle, curb::serving::MakeBackend(config),
                              "cannot load backend " + config.backend);
    CURB_RETURN_IF_ERROR_CTX(curb::serving::WarmUpBackend(*oracle),
                             "backend " + config.backend + " failed its warm-up");
    return oracle;
  };
  std::vector<std::unique_ptr<curb::ConstraintOracle>> workers;
  for (int i = 0; i < config.worker_threads; ++i) {
    auto oracle = load_instance();
    if (!oracle.ok()) return Fail(oracle.status().ToString());
    workers.push_back(std::move(oracle).value());
  }
  auto scene_oracle = load_instance();
  if (!scene_oracle.ok()) return Fail(scene_oracle.status().ToString());
  const double load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_load).count();
  LogInfo("curbd", "backend " + workers.front()->name() + " loaded and warmed up (" +
                       std::to_string(config.worker_threads + 1) + " instances, " +
                       std::to_string(load_s) + " s)");

  // ---- activate -------------------------------------------------------------------------
  curb::dds::ServerOptions options;
  options.participant.domain_id = config.domain_id;
  options.participant.profile_file = config.fastdds_profile_file;
  options.participant.participant_profile = config.participant_profile;
  options.participant.partition = config.partition;
  options.participant.name = "curbd";
  options.limits = config.limits;
  options.worker_threads = config.worker_threads;
  options.queue_capacity = config.queue_capacity;
  options.default_deadline_s = config.default_deadline_s;
  options.health_period_s = config.health_period_s;
  options.reply_match_timeout_s = config.reply_match_timeout_s;
  options.inline_max_compute_s = config.inline_max_compute_s;
  options.shed_wait_factor = config.shed_wait_factor;
  options.oracle_thread_init = [config] { curb::serving::PrepareBackendThread(config); };
  options.backend = config.backend;
  options.ros_namespace = config.ros_namespace;
  options.grid_resolution_m = config.grid_resolution_m;
  options.grid_slices = config.grid_slices;
  auto distribution = curb::msgs::ParseRosDistribution(config.ros_distribution, "ros_distribution");
  if (!distribution.ok()) return Fail(distribution.status().ToString());
  options.ros_distribution = *distribution;
  options.model = config.backend == "rule_based" ? "" : config.model_dir;
  auto server = curb::dds::DdsServer::Create(options, std::move(workers), std::move(scene_oracle).value());
  if (!server.ok()) return Fail("cannot activate: " + server.status().ToString());
  LogInfo("curbd", "active on domain " + std::to_string(config.domain_id) +
                       (config.partition.empty() ? std::string() : ", partition " + config.partition) + " (profile " +
                       (config.fastdds_profile_file.empty() ? std::string("Fast DDS defaults")
                                                            : config.fastdds_profile_file) +
                       ")");
  sd_notifyf(0, "READY=1\nSTATUS=serving %s on domain %d", config.backend.c_str(), config.domain_id);

  // ---- serve until a signal -------------------------------------------------------------
  // systemd's watchdog (WatchdogSec=): a ping every half period while the health thread still
  // publishes (within 3 health periods); a stalled curbd stops pinging and systemd restarts it.
  std::uint64_t watchdog_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0 && watchdog_usec > 0;
  const int ping_ms = watchdog ? static_cast<int>(std::max<std::uint64_t>(1, watchdog_usec / 2000)) : -1;
  const double stall_s = 3.0 * config.health_period_s;
  if (watchdog) LogInfo("curbd", "systemd watchdog on: a ping every " + std::to_string(ping_ms) + " ms");
  bool stalled = false;
  int sig = 0;
  while ((sig = WaitForSignal(ping_ms)) == 0) {
    const double age_s = (*server)->health_report_age_s();
    if (age_s <= stall_s) {
      sd_notify(0, "WATCHDOG=1");
      stalled = false;
    } else if (!stalled) {
      stalled = true;
      curb::dds::LogError("curbd", "no health report for " + std::to_string(age_s) +
                                       " s: withholding systemd watchdog pings");
    }
  }
  LogInfo("curbd", std::string("received ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") + ", shutting down");
  sd_notify(0, "STOPPING=1");
  (*server)->Stop();
  const curb::ServiceHealth stats = (*server)->health();
  LogInfo("curbd", "served " + std::to_string(stats.requests_ok) + " requests OK, " +
                       std::to_string(stats.requests_failed) + " failed, " + std::to_string(stats.areas_published) +
                       " drivable areas; exiting");
  return 0;
}
