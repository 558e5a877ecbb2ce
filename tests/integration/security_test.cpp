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
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/filter.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "curb/client/client.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/diagnostics.hpp"
#include "curb/msgs/participant.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curb_msgs/srv/GetDrivableAreaPubSubTypes.h"
#include "curbd_process.hpp"

namespace curb {
namespace {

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
const std::vector<std::string> kRoles = {"curbd", "planner", "monitor"};

const std::vector<Endpoint> kAllEndpoints = {Endpoint::kScene,         Endpoint::kDrivableArea,
                                             Endpoint::kDrivableAreaGrid, Endpoint::kHealth,
                                             Endpoint::kCheckRequest,  Endpoint::kCheckReply,
                                             Endpoint::kGetAreaRequest, Endpoint::kGetAreaReply,
                                             Endpoint::kDiagnostics};

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---- the PKI --------------------------------------------------------------------------------

struct PkiState {
  bool openssl = false;
  bool made = false;
  std::string log;
};

// Runs deploy/security/make-pki.sh build/pki once per process, from the repository root (the
// secure profile's paths are relative to it; ctest runs the tests there, and so does this).
const PkiState& Pki() {
  static const PkiState state = [] {
    PkiState s;
    if (chdir(CURB_SOURCE_DIR) != 0) {
      s.log = std::string("cannot chdir to ") + CURB_SOURCE_DIR;
      return s;
    }
    s.openssl = std::system("command -v openssl >/dev/null 2>&1") == 0;
    if (!s.openssl) return s;
    const std::string log = testing::WriteTempFile("make_pki.log", "");
    const int rc = std::system(("deploy/security/make-pki.sh build/pki >" + log + " 2>&1").c_str());
    s.made = rc == 0;
    s.log = ReadText(log);
    return s;
  }();
  return state;
}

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
                           const std::vector<std::pair<std::string, std::string>>& replacements, bool udp_only) {
  std::string text = ReadText(source);
  std::string kept;
  const std::string open = "<participant profile_name=\"";
  const std::string close = "</participant>";
  size_t pos = 0;
  std::string out;
  for (;;) {
    const size_t begin = text.find(open, pos);
    if (begin == std::string::npos) {
      out += text.substr(pos);
      break;
    }
    const size_t end = text.find(close, begin);
    if (end == std::string::npos) break;
    out += text.substr(pos, begin - pos);
    std::string block = text.substr(begin, end + close.size() - begin);
    if (block.rfind(open + profile + "\"", 0) == 0) {
      block.replace(0, (open + profile + "\"").size(), open + new_name + "\"");
      for (const auto& [from, to] : replacements) {
        for (size_t at = block.find(from); at != std::string::npos; at = block.find(from, at + to.size())) {
          block.replace(at, from.size(), to);
        }
      }
      if (udp_only) {
        const size_t a = block.find("<userTransports>");
        const size_t b = block.find("</userTransports>");
        if (a != std::string::npos && b != std::string::npos) {
          block.replace(a, b - a, "<userTransports>\n          <transport_id>curb_loopback_udp</transport_id>\n        ");
        }
      }
      kept = block;
      out += block;
    }
    pos = end + close.size();
  }
  EXPECT_FALSE(kept.empty()) << source << " has no participant profile " << profile;
  return testing::WriteTempFile(new_name + ".xml", out);
}

// ---- participants, clients, probes ------------------------------------------------------------

Result<std::unique_ptr<msgs::Participant>> MakeParticipant(int domain, const std::string& file,
                                                           const std::string& profile) {
  msgs::ParticipantOptions o;
  o.domain_id = domain;
  o.profile_file = file;
  o.participant_profile = profile;
  o.name = "security_test_" + profile;
  return msgs::Participant::Create(o);
}

Result<std::unique_ptr<client::Client>> MakeClient(int domain, const std::string& file, const std::string& profile) {
  client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = file;
  o.participant_profile = profile;
  o.name = "security_test_" + profile;
  return client::Client::Create(o);
}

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
                                               const std::vector<Endpoint>& endpoints) {
    std::unique_ptr<Probe> p(new Probe());
    CURB_ASSIGN_OR_RETURN(p->participant_, MakeParticipant(domain, file, profile));
    for (Endpoint e : endpoints) {
      auto listener = std::make_unique<CountingListener>(p->TakerFor(e));
      auto reader = p->participant_->CreateReader(e, listener.get());
      if (!reader.ok()) {
        p->refused_[e] = reader.status();
        continue;
      }
      p->readers_[e] = *reader;
      p->listeners_[e] = std::move(listener);
    }
    return p;
  }
  ~Probe() {
    for (auto& [e, r] : readers_) participant_->Delete(r);
    readers_.clear();
    listeners_.clear();
  }

  msgs::Participant& participant() { return *participant_; }
  bool HasReader(Endpoint e) const { return readers_.count(e) > 0; }
  /// Why the reader of `e` could not be created (OK when it was).
  Status Refused(Endpoint e) const {
    auto it = refused_.find(e);
    return it == refused_.end() ? Status::Ok() : it->second;
  }
  int Samples(Endpoint e) const {
    auto it = listeners_.find(e);
    return it == listeners_.end() ? 0 : it->second->samples.load();
  }
  /// Writers ever matched by the reader of `e` (0 when there is no reader).
  int EverMatched(Endpoint e) const {
    auto it = readers_.find(e);
    if (it == readers_.end()) return 0;
    fdds::SubscriptionMatchedStatus s;
    it->second->get_subscription_matched_status(s);
    return s.total_count;
  }
  std::string last_grid_frame_id() {
    std::lock_guard<std::mutex> lock(mu_);
    return grid_frame_id_;
  }
  std::optional<ServiceHealth> last_health() {
    std::lock_guard<std::mutex> lock(mu_);
    return health_;
  }

 private:
  Probe() = default;
  std::function<int(fdds::DataReader*)> TakerFor(Endpoint e) {
    switch (e) {
      case Endpoint::kScene:
        return Taker<msgs::wire::Scene>();
      case Endpoint::kDrivableArea:
        return Taker<msgs::wire::DrivableArea>();
      case Endpoint::kDrivableAreaGrid:
        return Taker<msgs::wire::OccupancyGrid>([this](const msgs::wire::OccupancyGrid& g) {
          std::lock_guard<std::mutex> lock(mu_);
          grid_frame_id_ = g.header().frame_id();
        });
      case Endpoint::kHealth:
        return Taker<msgs::wire::Health>([this](const msgs::wire::Health& h) {
          ServiceHealth out;
          if (!msgs::FromWire(h, msgs::WireLimits{}, "health", &out).ok()) return;
          std::lock_guard<std::mutex> lock(mu_);
          health_ = out;
        });
      case Endpoint::kCheckRequest:
        return Taker<curb_msgs::srv::dds_::CheckTrajectories_Request_>();
      case Endpoint::kCheckReply:
        return Taker<curb_msgs::srv::dds_::CheckTrajectories_Response_>();
      case Endpoint::kGetAreaRequest:
        return Taker<curb_msgs::srv::dds_::GetDrivableArea_Request_>();
      case Endpoint::kGetAreaReply:
        return Taker<curb_msgs::srv::dds_::GetDrivableArea_Response_>();
      case Endpoint::kDiagnostics:
        return Taker<msgs::wire::DiagnosticArray>();
    }
    return {};
  }

  std::unique_ptr<msgs::Participant> participant_;
  std::map<Endpoint, fdds::DataReader*> readers_;
  std::map<Endpoint, std::unique_ptr<CountingListener>> listeners_;
  std::map<Endpoint, Status> refused_;
  std::mutex mu_;
  std::string grid_frame_id_;
  std::optional<ServiceHealth> health_;
};

