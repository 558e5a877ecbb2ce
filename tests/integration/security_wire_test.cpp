// DDS Security: encryption on the wire (a capture of lo, security off and on) and the cost of security.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <linux/filter.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "security_test_support.hpp"

namespace curb::security_test {
namespace {

// =============================================================================================
// Encryption on the wire
// =============================================================================================

// IPv4 UDP packets on `lo` whose source or destination port is in [lo_port, hi_port] (a
// classic BPF filter in the kernel), kept in memory. Needs CAP_NET_RAW.
class LoopbackCapture {
 public:
  static Result<std::unique_ptr<LoopbackCapture>> Start(std::uint16_t lo_port, std::uint16_t hi_port) {
    std::unique_ptr<LoopbackCapture> c(new LoopbackCapture());
    c->fd_ = socket(AF_PACKET, SOCK_DGRAM | SOCK_CLOEXEC, 0);  // protocol 0: nothing until bind
    if (c->fd_ < 0) return UnavailableError(std::string("AF_PACKET socket: ") + std::strerror(errno));
    // Offsets are from the IP header (SOCK_DGRAM strips the link header).
    struct sock_filter code[] = {
        BPF_STMT(BPF_LD | BPF_B | BPF_ABS, 0),                    // 0  A = version/IHL
        BPF_STMT(BPF_ALU | BPF_RSH | BPF_K, 4),                   // 1  A >>= 4
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, 4, 0, 12),            // 2  IPv4? else drop
        BPF_STMT(BPF_LD | BPF_B | BPF_ABS, 9),                    // 3  A = protocol
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, IPPROTO_UDP, 0, 10),  // 4  UDP? else drop
        BPF_STMT(BPF_LD | BPF_H | BPF_ABS, 6),                    // 5  A = flags/fragment offset
        BPF_JUMP(BPF_JMP | BPF_JSET | BPF_K, 0x1fff, 8, 0),       // 6  a later fragment: drop
        BPF_STMT(BPF_LDX | BPF_B | BPF_MSH, 0),                   // 7  X = IP header length
        BPF_STMT(BPF_LD | BPF_H | BPF_IND, 0),                    // 8  A = source port
        BPF_JUMP(BPF_JMP | BPF_JGE | BPF_K, lo_port, 0, 1),       // 9  >= lo? else test dst
        BPF_JUMP(BPF_JMP | BPF_JGT | BPF_K, hi_port, 0, 3),       // 10 <= hi: accept
        BPF_STMT(BPF_LD | BPF_H | BPF_IND, 2),                    // 11 A = destination port
        BPF_JUMP(BPF_JMP | BPF_JGE | BPF_K, lo_port, 0, 2),       // 12 >= lo? else drop
        BPF_JUMP(BPF_JMP | BPF_JGT | BPF_K, hi_port, 1, 0),       // 13 > hi: drop, else accept
        BPF_STMT(BPF_RET | BPF_K, 262144),                        // 14 accept
        BPF_STMT(BPF_RET | BPF_K, 0),                             // 15 drop
    };
    struct sock_fprog prog = {static_cast<unsigned short>(sizeof(code) / sizeof(code[0])), code};
    if (setsockopt(c->fd_, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof(prog)) != 0) {
      return UnavailableError(std::string("SO_ATTACH_FILTER: ") + std::strerror(errno));
    }
    const int rcvbuf = 32 << 20;
    if (setsockopt(c->fd_, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof(rcvbuf)) != 0) {
      setsockopt(c->fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
    }
    sockaddr_ll addr{};
    addr.sll_family = AF_PACKET;
    addr.sll_protocol = htons(ETH_P_IP);
    addr.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    if (addr.sll_ifindex == 0) return UnavailableError("no interface lo");
    if (bind(c->fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
      return UnavailableError(std::string("bind to lo: ") + std::strerror(errno));
    }
    c->thread_ = std::thread([p = c.get()] { p->Loop(); });
    return c;
  }
  ~LoopbackCapture() {
    Stop();
    if (fd_ >= 0) close(fd_);
  }
  void Stop() {
    if (stop_.exchange(true)) return;
    if (thread_.joinable()) thread_.join();
    tpacket_stats stats{};
    socklen_t len = sizeof(stats);
    if (getsockopt(fd_, SOL_PACKET, PACKET_STATISTICS, &stats, &len) == 0) drops_ = stats.tp_drops;
  }
  size_t packets() const { return payloads_.size(); }
  size_t payload_bytes() const {
    size_t n = 0;
    for (const auto& p : payloads_) n += p.size();
    return n;
  }
  unsigned drops() const { return drops_; }
  /// Printable text around each occurrence of `pattern` (debugging aid).
  std::string Context(const std::string& pattern, size_t around) const {
    std::string out;
    for (const auto& p : payloads_) {
      auto it = std::search(p.begin(), p.end(), pattern.begin(), pattern.end());
      if (it == p.end()) continue;
      const size_t at = static_cast<size_t>(it - p.begin());
      const size_t from = at > around ? at - around : 0;
      const size_t to = std::min(p.size(), at + pattern.size() + around);
      for (size_t i = from; i < to; ++i) out += std::isprint(p[i]) ? static_cast<char>(p[i]) : '.';
      out += "\n";
    }
    return out;
  }
  /// Packets whose UDP payload contains `pattern` (and not `unless`, when given).
  int Count(const std::string& pattern, const std::string& unless = "") const {
    int n = 0;
    for (const auto& p : payloads_) {
      if (std::search(p.begin(), p.end(), pattern.begin(), pattern.end()) == p.end()) continue;
      if (!unless.empty() && std::search(p.begin(), p.end(), unless.begin(), unless.end()) != p.end()) continue;
      ++n;
    }
    return n;
  }

 private:
  LoopbackCapture() = default;
  void Loop() {
    std::vector<std::uint8_t> buf(1 << 17);
    while (!stop_.load()) {
      pollfd pfd{fd_, POLLIN, 0};
      if (poll(&pfd, 1, 50) <= 0) continue;
      sockaddr_ll from{};
      socklen_t fromlen = sizeof(from);
      const ssize_t n = recvfrom(fd_, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &fromlen);
      if (n <= 0) continue;
      if (from.sll_pkttype == PACKET_OUTGOING) continue;  // each loopback packet is seen twice
      const size_t ihl = static_cast<size_t>(buf[0] & 0x0f) * 4;
      if (static_cast<size_t>(n) < ihl + 8) continue;
      payloads_.emplace_back(buf.begin() + static_cast<std::ptrdiff_t>(ihl + 8), buf.begin() + n);
    }
  }
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::vector<std::vector<std::uint8_t>> payloads_;
  unsigned drops_ = 0;
};

struct WireRun {
  size_t packets = 0;
  size_t payload_bytes = 0;
  unsigned drops = 0;
  int with_frame_id = 0;    // packets carrying the scene's frame_id
  // Packets naming rt/curb/scene outside a permissions document: endpoint discovery (SEDP).
  // (The authentication handshake carries each side's signed permissions document, which names
  // the topics, in the clear, as DDS Security specifies: permissions are public, not secret.)
  int with_topic_name = 0;
  int handshakes_with_permissions = 0;  // packets carrying a permissions document
  bool served = false;      // the client got its check, its area and its mask
};

// One curbd (secure or plain), one client whose user data must cross loopback as UDP (no shared
// memory, which a capture would not see), a scene with a distinctive frame_id checked, asked for and published, while `lo` is
// captured on the domain's ports (7400 + 250 * domain + 0..249).
WireRun RunOnTheWire(int domain, bool secure, const std::string& frame_id) {
  WireRun run;
  const auto port = static_cast<std::uint16_t>(7400 + 250 * domain);
  auto capture = LoopbackCapture::Start(port, static_cast<std::uint16_t>(port + 249));
  if (!capture.ok()) {
    ADD_FAILURE() << capture.status().ToString();
    return run;
  }
  auto server = StartCurbd(domain, secure);
  if (!server.ok()) {
    ADD_FAILURE() << server.status().ToString();
    return run;
  }
  const std::string name = secure ? "curb_test_planner_udp" : "curb_test_plain_udp";
  const std::string file = secure ? VariantProfile(kSecureLoopback, kPlannerRole, name, {}, true)
                                  : VariantProfile(testing::LoopbackProfile(), "curb_participant", name, {}, true);
  {
    auto c = MakeClient(domain, file, name);
    if (!c.ok()) {
      ADD_FAILURE() << c.status().ToString();
      return run;
    }
    client::Client& client = **c;
    const Status st = client.WaitForServer(20s);
    EXPECT_TRUE(st.ok()) << st.ToString() << server->Log();
    Scene scene = Cases()[0].scene;
    scene.frame_id = frame_id;
    auto reply = client.Check(scene, Cases()[0].candidates, 2s);
    auto area = client.GetDrivableArea(scene, 2s);
    std::atomic<int> masks{0};
    std::string mask_frame;
    std::mutex mu;
    auto sub = client.SubscribeDrivableArea([&](const DrivableMask& m) {
      std::lock_guard<std::mutex> lock(mu);
      mask_frame = m.frame_id;
      ++masks;
    });
    EXPECT_TRUE(client.PublishScene(scene).ok());
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (masks.load() == 0 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
    std::lock_guard<std::mutex> lock(mu);
    run.served = reply.ok() && area.ok() && area->frame_id == frame_id && masks.load() > 0 && mask_frame == frame_id;
    EXPECT_TRUE(run.served) << "check: " << reply.status().ToString() << ", area: " << area.status().ToString()
                            << ", masks " << masks.load() << "\n"
                            << server->Log();
    if (sub.ok()) client.Unsubscribe(*sub);
  }
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
  (*capture)->Stop();
  run.packets = (*capture)->packets();
  run.payload_bytes = (*capture)->payload_bytes();
  run.drops = (*capture)->drops();
  run.with_frame_id = (*capture)->Count(frame_id);
  run.with_topic_name = (*capture)->Count("rt/curb/scene", "</permissions>");
  run.handshakes_with_permissions = (*capture)->Count("</permissions>");
  if (std::getenv("CURB_SECURITY_TEST_DUMP")) std::printf("%s\n", (*capture)->Context("rt/curb/scene", 300).c_str());
  return run;
}

TEST(SecurityOnTheWire, EncryptionHidesTheSceneAndTheTopicsFromLoopback) {
  CURB_REQUIRE_PKI();
  ASSERT_GE(Cases().size(), 1u);
  {
    const int fd = socket(AF_PACKET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd < 0) GTEST_SKIP() << "no packet capture here (AF_PACKET needs CAP_NET_RAW): " << std::strerror(errno);
    close(fd);
  }
  const std::string frame_id = "CURB-SECRET-FRAME-" + std::to_string(getpid()) + "-7f3a9c";
  // Security off first: the capture must see the scene, or the secure run would prove nothing.
  const WireRun plain = RunOnTheWire(175, false, frame_id);
  const WireRun secure = RunOnTheWire(174, true, frame_id);
  for (const auto& [label, r] : {std::pair<const char*, const WireRun&>{"plain", plain}, {"secure", secure}}) {
    std::printf("[wire] %-6s: %zu UDP packets, %zu payload bytes, %d with the frame_id, %d naming rt/curb/scene "
                "outside a permissions document, %d carrying a permissions document, %u dropped\n",
                label, r.packets, r.payload_bytes, r.with_frame_id, r.with_topic_name, r.handshakes_with_permissions,
                r.drops);
  }
  ASSERT_TRUE(plain.served);
  ASSERT_TRUE(secure.served);
  EXPECT_EQ(plain.drops, 0u);
  EXPECT_EQ(secure.drops, 0u);
  // Off: the scene (request, scene sample) and curbd's answers (area, mask, grid) carry it.
  EXPECT_GE(plain.with_frame_id, 3);
  EXPECT_GE(plain.with_topic_name, 1);
  EXPECT_EQ(plain.handshakes_with_permissions, 0);
  // On: the same exchange crossed loopback as UDP (user data included, see the payload bytes),
  // and neither the scene nor the endpoint discovery is readable; only the authentication
  // handshake shows the (signed, public) permissions documents.
  EXPECT_GT(secure.payload_bytes, 100000u) << "the secure run's user data did not cross loopback as UDP";
  EXPECT_EQ(secure.with_frame_id, 0);
  EXPECT_EQ(secure.with_topic_name, 0);
  EXPECT_GE(secure.handshakes_with_permissions, 2);
}

// =============================================================================================
// The cost of security
// =============================================================================================

struct Percentiles {
  double p50 = 0, p90 = 0, p99 = 0, mean = 0;
  size_t n = 0;
};
Percentiles Summarize(std::vector<double> v_ms) {
  Percentiles p;
  if (v_ms.empty()) return p;
  std::sort(v_ms.begin(), v_ms.end());
  auto at = [&](double q) { return v_ms[std::min(v_ms.size() - 1, static_cast<size_t>(q * (v_ms.size() - 1) + 0.5))]; };
  p.p50 = at(0.5);
  p.p90 = at(0.9);
  p.p99 = at(0.99);
  double s = 0;
  for (double x : v_ms) s += x;
  p.mean = s / static_cast<double>(v_ms.size());
  p.n = v_ms.size();
  return p;
}

TEST(SecurityCost, RoundTripAndMaskLatencyOnAndOff) {
  CURB_REQUIRE_PKI();
  ASSERT_GE(Cases().size(), 10u);
  struct Mode {
    const char* label;
    int domain;
    bool secure;
    std::optional<CurbdProcess> server;
    std::unique_ptr<client::Client> client;
    std::vector<double> check_ms, transport_ms, area_ms, mask_ms;
    double connect_ms = 0;
  };
  Mode modes[2] = {{"off", 176, false, {}, {}, {}, {}, {}, {}, 0}, {"on", 177, true, {}, {}, {}, {}, {}, {}, 0}};
  for (Mode& m : modes) {
    auto p = StartCurbd(m.domain, m.secure);
    ASSERT_TRUE(p.ok());
    m.server.emplace(std::move(p).value());
    auto c = m.secure ? MakeClient(m.domain, kSecureLoopback, kPlannerRole)
                      : MakeClient(m.domain, testing::LoopbackProfile(), "curb_participant");
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    m.client = std::move(c).value();
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(m.client->WaitForServer(20s).ok()) << m.server->Log();
    m.connect_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  const int kRounds = 10;
  const int kChecksPerRound = 40;
  const int kMasksPerRound = 10;
  for (int round = 0; round < kRounds + 1; ++round) {  // round 0 warms up, not counted
    for (Mode& m : modes) {
      for (int i = 0; i < kChecksPerRound; ++i) {
        const auto& c = Cases()[static_cast<size_t>(i) % 10];
        auto r = m.client->Check(c.scene, c.candidates, 2s);
        ASSERT_TRUE(r.ok()) << r.status().ToString();
        if (round == 0) continue;
        m.check_ms.push_back(r->round_trip_s * 1e3);
        m.transport_ms.push_back((r->round_trip_s - r->compute_time_s - r->queue_time_s) * 1e3);
        const auto t0 = std::chrono::steady_clock::now();
        auto a = m.client->GetDrivableArea(c.scene, 2s);
        ASSERT_TRUE(a.ok()) << a.status().ToString();
        m.area_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }
      std::mutex mu;
      std::condition_variable cv;
      int got = 0;
      std::chrono::steady_clock::time_point arrived;
      auto sub = m.client->SubscribeDrivableArea([&](const DrivableMask&) {
        std::lock_guard<std::mutex> lock(mu);
        arrived = std::chrono::steady_clock::now();
        ++got;
        cv.notify_all();
      });
      ASSERT_TRUE(sub.ok());
      for (int i = 0; i < kMasksPerRound; ++i) {
        Scene scene = Cases()[static_cast<size_t>(i)].scene;
        scene.stamp_s += 1000.0 * round + i;  // a new scene every time
        std::unique_lock<std::mutex> lock(mu);
        const int want = got + 1;
        lock.unlock();
        const auto t0 = std::chrono::steady_clock::now();
        ASSERT_TRUE(m.client->PublishScene(scene).ok());
        lock.lock();
        ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return got >= want; })) << m.label;
        if (round > 0) m.mask_ms.push_back(std::chrono::duration<double, std::milli>(arrived - t0).count());
      }
      m.client->Unsubscribe(*sub);
    }
  }
  const std::string profile = "config/fastdds_loopback.xml vs " + std::string(kSecureLoopback);
  std::printf("[security cost] %s, rule_based, 2 cores; ms\n", profile.c_str());
  std::printf("[security cost] %-44s %-8s %6s %8s %8s %8s %8s\n", "measure", "security", "n", "p50", "p90", "p99",
              "mean");
  auto line = [](const char* what, const char* label, const Percentiles& p) {
    std::printf("[security cost] %-44s %-8s %6zu %8.3f %8.3f %8.3f %8.3f\n", what, label, p.n, p.p50, p.p90, p.p99,
                p.mean);
  };
  for (Mode& m : modes) line("check_trajectories 91 candidates round trip", m.label, Summarize(m.check_ms));
  for (Mode& m : modes) line("  of which transport (minus queue+compute)", m.label, Summarize(m.transport_ms));
  for (Mode& m : modes) line("get_drivable_area round trip", m.label, Summarize(m.area_ms));
  for (Mode& m : modes) line("scene published -> mask received", m.label, Summarize(m.mask_ms));
  for (Mode& m : modes) {
    std::printf("[security cost] %-44s %-8s %6d %8.1f\n", "Client::Create -> WaitForServer OK (once)", m.label, 1,
                m.connect_ms);
  }
  const double ratio = Summarize(modes[1].check_ms).p50 / std::max(1e-9, Summarize(modes[0].check_ms).p50);
  std::printf("[security cost] check p50 on/off = %.2f\n", ratio);
  RecordProperty("check_p50_ms_off", std::to_string(Summarize(modes[0].check_ms).p50));
  RecordProperty("check_p50_ms_on", std::to_string(Summarize(modes[1].check_ms).p50));
  RecordProperty("mask_p50_ms_off", std::to_string(Summarize(modes[0].mask_ms).p50));
  RecordProperty("mask_p50_ms_on", std::to_string(Summarize(modes[1].mask_ms).p50));
  for (Mode& m : modes) {
    m.client.reset();
    EXPECT_EQ(m.server->Stop(SIGTERM), 0) << m.server->Log();
  }
}

}  // namespace
}  // namespace curb::security_test
