// DDS Security: the secure profile files, make-pki.sh, missing roles and broken credentials.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "security_test_support.hpp"

namespace curb::security_test {
namespace {

// =============================================================================================
// The profile files
// =============================================================================================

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

}  // namespace
}  // namespace curb::security_test