// ---- scenes and the local oracle --------------------------------------------------------------

const std::vector<SceneCase>& Cases() {
  static const std::vector<SceneCase> cases = [] {
    auto c = testing::LoadSceneCases(24);
    EXPECT_TRUE(c.ok()) << c.status().ToString();
    return c.ok() ? std::move(c).value() : std::vector<SceneCase>{};
  }();
  return cases;
}

RuleBasedOracle LocalOracle() {
  auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  EXPECT_TRUE(cfg.ok()) << cfg.status().ToString();
  auto o = RuleBasedOracle::Create(*cfg);
  EXPECT_TRUE(o.ok());
  return std::move(o).value();
}

// ---- curbd ------------------------------------------------------------------------------------

// curbd with security on (role curbd) or off (the plain loopback profile), health every 0.2 s.
Result<CurbdProcess> StartCurbd(int domain, bool secure, const std::string& profile_file = kSecureLoopback,
                                const std::string& participant_profile = kCurbdRole) {
  std::map<std::string, std::string> overrides = {{"health_period_s", "0.2"}};
  if (secure) overrides["participant_profile"] = participant_profile;
  const std::string config = testing::WriteTempFile("curbd_security.yaml", testing::CurbdConfigWith(overrides));
  std::vector<std::string> extra = {"--log-level", "debug"};
  if (secure) extra.insert(extra.end(), {"--profile", profile_file});
  return CurbdProcess::Start(domain, config, extra);
}

// The first health report stamped after `after_s` (system clock), within `timeout`.
std::optional<ServiceHealth> HealthAfter(client::Client& c, double after_s, std::chrono::milliseconds timeout = 5000ms) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    auto h = c.GetHealth(1s);
    if (h.ok() && h->stamp_s > after_s) return *h;
    std::this_thread::sleep_for(50ms);
  }
  return std::nullopt;
}

double NowS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// =============================================================================================
// The profile files
// =============================================================================================

std::string Print(const tinyxml2::XMLNode* node) {
  tinyxml2::XMLPrinter p(nullptr, true);
  node->Accept(&p);
  return p.CStr();
}

