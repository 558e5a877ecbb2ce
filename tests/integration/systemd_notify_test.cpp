// curbd under systemd's notify protocol (deploy/systemd/curbd.service: Type=notify, WatchdogSec):
// the test plays systemd's part, with a datagram socket as NOTIFY_SOCKET and WATCHDOG_USEC set.
// curbd must say READY=1 once it serves, WATCHDOG=1 every half period while it serves, and
// STOPPING=1 on SIGTERM; a SIGSTOPped curbd stops pinging (systemd would then restart it).
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "curbd_process.hpp"

namespace curb {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr int kDomain = 140;

// systemd's end of NOTIFY_SOCKET.
class NotifySocket {
 public:
  NotifySocket() {
    path_ = testing::WriteTempFile("notify.sock", "");
    unlink(path_.c_str());
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    path_.copy(addr.sun_path, sizeof(addr.sun_path) - 1);
    ok_ = fd_ >= 0 && path_.size() < sizeof(addr.sun_path) &&
          bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) close(fd_);
    unlink(path_.c_str());
  }
  bool ok() const { return ok_; }
  const std::string& path() const { return path_; }

  // The next datagram within `timeout`, "" if none.
  std::string Next(std::chrono::milliseconds timeout) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return "";
    char buf[4096];
    const ssize_t n = recv(fd_, buf, sizeof(buf), 0);
    return n > 0 ? std::string(buf, static_cast<size_t>(n)) : "";
  }

  // Datagrams until one contains `what` (true) or `timeout` passes (false); all are kept in `seen`.
  bool WaitFor(const std::string& what, std::chrono::milliseconds timeout, std::vector<std::string>* seen) {
    const auto until = Clock::now() + timeout;
    while (Clock::now() < until) {
      const std::string m = Next(std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()));
      if (m.empty()) continue;
      seen->push_back(m);
      if (m.find(what) != std::string::npos) return true;
    }
    return false;
  }

  // WATCHDOG=1 messages received within `window`.
  int CountPings(std::chrono::milliseconds window) {
    int pings = 0;
    const auto until = Clock::now() + window;
    while (Clock::now() < until) {
      const std::string m = Next(std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()));
      if (m.find("WATCHDOG=1") != std::string::npos) ++pings;
    }
    return pings;
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool ok_ = false;
};

TEST(SystemdNotify, ReadyThenWatchdogPingsWhileServingThenStopping) {
  NotifySocket notify;
  ASSERT_TRUE(notify.ok()) << notify.path();
  // WatchdogSec=0.4s: a ping every 200 ms. The environment is curbd's (CurbdProcess inherits it).
  setenv("NOTIFY_SOCKET", notify.path().c_str(), 1);
  setenv("WATCHDOG_USEC", "400000", 1);
  auto server = testing::CurbdProcess::Start(kDomain);
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  ASSERT_TRUE(server.ok()) << server.status().ToString();

  std::vector<std::string> seen;
  ASSERT_TRUE(notify.WaitFor("READY=1", 60s, &seen)) << server->Log();
  EXPECT_NE(seen.back().find("STATUS=serving rule_based on domain 140"), std::string::npos) << seen.back();
  const int pings = notify.CountPings(2000ms);
  EXPECT_GE(pings, 7) << "expected one ping every 200 ms\n" << server->Log();
  EXPECT_LE(pings, 12) << server->Log();
  EXPECT_NE(server->Log().find("systemd watchdog on: a ping every 200 ms"), std::string::npos) << server->Log();

  // Frozen, curbd pings no more: systemd would kill and restart it after WatchdogSec.
  ASSERT_EQ(kill(server->pid(), SIGSTOP), 0);
  notify.CountPings(300ms);  // a ping already in flight
  EXPECT_EQ(notify.CountPings(1000ms), 0);
  ASSERT_EQ(kill(server->pid(), SIGCONT), 0);
  EXPECT_GE(notify.CountPings(1000ms), 3) << "pings resume when curbd runs again\n" << server->Log();

  ASSERT_EQ(kill(server->pid(), SIGTERM), 0);
  seen.clear();
  EXPECT_TRUE(notify.WaitFor("STOPPING=1", 10s, &seen)) << server->Log();
  EXPECT_EQ(server->Wait(10000ms), 0) << server->Log();
}

TEST(SystemdNotify, WithoutAWatchdogNoPings) {
  NotifySocket notify;
  ASSERT_TRUE(notify.ok());
  setenv("NOTIFY_SOCKET", notify.path().c_str(), 1);
  auto server = testing::CurbdProcess::Start(kDomain);
  unsetenv("NOTIFY_SOCKET");
  ASSERT_TRUE(server.ok());
  std::vector<std::string> seen;
  ASSERT_TRUE(notify.WaitFor("READY=1", 60s, &seen)) << server->Log();
  EXPECT_EQ(notify.CountPings(1000ms), 0);
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

}  // namespace
}  // namespace curb
