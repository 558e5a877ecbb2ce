// Test support: verdicts through curbd equal the in-process oracle's (gtest expectations), shared
// by the integration tests that compare the two.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "curb/core/verdict.hpp"

namespace curb::testing {

/// Expects `remote` (through curbd) to equal `local` (the in-process oracle), candidate by
/// candidate: verdict, reason, first violation index and time, and margin. Margins are equal
/// (finite ones to within 4 ulps), or with `margin_rel_tolerance` > 0 within that times
/// (1 + |margin|): a learned backend's logits depend in the seventh digit on how its batches
/// were made up. `what` names the request in the messages.
inline void ExpectSameVerdicts(const std::vector<TrajectoryVerdict>& remote, const std::vector<TrajectoryVerdict>& local,
                               const std::string& what, double margin_rel_tolerance = 0.0) {
  ASSERT_EQ(remote.size(), local.size()) << what;
  for (std::size_t i = 0; i < local.size(); ++i) {
    EXPECT_EQ(remote[i].is_valid, local[i].is_valid) << what << " candidate " << i;
    EXPECT_EQ(remote[i].first_violation_index, local[i].first_violation_index) << what << " candidate " << i;
    EXPECT_EQ(remote[i].reason, local[i].reason) << what << " candidate " << i;
    EXPECT_DOUBLE_EQ(remote[i].first_violation_time_s, local[i].first_violation_time_s) << what << " candidate " << i;
    if (std::isfinite(local[i].margin)) {
      if (margin_rel_tolerance > 0.0) {
        EXPECT_NEAR(remote[i].margin, local[i].margin, margin_rel_tolerance * (1.0 + std::abs(local[i].margin)))
            << what << " candidate " << i;
      } else {
        EXPECT_DOUBLE_EQ(remote[i].margin, local[i].margin) << what << " candidate " << i;
      }
    } else if (std::isnan(local[i].margin)) {
      EXPECT_TRUE(std::isnan(remote[i].margin)) << what << " candidate " << i;
    } else {
      EXPECT_EQ(remote[i].margin, local[i].margin) << what << " candidate " << i;
    }
  }
}

}  // namespace curb::testing
