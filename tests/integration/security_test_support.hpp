// DDS Security test support: PKI, profile variants and readers, clients, probes, curbd, the Security fixture.
//
// DDS Security end to end (docs/security.md): curbd and its peers with the PKI of
// deploy/security/make-pki.sh (made into build/pki/ by every test here, idempotently) and the
// role profiles of config/fastdds_secure_loopback.xml. Real traffic on loopback and shared
// memory, DDS domains 170-179, one per test.
//
//   - the secure profile files equal the plain ones except for the security properties, and
//     have no plain profile to fall back to;
//   - a participant with a missing or invalid credential is not created (no silent plain DDS),
//     and curbd with one exits instead of serving;
//   - the planner is served (verdicts and masks equal the in-process oracle);
//   - the monitor reads masks, grids and health, and can create no writer at all;
//   - plain, intruder (foreign CA) and rogue (forged permissions) participants get nothing and
//     make curbd compute nothing;
//   - with security on, a scene's bytes never appear in UDP payloads on loopback (a raw
//     AF_PACKET capture on lo, filtered to the test's domain ports), nor do the topic names of
//     endpoint discovery; with it off they do;
//   - the cost of security: round trips and mask latency, security on vs off (printed).
#pragma once

#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <atomic>
#include <chrono>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "curb/client/client.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curbd_process.hpp"

namespace curb::security_test {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using msgs::Endpoint;
using testing::CurbdProcess;
using testing::SceneCase;

constexpr const char* kSecureLoopback = "config/fastdds_secure_loopback.xml";
constexpr const char* kSecureProduction = "config/fastdds_secure_production.xml";
constexpr const char* kCurbdRole = "curb_participant_curbd";
constexpr const char* kPlannerRole = "curb_participant_planner";
constexpr const char* kMonitorRole = "curb_participant_monitor";
inline const std::vector<std::string> kRoles = {"curbd", "planner", "monitor"};

inline const std::vector<Endpoint> kAllEndpoints = {Endpoint::kScene,         Endpoint::kDrivableArea,
                                                    Endpoint::kDrivableAreaGrid, Endpoint::kHealth,
                                                    Endpoint::kCheckRequest,  Endpoint::kCheckReply,
                                                    Endpoint::kGetAreaRequest, Endpoint::kGetAreaReply,
                                                    Endpoint::kDiagnostics};

std::string ReadText(const std::string& path);

// ---- the PKI --------------------------------------------------------------------------------

struct PkiState {
  bool openssl = false;
  bool made = false;
  std::string log;
};

// Runs deploy/security/make-pki.sh build/pki once per process, from the repository root (the
// secure profile's paths are relative to it; ctest runs the tests there, and so does this).
const PkiState& Pki();

#define CURB_REQUIRE_PKI()                                                                       \
  do {                                                                                           \
    if (!Pki().openssl) GTEST_SKIP() << "openssl is not installed (deploy/install-deps.sh installs it)"; \
    ASSERT_TRUE(Pki().made) << "deploy/security/make-pki.sh build/pki failed:\n" << Pki().log;   \
  } while (0)

// ---- profile variants -----------------------------------------------------------------------

// A new profile file holding only participant profile `profile` of `source` (plus its transports
// and endpoint QoS), renamed `new_name` (Fast DDS keeps profiles process-wide: a second profile of
// the same name would be ignored), with `replacements` applied inside it; `udp_only` leaves the
// UDPv4 transport alone (no shared memory, should the profile ever carry it again, so that user
// data crosses loopback as UDP where a capture sees it).
std::string VariantProfile(const std::string& source, const std::string& profile, const std::string& new_name,
                           const std::vector<std::pair<std::string, std::string>>& replacements, bool udp_only);

// ---- participants, clients, probes ------------------------------------------------------------

Result<std::unique_ptr<msgs::Participant>> MakeParticipant(int domain, const std::string& file,
                                                           const std::string& profile);

Result<std::unique_ptr<client::Client>> MakeClient(int domain, const std::string& file, const std::string& profile);

class CountingListener : public fdds::DataReaderListener {
 public:
  explicit CountingListener(std::function<int(fdds::DataReader*)> take) : take_(std::move(take)) {}
  void on_data_available(fdds::DataReader* reader) override { samples += take_(reader); }
  std::atomic<int> samples{0};

