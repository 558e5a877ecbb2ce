#include "curb/dds/compute_cost.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <thread>
#include <vector>

namespace curb::dds {
namespace {

TEST(ComputeCost, UnknownUntilTheFirstSampleWhichSetsTheAverage) {
  ComputeCost cost;
  EXPECT_LT(cost.average_s(), 0.0);
  EXPECT_FALSE(cost.AtMost(1.0));
  cost.Add(0.004);
  EXPECT_DOUBLE_EQ(cost.average_s(), 0.004);
  EXPECT_TRUE(cost.AtMost(0.004));
  EXPECT_FALSE(cost.AtMost(0.003));
  EXPECT_FALSE(cost.AtMost(0.0)) << "a limit of 0 disables inline answers";
}

TEST(ComputeCost, FollowsRecentRequestsAndOneSlowRequestDoesNotFlipACheapService) {
  ComputeCost cost;
  cost.Add(0.0003);
  cost.Add(0.020);  // one slow request (a page fault, a preemption)
  EXPECT_NEAR(cost.average_s(), 0.0003 + ComputeCost::kWeight * (0.020 - 0.0003), 1e-12);
  EXPECT_TRUE(cost.AtMost(0.005));
  // A service that became expensive (another backend's cost) leaves the inline path within
  // a few tens of requests.
  int n = 0;
  while (cost.AtMost(0.002) && n < 100) {
    cost.Add(0.030);
    ++n;
  }
  EXPECT_LT(n, 5);
  for (int i = 0; i < 60; ++i) cost.Add(0.0003);
  EXPECT_TRUE(cost.AtMost(0.002));
}

TEST(ComputeCost, IgnoresNegativeAndNaNSamples) {
  ComputeCost cost;
  cost.Add(-1.0);
  cost.Add(std::nan(""));
  EXPECT_LT(cost.average_s(), 0.0);
  cost.Add(0.001);
  cost.Add(std::nan(""));
  EXPECT_DOUBLE_EQ(cost.average_s(), 0.001);
}

TEST(ComputeCost, ConcurrentSamplesOfOneValueKeepThatValue) {
  ComputeCost cost;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&cost] {
      for (int i = 0; i < 10000; ++i) cost.Add(0.002);
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_DOUBLE_EQ(cost.average_s(), 0.002);
}

}  // namespace
}  // namespace curb::dds
