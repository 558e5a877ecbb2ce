// Benchmark support: latency samples summarised the same way by every benchmark binary.
#pragma once

#include <vector>

namespace curb::bench {

/// Summary of latency samples, ms.
struct Stats {
  double p50_ms = 0, p99_ms = 0, mean_ms = 0, max_ms = 0;
  int n = 0;
};

/// p50 = element n/2 of the sorted values, p99 = element floor(0.99 n) (the largest for n < 100).
Stats Summarise(std::vector<double> ms);

}  // namespace curb::bench