 private:
  std::function<int(fdds::DataReader*)> take_;
};

// Takes every sample of a reader as T; counts valid samples and rejected ones (both mean bytes
// arrived), calling `on` for the valid ones.
template <typename T>
std::function<int(fdds::DataReader*)> Taker(std::function<void(const T&)> on = {}) {
  return [on](fdds::DataReader* reader) {
    int n = 0;
    T data;
    fdds::SampleInfo info;
    msgs::SampleRejection rejection;
    for (;;) {
      const msgs::TakeResult r = msgs::TakeNextSample(reader, &data, &info, &rejection);
      if (r == msgs::TakeResult::kNone) break;
      if (r == msgs::TakeResult::kRejected || info.valid_data) {
        ++n;
        if (r == msgs::TakeResult::kSample && on) on(data);
      }
    }
    return n;
  };
}

// A participant with a reader on each of the given endpoints that its permissions let it create:
// an eavesdropper, or the read-only monitor.
class Probe {
 public:
  static Result<std::unique_ptr<Probe>> Create(int domain, const std::string& file, const std::string& profile,
                                               const std::vector<Endpoint>& endpoints);
  ~Probe();

  msgs::Participant& participant() { return *participant_; }
  bool HasReader(Endpoint e) const { return readers_.count(e) > 0; }
  /// Why the reader of `e` could not be created (OK when it was).
  Status Refused(Endpoint e) const;
  int Samples(Endpoint e) const;
  /// Writers ever matched by the reader of `e` (0 when there is no reader).
  int EverMatched(Endpoint e) const;
  std::string last_grid_frame_id();
  std::optional<ServiceHealth> last_health();

 private:
  Probe() = default;
  std::function<int(fdds::DataReader*)> TakerFor(Endpoint e);

  std::unique_ptr<msgs::Participant> participant_;
  std::map<Endpoint, fdds::DataReader*> readers_;
  std::map<Endpoint, std::unique_ptr<CountingListener>> listeners_;
  std::map<Endpoint, Status> refused_;
  std::mutex mu_;
  std::string grid_frame_id_;
  std::optional<ServiceHealth> health_;
};

// ---- scenes and the local oracle --------------------------------------------------------------

const std::vector<SceneCase>& Cases();

RuleBasedOracle LocalOracle();

// ---- curbd ------------------------------------------------------------------------------------

// curbd with security on (role curbd) or off (the plain loopback profile), health every 0.2 s.
Result<CurbdProcess> StartCurbd(int domain, bool secure, const std::string& profile_file = kSecureLoopback,
                                const std::string& participant_profile = kCurbdRole);

// The first health report stamped after `after_s` (system clock), within `timeout`.
std::optional<ServiceHealth> HealthAfter(client::Client& c, double after_s, std::chrono::milliseconds timeout = 5000ms);

double NowS();

// ---- the profile files ----------------------------------------------------------------------

std::string Print(const tinyxml2::XMLNode* node);

// <rtps> of a participant profile without its <propertiesPolicy>.
std::string RtpsWithoutProperties(const tinyxml2::XMLElement* participant);

struct ProfileFile {
  std::map<std::string, const tinyxml2::XMLElement*> participants;
  std::vector<std::string> others;  // transport descriptors and endpoint profiles, printed
};

ProfileFile ReadProfiles(tinyxml2::XMLDocument& doc, const std::string& path);

// ---- the roles against a secure curbd ------------------------------------------------------

class Security : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  // A secure curbd and an authorised planner connected to it.
  void StartSecure(int domain);
  // Planner traffic on every topic: checks, area requests, scenes (curbd answers with areas,
  // grids), while health flows. Returns the number of masks the planner received.
  int PlannerTraffic(int scenes);
  int domain_ = 0;
  std::optional<CurbdProcess> server_;
  std::unique_ptr<client::Client> planner_;
};

}  // namespace curb::security_test