// <rtps> of a participant profile without its <propertiesPolicy>.
std::string RtpsWithoutProperties(const tinyxml2::XMLElement* participant) {
  std::string out;
  const tinyxml2::XMLElement* rtps = participant->FirstChildElement("rtps");
  if (rtps == nullptr) return "(no rtps)";
  for (const tinyxml2::XMLNode* n = rtps->FirstChild(); n != nullptr; n = n->NextSibling()) {
    const tinyxml2::XMLElement* e = n->ToElement();
    if (e != nullptr && std::string(e->Name()) == "propertiesPolicy") continue;
    out += Print(n);
  }
  return out;
}

struct ProfileFile {
  std::map<std::string, const tinyxml2::XMLElement*> participants;
  std::vector<std::string> others;  // transport descriptors and endpoint profiles, printed
};

ProfileFile ReadProfiles(tinyxml2::XMLDocument& doc, const std::string& path) {
  ProfileFile f;
  EXPECT_EQ(doc.LoadFile(path.c_str()), tinyxml2::XML_SUCCESS) << path;
  const tinyxml2::XMLElement* profiles =
      doc.FirstChildElement("dds") ? doc.FirstChildElement("dds")->FirstChildElement("profiles") : nullptr;
  if (profiles == nullptr) {
    ADD_FAILURE() << path << ": no <dds><profiles>";
    return f;
  }
  for (const tinyxml2::XMLElement* e = profiles->FirstChildElement(); e != nullptr; e = e->NextSiblingElement()) {
    if (std::string(e->Name()) == "participant") {
      f.participants[e->Attribute("profile_name") ? e->Attribute("profile_name") : ""] = e;
    } else {
      f.others.push_back(Print(e));
    }
  }
  return f;
}

