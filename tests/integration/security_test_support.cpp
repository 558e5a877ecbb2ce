// Support of the DDS Security tests: the definitions of security_test_support.hpp.
#include "security_test_support.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "curb/msgs/convert.hpp"
#include "curb/msgs/diagnostics.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curb_msgs/srv/GetDrivableAreaPubSubTypes.h"

namespace curb::security_test {

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ---- the PKI --------------------------------------------------------------------------------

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

// ---- profile variants -----------------------------------------------------------------------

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

Result<std::unique_ptr<Probe>> Probe::Create(int domain, const std::string& file, const std::string& profile,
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

Probe::~Probe() {
  for (auto& [e, r] : readers_) participant_->Delete(r);
  readers_.clear();
  listeners_.clear();
}

Status Probe::Refused(Endpoint e) const {
  auto it = refused_.find(e);
  return it == refused_.end() ? Status::Ok() : it->second;
}

int Probe::Samples(Endpoint e) const {
  auto it = listeners_.find(e);
  return it == listeners_.end() ? 0 : it->second->samples.load();
}

int Probe::EverMatched(Endpoint e) const {
  auto it = readers_.find(e);
  if (it == readers_.end()) return 0;
  fdds::SubscriptionMatchedStatus s;
  it->second->get_subscription_matched_status(s);
  return s.total_count;
}

std::string Probe::last_grid_frame_id() {
  std::lock_guard<std::mutex> lock(mu_);
  return grid_frame_id_;
}

std::optional<ServiceHealth> Probe::last_health() {
  std::lock_guard<std::mutex> lock(mu_);
  return health_;
}

std::function<int(fdds::DataReader*)> Probe::TakerFor(Endpoint e) {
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

Result<CurbdProcess> StartCurbd(int domain, bool secure, const std::string& profile_file,
                                const std::string& participant_profile) {
  std::map<std::string, std::string> overrides = {{"health_period_s", "0.2"}};
  if (secure) overrides["participant_profile"] = participant_profile;
  const std::string config = testing::WriteTempFile("curbd_security.yaml", testing::CurbdConfigWith(overrides));
  std::vector<std::string> extra = {"--log-level", "debug"};
  if (secure) extra.insert(extra.end(), {"--profile", profile_file});
  return CurbdProcess::Start(domain, config, extra);
}

std::optional<ServiceHealth> HealthAfter(client::Client& c, double after_s, std::chrono::milliseconds timeout) {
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

// ---- the profile files ----------------------------------------------------------------------

std::string Print(const tinyxml2::XMLNode* node) {
  tinyxml2::XMLPrinter p(nullptr, true);
  node->Accept(&p);
  return p.CStr();
}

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

// ---- the roles against a secure curbd ------------------------------------------------------

void Security::SetUp() {
  CURB_REQUIRE_PKI();
  ASSERT_GE(Cases().size(), 20u);
}

void Security::TearDown() {
  planner_.reset();
  if (server_) {
    EXPECT_EQ(server_->Stop(SIGTERM), 0) << "curbd log:\n" << server_->Log();
  }
}

void Security::StartSecure(int domain) {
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

int Security::PlannerTraffic(int scenes) {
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

}  // namespace curb::security_test
