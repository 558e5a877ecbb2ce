// curbd's typed config and the domain a ROS 2 process would use (curb/serving/curbd_config.hpp).
#include <gtest/gtest.h>

#include "curb/serving/curbd_config.hpp"

namespace curb::serving {
namespace {

TEST(CurbdConfig, TheShippedConfigLoadsAndValidates) {
  auto c = LoadCurbdConfig(std::string(CURB_SOURCE_DIR) + "/config/curbd.yaml");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_TRUE(ValidateCurbdConfig(*c).ok());
}

TEST(RosDomainId, UnsetOrEmptyMeansNone) {
  auto unset = RosDomainId(nullptr);
  ASSERT_TRUE(unset.ok());
  EXPECT_FALSE(unset->has_value());
  auto empty = RosDomainId("");
  ASSERT_TRUE(empty.ok());
  EXPECT_FALSE(empty->has_value());
}

TEST(RosDomainId, AnIntegerIn0To232IsTheDomain) {
  for (const auto& [text, value] : std::vector<std::pair<const char*, int>>{{"0", 0}, {"42", 42}, {"232", 232}}) {
    auto d = RosDomainId(text);
    ASSERT_TRUE(d.ok()) << text;
    ASSERT_TRUE(d->has_value()) << text;
    EXPECT_EQ(**d, value);
  }
}

TEST(RosDomainId, AnythingElseIsAnErrorNamingTheVariable) {
  for (const char* text : {"233", "-1", "7a", " 7", "1e2", "99999999999999999999"}) {
    auto d = RosDomainId(text);
    ASSERT_FALSE(d.ok()) << text;
    EXPECT_EQ(d.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(d.status().message().find("ROS_DOMAIN_ID"), std::string::npos) << d.status().message();
  }
}

}  // namespace
}  // namespace curb::serving
