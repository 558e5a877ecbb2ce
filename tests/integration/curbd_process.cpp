#include "curbd_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <linux/close_range.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/planner/frenet_planner.hpp"

extern char** environ;

namespace curb::testing {

namespace {
std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string TempDir() {
  const char* t = std::getenv("TMPDIR");
  std::string dir = (t != nullptr && *t != '\0') ? t : "/tmp";
  dir += "/curb_it_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  return dir;
}
}  // namespace

std::string LoopbackProfile() { return std::string(CURB_SOURCE_DIR) + "/config/fastdds_loopback.xml"; }

Result<CurbdProcess> CurbdProcess::Start(int domain, const std::string& config_path,
                                         const std::vector<std::string>& extra) {
  static int counter = 0;
  CurbdProcess p;
  p.log_path_ = TempDir() + "/curbd_" + std::to_string(domain) + "_" + std::to_string(counter++) + ".log";
  std::vector<std::string> args = {std::string(CURB_BINARY_DIR) + "/bin/curbd", "--config",
                                   config_path.empty() ? RuleBasedCurbdConfig() : config_path, "--profile",
                                   LoopbackProfile()};
  if (domain >= 0) {
    args.push_back("--domain");
    args.push_back(std::to_string(domain));
  }
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // fork + exec rather than posix_spawn, for PR_SET_PDEATHSIG: a curbd never outlives the test
  // process that started it (a test that crashes would otherwise leave it serving its domain to
  // the next run). Between fork and exec only async-signal-safe calls.
  const pid_t parent = getpid();
  const int log_fd = open(p.log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) return InternalError("cannot open " + p.log_path_ + ": " + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) {
    close(log_fd);
    return InternalError(std::string("cannot fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the parent died before prctl
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    signal(SIGTERM, SIG_DFL);
    signal(SIGINT, SIG_DFL);
    dup2(log_fd, STDERR_FILENO);
    const int null_fd = open("/dev/null", O_WRONLY);
    if (null_fd >= 0) dup2(null_fd, STDOUT_FILENO);
    if (chdir(CURB_SOURCE_DIR) != 0) _exit(127);
    // Nothing of the test process's DDS participants (sockets, shared-memory ports) leaks into
    // curbd: it must start like a process of its own.
    close_range(3, ~0U, 0);
    execve(argv[0], argv.data(), environ);
    _exit(127);
  }
  close(log_fd);
  p.pid_ = pid;
  return p;
}

CurbdProcess::CurbdProcess(CurbdProcess&& o) noexcept
    : pid_(o.pid_), log_path_(std::move(o.log_path_)), exit_code_(o.exit_code_) {
  o.pid_ = -1;
}

CurbdProcess::~CurbdProcess() {
  if (pid_ > 0 && !exit_code_) {
    kill(pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

bool CurbdProcess::Running() {
  if (pid_ <= 0 || exit_code_) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return false;
  }
  return true;
}

int CurbdProcess::Wait(std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (Running()) {
    if (std::chrono::steady_clock::now() >= until) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
      exit_code_ = -1;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return exit_code_.value_or(-1);
}

int CurbdProcess::Stop(int signal, std::chrono::milliseconds timeout) {
  if (Running()) kill(pid_, signal);
  return Wait(timeout);
}

std::string CurbdProcess::Log() const { return ReadFile(log_path_); }

std::string WriteTempFile(const std::string& name, const std::string& text) {
  static int counter = 0;
  const std::string path = TempDir() + "/" + std::to_string(counter++) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

std::string CurbdConfigWith(const std::map<std::string, std::string>& given) {
  std::map<std::string, std::string> overrides = given;
  overrides.emplace("backend", "rule_based");
  std::string text = ReadFile(std::string(CURB_SOURCE_DIR) + "/config/curbd.yaml");
  for (const auto& [key, value] : overrides) {
    const std::regex line("(^|\n)" + key + ":[^\n]*");
    if (std::regex_search(text, line)) {
      text = std::regex_replace(text, line, "$1" + key + ": " + value);
    } else {
      text += "\n" + key + ": " + value + "\n";
    }
  }
  return text;
}

std::string RuleBasedCurbdConfig() {
  static const std::string path = WriteTempFile("curbd_rule_based.yaml", CurbdConfigWith({}));
  return path;
}

Result<std::vector<SceneCase>> LoadSceneCases(int count, int frame_step) {
  CURB_ASSIGN_OR_RETURN(PlannerConfig pc, LoadPlannerConfig(std::string(CURB_SOURCE_DIR) + "/config/planner.yaml"));
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(pc));
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(CURB_SOURCE_DIR) + "/data/ngsim")) {
    if (e.path().extension() == ".csv") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) return NotFoundError(std::string(CURB_SOURCE_DIR) + "/data/ngsim: no .csv recordings");
  std::vector<SceneCase> cases;
  DemonstrationConfig dc;
  for (const auto& file : files) {
    CURB_ASSIGN_OR_RETURN(Recording rec, LoadRecording(file));
    std::vector<const Track*> tracks;
    for (const auto& t : rec.tracks) tracks.push_back(&t);
    std::sort(tracks.begin(), tracks.end(), [](const Track* a, const Track* b) { return a->vehicle_id < b->vehicle_id; });
    for (const Track* t : tracks) {
      for (int frame = t->first_frame(); frame <= t->last_frame(); frame += frame_step) {
        auto scene = SceneAt(rec, t->vehicle_id, frame, dc);
        if (!scene.ok()) continue;
        auto road = RoadModel::Create(scene->road);
        if (!road.ok()) continue;
        auto candidates = planner.Candidates(*scene, *road);
        if (!candidates.ok()) continue;
        SceneCase c;
        c.window = rec.window_name;
        c.vehicle_id = t->vehicle_id;
        c.frame = frame;
        c.scene = std::move(scene).value();
        for (auto& cand : *candidates) c.candidates.push_back(std::move(cand.trajectory));
        cases.push_back(std::move(c));
        if (static_cast<int>(cases.size()) >= count) return cases;
      }
    }
  }
  if (static_cast<int>(cases.size()) < count) {
    return NotFoundError("only " + std::to_string(cases.size()) + " usable scenes in data/ngsim, " +
                         std::to_string(count) + " wanted");
  }
  return cases;
}

}  // namespace curb::testing
