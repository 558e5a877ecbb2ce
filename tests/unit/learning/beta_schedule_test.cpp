// The cyclical beta schedule of Fu et al. 2019 and the strict training config.
#include <gtest/gtest.h>

#include "curb/learning/beta_schedule.hpp"
#include "curb/learning/train_config.hpp"

namespace curb::learning {
namespace {

TEST(CyclicalBetaTest, LinearRampThenConstantInEveryCycle) {
  // 100 steps, 4 cycles of 25 steps, ramp over the first half of each cycle.
  const CyclicalBetaSchedule s{100, 4, 0.5, 1.0};
  ASSERT_TRUE(s.Validate().ok());
  EXPECT_DOUBLE_EQ(s(0), 0.0);
  EXPECT_DOUBLE_EQ(s(5), (5.0 / 25.0) / 0.5);    // tau = 0.2 -> 0.4
  EXPECT_DOUBLE_EQ(s(10), (10.0 / 25.0) / 0.5);  // tau = 0.4 -> 0.8
  EXPECT_DOUBLE_EQ(s(13), 1.0);                  // tau = 0.52 > R
  EXPECT_DOUBLE_EQ(s(24), 1.0);
  EXPECT_DOUBLE_EQ(s(25), 0.0);                  // next cycle restarts
  EXPECT_DOUBLE_EQ(s(30), 0.4);
  EXPECT_DOUBLE_EQ(s(99), 1.0);
  EXPECT_DOUBLE_EQ(s(1000), 1.0);                // beyond the end: last value
  EXPECT_DOUBLE_EQ(s(-3), 0.0);
}

TEST(CyclicalBetaTest, ScaledByBetaMaxAndUnevenPeriods) {
  const CyclicalBetaSchedule s{10, 3, 1.0, 0.5};  // period ceil(10/3) = 4
  EXPECT_DOUBLE_EQ(s(0), 0.0);
  EXPECT_DOUBLE_EQ(s(2), 0.5 * 0.5);
  EXPECT_DOUBLE_EQ(s(3), 0.5 * 0.75);
  EXPECT_DOUBLE_EQ(s(4), 0.0);
  EXPECT_DOUBLE_EQ(s(9), 0.5 * 0.25);
}

TEST(CyclicalBetaTest, RejectsInvalidParameters) {
  EXPECT_EQ(CyclicalBetaSchedule({0, 1, 0.5, 1.0}).Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CyclicalBetaSchedule({10, 11, 0.5, 1.0}).Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CyclicalBetaSchedule({10, 2, 0.0, 1.0}).Validate().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(CyclicalBetaSchedule({10, 2, 0.5, -1.0}).Validate().code(), StatusCode::kInvalidArgument);
}

TEST(TrainConfigTest, CommittedConfigsLoad) {
  for (const char* name : {"/config/train.yaml", "/config/train_ci.yaml"}) {
    auto c = LoadTrainConfig(std::string(CURB_SOURCE_DIR) + name);
    ASSERT_TRUE(c.ok()) << name << ": " << c.status().ToString();
    EXPECT_GT(c->vae.epochs, 0);
    EXPECT_EQ(c->vae.arch.in_channels, 7);
  }
}

TEST(TrainConfigTest, UnknownAndOutOfRangeKeysNameTheKey) {
  auto unknown = ParseTrainConfig("vae: {epochz: 3}\n", "t.yaml");
  ASSERT_FALSE(unknown.ok());
  EXPECT_NE(unknown.status().message().find("vae.epochz"), std::string::npos) << unknown.status().message();
  auto range = ParseTrainConfig("vae: {ood_quantile: 1.5}\n", "t.yaml");
  ASSERT_FALSE(range.ok());
  EXPECT_NE(range.status().message().find("vae.ood_quantile"), std::string::npos) << range.status().message();
  auto arch = ParseTrainConfig("vae: {arch: {patch: 5}}\n", "t.yaml");
  ASSERT_FALSE(arch.ok());
  EXPECT_NE(arch.status().message().find("divisible"), std::string::npos) << arch.status().message();
}

TEST(TrainConfigTest, ContactOverlapsMustBeOrdered) {
  auto committed = LoadTrainConfig(std::string(CURB_SOURCE_DIR) + "/config/train.yaml");
  ASSERT_TRUE(committed.ok()) << committed.status().ToString();
  EXPECT_EQ(committed->constraint.obvious_contact_per_demo, 1);
  EXPECT_DOUBLE_EQ(committed->constraint.contact_min_overlap_m, 0.25);
  EXPECT_DOUBLE_EQ(committed->constraint.contact_max_overlap_m, 1.5);
  auto swapped = ParseTrainConfig("constraint: {contact_min_overlap_m: 2.0, contact_max_overlap_m: 1.0}\n", "t.yaml");
  ASSERT_FALSE(swapped.ok());
  EXPECT_NE(swapped.status().message().find("contact_min_overlap_m must not exceed contact_max_overlap_m"),
            std::string::npos)
      << swapped.status().message();
  auto negative = ParseTrainConfig("constraint: {obvious_contact_per_demo: -1}\n", "t.yaml");
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.status().message().find("constraint.obvious_contact_per_demo"), std::string::npos)
      << negative.status().message();
}

}  // namespace
}  // namespace curb::learning
