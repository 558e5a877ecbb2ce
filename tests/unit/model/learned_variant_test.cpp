#include "curb/model/learned_variant.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace curb::model {
namespace {

TEST(LearnedVariant, NamesRoundTrip) {
  EXPECT_STREQ(BackendName(LearnedVariant::kG), "learned");
  EXPECT_STREQ(BackendName(LearnedVariant::kDense), "learned_dense");
  EXPECT_STREQ(ShortName(LearnedVariant::kG), "g");
  EXPECT_STREQ(ShortName(LearnedVariant::kDense), "dense");
  for (const LearnedVariant v : kLearnedVariants) EXPECT_EQ(ParseLearnedVariant(BackendName(v)), v);
  EXPECT_EQ(kLearnedVariants[0], LearnedVariant::kG);
  EXPECT_FALSE(ParseLearnedVariant("rule_based").has_value());
  EXPECT_FALSE(ParseLearnedVariant("g").has_value());
  EXPECT_FALSE(ParseLearnedVariant("").has_value());
  EXPECT_EQ(SeedStep(LearnedVariant::kG), 0);
  EXPECT_EQ(SeedStep(LearnedVariant::kDense), 1);
  EXPECT_STREQ(BackendName(LearnedVariant::kDistilled), "learned_distilled");
  EXPECT_STREQ(ShortName(LearnedVariant::kDistilled), "distilled");
  EXPECT_EQ(ParseLearnedVariant("learned_distilled"), LearnedVariant::kDistilled);
  EXPECT_EQ(SeedStep(LearnedVariant::kDistilled), 2);
}

// Every model has g and the dense model; the distilled student only where curb distill added it.
TEST(LearnedVariant, ModelVariantsListTheStudentOnlyWhenThereIsOne) {
  ModelMetadata md;
  EXPECT_EQ(ModelVariants(md), (std::vector<LearnedVariant>{LearnedVariant::kG, LearnedVariant::kDense}));
  md.distilled = md.dense;
  EXPECT_EQ(ModelVariants(md), (std::vector<LearnedVariant>{LearnedVariant::kG, LearnedVariant::kDense,
                                                            LearnedVariant::kDistilled}));
}

TEST(LearnedVariant, ThresholdsSelectTheirFields) {
  ModelMetadata md;
  md.free_logit_threshold = -1;
  md.dense_free_logit_threshold = -2;
  md.fallback_free_logit_threshold = -3;
  md.dense_fallback_free_logit_threshold = -4;
  md.distilled_free_logit_threshold = -5;
  md.distilled_fallback_free_logit_threshold = -6;
  const ModelMetadata& cmd = md;
  EXPECT_EQ(FreeLogitThreshold(cmd, LearnedVariant::kDistilled), -5);
  EXPECT_EQ(FallbackFreeLogitThreshold(cmd, LearnedVariant::kDistilled), -6);
  EXPECT_EQ(FreeLogitThreshold(cmd, LearnedVariant::kG), -1);
  EXPECT_EQ(FreeLogitThreshold(cmd, LearnedVariant::kDense), -2);
  EXPECT_EQ(FallbackFreeLogitThreshold(cmd, LearnedVariant::kG), -3);
  EXPECT_EQ(FallbackFreeLogitThreshold(cmd, LearnedVariant::kDense), -4);
  FreeLogitThreshold(md, LearnedVariant::kDense) = 5;
  FallbackFreeLogitThreshold(md, LearnedVariant::kG) = 6;
  EXPECT_EQ(md.dense_free_logit_threshold, 5);
  EXPECT_EQ(md.fallback_free_logit_threshold, 6);
  EXPECT_EQ(md.free_logit_threshold, -1);
  EXPECT_EQ(md.dense_fallback_free_logit_threshold, -4);
}

}  // namespace
}  // namespace curb::model