TEST(SecureProfiles, EqualThePlainOnesPlusSecurityAndHaveNoPlainProfile) {
  struct Pair {
    std::string plain, secure, pki;
  };
  for (const Pair& pair : {Pair{"config/fastdds_loopback.xml", kSecureLoopback, "file://build/pki/"},
                           Pair{"config/fastdds_production.xml", kSecureProduction, "file:///etc/curb/pki/"}}) {
    SCOPED_TRACE(pair.secure);
    tinyxml2::XMLDocument plain_doc, secure_doc;
    const std::string src = CURB_SOURCE_DIR;
    ProfileFile plain = ReadProfiles(plain_doc, src + "/" + pair.plain);
    ProfileFile secure = ReadProfiles(secure_doc, src + "/" + pair.secure);
    ASSERT_EQ(plain.participants.count("curb_participant"), 1u);
    // Transports and every endpoint QoS profile: identical, in the same order.
    EXPECT_EQ(secure.others, plain.others) << "rerun deploy/security/make-secure-profiles.sh";
    // Exactly the three roles: no "curb_participant" that a process could fall back to.
    std::vector<std::string> names;
    for (const auto& [name, e] : secure.participants) names.push_back(name);
    EXPECT_EQ(names, (std::vector<std::string>{kCurbdRole, kMonitorRole, kPlannerRole}));
    const std::string plain_rtps = RtpsWithoutProperties(plain.participants["curb_participant"]);
    for (const std::string& role : kRoles) {
      SCOPED_TRACE(role);
      auto it = secure.participants.find("curb_participant_" + role);
      ASSERT_NE(it, secure.participants.end());
      EXPECT_EQ(RtpsWithoutProperties(it->second), plain_rtps) << "rerun deploy/security/make-secure-profiles.sh";
      std::map<std::string, std::string> props;
      const tinyxml2::XMLElement* list = it->second->FirstChildElement("rtps")
                                             ->FirstChildElement("propertiesPolicy")
                                             ->FirstChildElement("properties");
      ASSERT_NE(list, nullptr);
      for (const tinyxml2::XMLElement* p = list->FirstChildElement("property"); p != nullptr;
           p = p->NextSiblingElement("property")) {
        props[p->FirstChildElement("name")->GetText()] = p->FirstChildElement("value")->GetText();
      }
      const std::map<std::string, std::string> expected = {
          {"dds.sec.auth.plugin", "builtin.PKI-DH"},
          {"dds.sec.auth.builtin.PKI-DH.identity_ca", pair.pki + "identity_ca.pem"},
          {"dds.sec.auth.builtin.PKI-DH.identity_certificate", pair.pki + role + "/cert.pem"},
          {"dds.sec.auth.builtin.PKI-DH.private_key", pair.pki + role + "/key.pem"},
          {"dds.sec.access.plugin", "builtin.Access-Permissions"},
          {"dds.sec.access.builtin.Access-Permissions.permissions_ca", pair.pki + "permissions_ca.pem"},
          {"dds.sec.access.builtin.Access-Permissions.governance", pair.pki + "governance.p7s"},
          {"dds.sec.access.builtin.Access-Permissions.permissions", pair.pki + role + "/permissions.p7s"},
          {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
      };
      EXPECT_EQ(props, expected);
    }
  }
}

TEST(SecureProfiles, MakePkiWritesEveryFileTheLoopbackProfileNamesAndIsIdempotent) {
  CURB_REQUIRE_PKI();
  tinyxml2::XMLDocument doc;
  ProfileFile f = ReadProfiles(doc, std::string(CURB_SOURCE_DIR) + "/" + kSecureLoopback);
  int files = 0;
  for (const auto& [name, e] : f.participants) {
    const tinyxml2::XMLElement* list =
        e->FirstChildElement("rtps")->FirstChildElement("propertiesPolicy")->FirstChildElement("properties");
    for (const tinyxml2::XMLElement* p = list->FirstChildElement("property"); p != nullptr;
         p = p->NextSiblingElement("property")) {
      const std::string value = p->FirstChildElement("value")->GetText();
      if (value.rfind("file://", 0) != 0) continue;
      EXPECT_TRUE(std::ifstream(value.substr(7)).good()) << name << ": " << value;
      ++files;
    }
  }
  EXPECT_EQ(files, 3 * 6);
  // A second run changes nothing.
  const std::string before = ReadText("build/pki/planner/cert.pem");
  const std::string log = testing::WriteTempFile("make_pki_again.log", "");
  ASSERT_EQ(std::system(("deploy/security/make-pki.sh build/pki >" + log + " 2>&1").c_str()), 0) << ReadText(log);
  EXPECT_NE(ReadText(log).find("up to date"), std::string::npos) << ReadText(log);
  EXPECT_EQ(ReadText("build/pki/planner/cert.pem"), before);
  // The documents are signed by the permissions CA and the identities by the identity CA
  // (two different CAs), as openssl itself verifies them.
  for (const std::string& role : kRoles) {
    EXPECT_EQ(std::system(("openssl verify -CAfile build/pki/identity_ca.pem build/pki/" + role +
                           "/cert.pem >/dev/null 2>&1").c_str()),
              0)
        << role;
    EXPECT_NE(std::system(("openssl verify -CAfile build/pki/permissions_ca.pem build/pki/" + role +
                           "/cert.pem >/dev/null 2>&1").c_str()),
              0)
        << role << ": the permissions CA must not be the identity CA";
    EXPECT_EQ(std::system(("openssl smime -verify -in build/pki/" + role +
                           "/permissions.p7s -CAfile build/pki/permissions_ca.pem -out /dev/null >/dev/null 2>&1")
                              .c_str()),
              0)
        << role;
  }
}

TEST(SecureProfiles, NoRoleSelectedIsAnErrorNotPlainDds) {
  CURB_REQUIRE_PKI();
  // The default participant profile name does not exist in the secure files.
  auto p = MakeParticipant(178, kSecureLoopback, "curb_participant");
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(p.status().message().find("curb_participant"), std::string::npos) << p.status().ToString();
  auto c = MakeClient(178, kSecureLoopback, "curb_participant");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
  // ... and every role profile does create a participant (the control for the test below).
  for (const std::string& role : kRoles) {
    auto ok = MakeParticipant(178, kSecureLoopback, "curb_participant_" + role);
    EXPECT_TRUE(ok.ok()) << role << ": " << ok.status().ToString();
  }
}

TEST(SecureProfiles, AMissingOrInvalidCredentialFailsParticipantCreation) {
  CURB_REQUIRE_PKI();
  const std::string junk = testing::WriteTempFile("junk_cert.pem", "-----BEGIN CERTIFICATE-----\nnot a certificate\n");
  const std::string pki = "file://build/pki/";
  struct Bad {
    std::string name;
    std::vector<std::pair<std::string, std::string>> replace;
  };
  const std::vector<Bad> cases = {
      {"missing_certificate", {{pki + "planner/cert.pem", pki + "planner/does_not_exist.pem"}}},
      {"garbage_certificate", {{pki + "planner/cert.pem", "file://" + junk}}},
      {"certificate_of_another_ca",
       {{pki + "planner/cert.pem", pki + "intruder/planner/cert.pem"},
        {pki + "planner/key.pem", pki + "intruder/planner/key.pem"}}},
      {"key_of_another_identity", {{pki + "planner/key.pem", pki + "monitor/key.pem"}}},
      {"missing_key", {{pki + "planner/key.pem", pki + "planner/no_key.pem"}}},
      {"missing_identity_ca", {{pki + "identity_ca.pem", pki + "no_ca.pem"}}},
      {"permissions_of_another_identity", {{pki + "planner/permissions.p7s", pki + "monitor/permissions.p7s"}}},
      {"permissions_signed_by_another_ca",
       {{pki + "planner/permissions.p7s", pki + "intruder/planner/permissions.p7s"}}},
      {"unsigned_permissions", {{pki + "planner/permissions.p7s", pki + "planner/permissions.xml"}}},
      {"governance_signed_by_another_ca", {{pki + "governance.p7s", pki + "intruder/governance.p7s"}}},
      {"unsigned_governance", {{pki + "governance.p7s", pki + "governance.xml"}}},
      {"missing_permissions_ca", {{pki + "permissions_ca.pem", pki + "no_permissions_ca.pem"}}},
  };
  for (const Bad& bad : cases) {
    const std::string name = "curb_test_bad_" + bad.name;
    const std::string file = VariantProfile(kSecureLoopback, kPlannerRole, name, bad.replace, false);
    auto p = MakeParticipant(178, file, name);
    EXPECT_FALSE(p.ok()) << bad.name << ": a participant was created";
    if (!p.ok()) {
      EXPECT_EQ(p.status().code(), StatusCode::kUnavailable) << bad.name << ": " << p.status().ToString();
    }
    auto c = MakeClient(178, file, name);
    EXPECT_FALSE(c.ok()) << bad.name << ": a client was created";
  }
}

TEST(SecureProfiles, CurbdWithABrokenIdentityExitsWithAnErrorInsteadOfServing) {
  CURB_REQUIRE_PKI();
  const std::string pki = "file://build/pki/";
  const std::string name = "curb_test_bad_curbd";
  const std::string file = VariantProfile(kSecureLoopback, kCurbdRole, name,
                                          {{pki + "curbd/key.pem", pki + "curbd/missing_key.pem"}}, false);
  auto server = StartCurbd(178, true, file, name);
  ASSERT_TRUE(server.ok());
  const int rc = server->Wait(30s);
  EXPECT_EQ(server->Log().find("active on domain"), std::string::npos) << server->Log();
  EXPECT_FALSE(server->Running());
  // A clean exit 1 naming the cause, like every other start-up failure (not a crash).
  EXPECT_EQ(rc, 1) << server->Log();
  EXPECT_NE(server->Log().find("cannot activate"), std::string::npos) << server->Log();
}

// =============================================================================================
// The roles against a secure curbd
// =============================================================================================

void ExpectSameVerdicts(const std::vector<TrajectoryVerdict>& remote, const std::vector<TrajectoryVerdict>& local,
                        const std::string& what) {
  ASSERT_EQ(remote.size(), local.size()) << what;
  for (size_t i = 0; i < local.size(); ++i) {
    EXPECT_EQ(remote[i].is_valid, local[i].is_valid) << what << " candidate " << i;
    EXPECT_EQ(remote[i].first_violation_index, local[i].first_violation_index) << what << " candidate " << i;
    EXPECT_EQ(remote[i].reason, local[i].reason) << what << " candidate " << i;
    if (std::isfinite(local[i].margin)) {
      EXPECT_DOUBLE_EQ(remote[i].margin, local[i].margin) << what << " " << i;
    }
  }
}

void ExpectSameMask(const DrivableMask& got, const DrivableMask& expected, const std::string& what) {
  EXPECT_EQ(got.spec.rows, expected.spec.rows) << what;
  EXPECT_EQ(got.spec.cols, expected.spec.cols) << what;
  ASSERT_EQ(got.slices.size(), expected.slices.size()) << what;
  for (size_t k = 0; k < got.slices.size(); ++k) {
    EXPECT_EQ(got.slices[k].free_probability, expected.slices[k].free_probability) << what << " slice " << k;
  }
}

class Security : public ::testing::Test {
 protected:
  void SetUp() override {
    CURB_REQUIRE_PKI();
    ASSERT_GE(Cases().size(), 20u);
  }
  void TearDown() override {
    planner_.reset();
    if (server_) {
      EXPECT_EQ(server_->Stop(SIGTERM), 0) << "curbd log:\n" << server_->Log();
    }
  }
  // A secure curbd and an authorised planner connected to it.
  void StartSecure(int domain) {
    domain_ = domain;
    auto p = StartCurbd(domain, true);
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    server_.emplace(std::move(p).value());
    auto c = MakeClient(domain, kSecureLoopback, kPlannerRole);
    ASSERT_TRUE(c.ok()) << c.status().ToString();
    planner_ = std::move(c).value();
    const Status st = planner_->WaitForServer(20s);
    ASSERT_TRUE(st.ok()) << st.ToString() << "\ncurbd log:\n" << server_->Log();
  }
  // Planner traffic on every topic: checks, area requests, scenes (curbd answers with areas,
  // grids), while health flows. Returns the number of masks the planner received.
  int PlannerTraffic(int scenes) {
    std::atomic<int> masks{0};
    auto sub = planner_->SubscribeDrivableArea([&](const DrivableMask&) { ++masks; });
    EXPECT_TRUE(sub.ok());
    for (int i = 0; i < scenes; ++i) {
      const auto& c = Cases()[static_cast<size_t>(i)];
      EXPECT_TRUE(planner_->Check(c.scene, c.candidates, 2s).ok());
      EXPECT_TRUE(planner_->GetDrivableArea(c.scene, 2s).ok());
      EXPECT_TRUE(planner_->PublishScene(c.scene).ok());
      std::this_thread::sleep_for(50ms);
    }
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (masks.load() < scenes && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(10ms);
    if (sub.ok()) planner_->Unsubscribe(*sub);
    return masks.load();
  }
  int domain_ = 0;
  std::optional<CurbdProcess> server_;
  std::unique_ptr<client::Client> planner_;
};

TEST_F(Security, TheAuthorisedPlannerIsServedLikeTheInProcessOracle) {
  StartSecure(170);
  RuleBasedOracle local = LocalOracle();
  for (size_t i = 0; i < 20; ++i) {
    const auto& c = Cases()[i];
    const std::string what = c.window + " vehicle " + std::to_string(c.vehicle_id) + " frame " + std::to_string(c.frame);
    auto road = RoadModel::Create(c.scene.road);
    ASSERT_TRUE(road.ok());
    auto expected = local.Check(c.scene, *road, c.candidates, CheckOptions{});
    ASSERT_TRUE(expected.ok());
    auto reply = planner_->Check(c.scene, c.candidates, 2s);
    ASSERT_TRUE(reply.ok()) << what << ": " << reply.status().ToString();
    ExpectSameVerdicts(reply->verdicts, *expected, what);
    if (i % 4 == 0) {
      auto mask = planner_->GetDrivableArea(c.scene, 2s);
      ASSERT_TRUE(mask.ok()) << mask.status().ToString();
      auto expected_mask = local.DrivableArea(c.scene, *road);
      ASSERT_TRUE(expected_mask.ok());
      ExpectSameMask(*mask, *expected_mask, what);
    }
  }
  // Published scenes: one mask each, equal to the local one.
  std::mutex mu;
  std::condition_variable cv;
  std::vector<DrivableMask> received;
  auto sub = planner_->SubscribeDrivableArea([&](const DrivableMask& m) {
    std::lock_guard<std::mutex> lock(mu);
    received.push_back(m);
    cv.notify_all();
  });
  ASSERT_TRUE(sub.ok());
  for (size_t i = 0; i < 8; ++i) {
    const auto& c = Cases()[i * 2];
    ASSERT_TRUE(planner_->PublishScene(c.scene).ok());
    std::unique_lock<std::mutex> lock(mu);
    ASSERT_TRUE(cv.wait_for(lock, 5s, [&] { return received.size() == i + 1; }))
        << "no mask for scene " << i << "\n"
        << server_->Log();
    auto road = RoadModel::Create(c.scene.road);
    auto expected = local.DrivableArea(c.scene, *road);
    ASSERT_TRUE(expected.ok());
    EXPECT_NEAR(received.back().stamp_s, c.scene.stamp_s, 1e-6);
    ExpectSameMask(received.back(), *expected, "published scene " + std::to_string(i));
  }
  planner_->Unsubscribe(*sub);
  auto health = planner_->GetHealth(2s);
  ASSERT_TRUE(health.ok()) << health.status().ToString();
  EXPECT_EQ(health->state, ServiceHealth::State::kActive);
}

TEST_F(Security, TheMonitorReadsMasksGridsAndHealthButCanWriteNothing) {
  StartSecure(171);
  auto monitor = Probe::Create(171, kSecureLoopback, kMonitorRole, kAllEndpoints);
  ASSERT_TRUE(monitor.ok()) << monitor.status().ToString();
  Probe& m = **monitor;
  // Readers: granted on the three curbd topics, refused elsewhere (the planner's scenes and
  // requests, and the replies meant for planners).
  for (Endpoint e : {Endpoint::kDrivableArea, Endpoint::kDrivableAreaGrid, Endpoint::kHealth, Endpoint::kDiagnostics}) {
    EXPECT_TRUE(m.HasReader(e)) << msgs::Info(e).topic << ": " << m.Refused(e).ToString();
  }
  for (Endpoint e : {Endpoint::kScene, Endpoint::kCheckRequest, Endpoint::kGetAreaRequest, Endpoint::kCheckReply,
                     Endpoint::kGetAreaReply}) {
    EXPECT_FALSE(m.HasReader(e)) << msgs::Info(e).topic << ": the monitor may not read it";
  }
  // Writers: none at all, so it can neither publish a scene nor call a service.
  for (Endpoint e : kAllEndpoints) {
    auto w = m.participant().CreateWriter(e);
    EXPECT_FALSE(w.ok()) << msgs::Info(e).topic << ": the monitor created a writer";
    if (!w.ok()) {
      EXPECT_EQ(w.status().code(), StatusCode::kUnavailable);
    }
  }
  // A curb::client::Client with the monitor's permissions: only as a read-only client (a full
  // one creates request and scene writers up front, which the permissions refuse).
  auto as_client = MakeClient(171, kSecureLoopback, kMonitorRole);
  ASSERT_FALSE(as_client.ok());
  EXPECT_EQ(as_client.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(as_client.status().message().find("rq/curb/check_trajectoriesRequest"), std::string::npos)
      << as_client.status().ToString();
  client::ClientOptions ro;
  ro.domain_id = 171;
  ro.profile_file = kSecureLoopback;
  ro.participant_profile = kMonitorRole;
  ro.name = "security_test_read_only_monitor";
  ro.read_only = true;
  auto read_only = client::Client::Create(ro);
  ASSERT_TRUE(read_only.ok()) << read_only.status().ToString();
  std::atomic<int> ro_masks{0};
  ASSERT_TRUE((*read_only)->SubscribeDrivableArea([&ro_masks](const DrivableMask&) { ++ro_masks; }).ok());
  EXPECT_EQ((*read_only)->Check(Cases()[0].scene, Cases()[0].candidates, 200ms).status().code(),
            StatusCode::kFailedPrecondition);
  EXPECT_EQ((*read_only)->PublishScene(Cases()[0].scene).code(), StatusCode::kFailedPrecondition);

  // Once authenticated (its first health report), the planner's scenes reach the monitor as
  // masks and grids.
  const auto authenticated = std::chrono::steady_clock::now() + 15s;
  while (!m.last_health() && std::chrono::steady_clock::now() < authenticated) std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(m.last_health().has_value()) << "the monitor got no health report\n" << server_->Log();
  const int latched = m.Samples(Endpoint::kDrivableAreaGrid);
  EXPECT_GE(PlannerTraffic(6), 6);
  const auto until = std::chrono::steady_clock::now() + 5s;
  while ((m.Samples(Endpoint::kDrivableAreaGrid) < latched + 6 || m.Samples(Endpoint::kDrivableArea) < latched + 6) &&
         std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_GE(m.Samples(Endpoint::kDrivableAreaGrid), latched + 6);
  EXPECT_GE(m.Samples(Endpoint::kDrivableArea), latched + 6);
  EXPECT_EQ(m.last_grid_frame_id(), Cases()[5].scene.frame_id);
  EXPECT_GE(m.Samples(Endpoint::kHealth), 1);
  EXPECT_GE(m.Samples(Endpoint::kDiagnostics), 1);
  ASSERT_TRUE(m.last_health().has_value());
  EXPECT_EQ(m.last_health()->state, ServiceHealth::State::kActive);
  EXPECT_EQ(m.last_health()->backend, "rule_based");
  // The read-only client got the same masks and reads health.
  EXPECT_GE(ro_masks.load(), 6);
  auto ro_health = (*read_only)->GetHealth(5s);
  ASSERT_TRUE(ro_health.ok()) << ro_health.status().ToString();
  EXPECT_EQ(ro_health->backend, "rule_based");
}

// Phase 1: eavesdroppers on every curb topic while the planner works (the plain one may read
// anything; the intruder's own CA grants itself everything). Phase 2 (the eavesdroppers gone,
// else they would match the outsiders' own writers): outsider clients try every call.
TEST_F(Security, PlainAndIntruderParticipantsGetNothing) {
  StartSecure(172);
  const std::string intruder_file =
      VariantProfile(kSecureLoopback, kPlannerRole, "curb_test_intruder_planner",
                     {{"file://build/pki/", "file://build/pki/intruder/"}}, false);
  {
    auto plain_probe = Probe::Create(172, testing::LoopbackProfile(), "curb_participant", kAllEndpoints);
    auto intruder_probe = Probe::Create(172, intruder_file, "curb_test_intruder_planner", kAllEndpoints);
    ASSERT_TRUE(plain_probe.ok()) << plain_probe.status().ToString();
    ASSERT_TRUE(intruder_probe.ok()) << intruder_probe.status().ToString();
    for (Endpoint e : kAllEndpoints) {
      EXPECT_TRUE((*plain_probe)->HasReader(e));
      EXPECT_TRUE((*intruder_probe)->HasReader(e)) << (*intruder_probe)->Refused(e).ToString();
    }
    std::this_thread::sleep_for(2s);  // time to discover curbd (and to fail to authenticate)
    EXPECT_GE(PlannerTraffic(6), 6);
    std::this_thread::sleep_for(1s);
    for (auto* probe : {plain_probe->get(), intruder_probe->get()}) {
      for (Endpoint e : kAllEndpoints) {
        EXPECT_EQ(probe->Samples(e), 0) << msgs::Info(e).topic;
        EXPECT_EQ(probe->EverMatched(e), 0) << msgs::Info(e).topic;
      }
    }
  }
  auto plain_client = MakeClient(172, testing::LoopbackProfile(), "curb_participant");
  auto intruder_client = MakeClient(172, intruder_file, "curb_test_intruder_planner");
  ASSERT_TRUE(plain_client.ok()) << plain_client.status().ToString();
  ASSERT_TRUE(intruder_client.ok()) << intruder_client.status().ToString();
  const auto before = HealthAfter(*planner_, NowS());
  ASSERT_TRUE(before.has_value());
  std::atomic<int> outsider_masks{0};
  for (auto* c : {plain_client->get(), intruder_client->get()}) {
    ASSERT_TRUE(c->SubscribeDrivableArea([&](const DrivableMask&) { ++outsider_masks; }).ok());
  }
  std::this_thread::sleep_for(1s);
  for (int i = 0; i < 5; ++i) {
    for (auto* c : {plain_client->get(), intruder_client->get()}) {
      const auto& sc = Cases()[static_cast<size_t>(i)];
      EXPECT_TRUE(c->PublishScene(sc.scene).ok());  // a write with no matched reader
      EXPECT_EQ(c->Check(sc.scene, sc.candidates, 300ms).status().code(), StatusCode::kUnavailable);
      EXPECT_EQ(c->GetDrivableArea(sc.scene, 300ms).status().code(), StatusCode::kUnavailable);
    }
  }
  for (auto* c : {plain_client->get(), intruder_client->get()}) {
    EXPECT_EQ(c->WaitForServer(1s).code(), StatusCode::kUnavailable);
    EXPECT_EQ(c->GetHealth(300ms).status().code(), StatusCode::kUnavailable);
    EXPECT_EQ(c->samples_rejected(), 0u);
    EXPECT_EQ(c->unmatched_replies(), 0u);
  }
  EXPECT_EQ(outsider_masks.load(), 0);
  // curbd computed nothing for them.
  const auto after = HealthAfter(*planner_, NowS() + 0.5);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->scenes_received, before->scenes_received);
  EXPECT_EQ(after->areas_published, before->areas_published);
  EXPECT_EQ(after->requests_ok, before->requests_ok);
  EXPECT_EQ(after->requests_failed, before->requests_failed);
  EXPECT_EQ(after->samples_rejected, 0u);
}

TEST_F(Security, ForgedPermissionsCannotMakeCurbdComputeAnything) {
  StartSecure(173);
  // The real monitor identity with a self-made grant of every topic (signed by an unrelated CA
  // that this participant trusts besides the real permissions CA): locally it may create every
  // endpoint and it accepts curbd, so only curbd's validation stands in its way.
  const std::string rogue_file = VariantProfile(
      kSecureLoopback, kMonitorRole, "curb_test_rogue_monitor",
      {{"file://build/pki/permissions_ca.pem", "file://build/pki/test-only/permissions_ca_bundle.pem"},
       {"file://build/pki/monitor/permissions.p7s", "file://build/pki/test-only/monitor_forged_permissions.p7s"}},
      false);
  {
    // As an eavesdropper on every topic while the planner works.
    auto probe = Probe::Create(173, rogue_file, "curb_test_rogue_monitor", kAllEndpoints);
    ASSERT_TRUE(probe.ok()) << probe.status().ToString();
    for (Endpoint e : kAllEndpoints) EXPECT_TRUE((*probe)->HasReader(e)) << (*probe)->Refused(e).ToString();
    std::this_thread::sleep_for(2s);
    EXPECT_GE(PlannerTraffic(4), 4);
    std::this_thread::sleep_for(1s);
    for (Endpoint e : kAllEndpoints) {
      EXPECT_EQ((*probe)->Samples(e), 0) << msgs::Info(e).topic;
      EXPECT_EQ((*probe)->EverMatched(e), 0) << msgs::Info(e).topic;
    }
  }
  // As a client: scenes and calls.
  auto rogue = MakeClient(173, rogue_file, "curb_test_rogue_monitor");
  ASSERT_TRUE(rogue.ok()) << "the rogue could not create its endpoints locally: " << rogue.status().ToString();
  const auto before = HealthAfter(*planner_, NowS());
  ASSERT_TRUE(before.has_value());
  std::atomic<int> rogue_masks{0};
  ASSERT_TRUE((*rogue)->SubscribeDrivableArea([&](const DrivableMask&) { ++rogue_masks; }).ok());
  std::this_thread::sleep_for(1s);
  for (int i = 0; i < 10; ++i) {
    const auto& c = Cases()[static_cast<size_t>(i)];
    EXPECT_TRUE((*rogue)->PublishScene(c.scene).ok());
    EXPECT_EQ((*rogue)->Check(c.scene, c.candidates, 200ms).status().code(), StatusCode::kUnavailable);
    EXPECT_EQ((*rogue)->GetDrivableArea(c.scene, 200ms).status().code(), StatusCode::kUnavailable);
  }
  EXPECT_EQ((*rogue)->WaitForServer(2s).code(), StatusCode::kUnavailable);
  EXPECT_EQ((*rogue)->GetHealth(300ms).status().code(), StatusCode::kUnavailable);
  const auto after = HealthAfter(*planner_, NowS() + 0.5);
  ASSERT_TRUE(after.has_value());
  EXPECT_EQ(after->scenes_received, before->scenes_received);
  EXPECT_EQ(after->areas_published, before->areas_published);
  EXPECT_EQ(after->requests_ok, before->requests_ok);
  EXPECT_EQ(after->requests_failed, before->requests_failed);
  EXPECT_EQ(after->samples_rejected, before->samples_rejected);
  EXPECT_EQ(rogue_masks.load(), 0);
  // It was curbd that refused the forged permissions (Fast DDS's security log goes to curbd's
  // stderr with the secure profiles).
  EXPECT_NE(server_->Log().find("Error validating remote permissions"), std::string::npos) << server_->Log();

  // Control: the same counters do move for the planner's scene.
  ASSERT_TRUE(planner_->PublishScene(Cases()[0].scene).ok());
  const auto until = std::chrono::steady_clock::now() + 5s;
  std::optional<ServiceHealth> later;
  while (std::chrono::steady_clock::now() < until) {
    later = HealthAfter(*planner_, NowS());
    if (later && later->scenes_received > before->scenes_received) break;
  }
  ASSERT_TRUE(later.has_value());
  EXPECT_EQ(later->scenes_received, before->scenes_received + 1);
}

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
}  // namespace curb
