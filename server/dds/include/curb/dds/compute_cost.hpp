// The recent compute time of one service of curbd (check_trajectories or get_drivable_area):
// an exponential moving average that decides whether a request is cheap enough to be answered
// on the DDS thread that received it (see ServerOptions::inline_max_compute_s).
#pragma once

#include <atomic>

namespace curb::dds {

class ComputeCost {
 public:
  /// Weight of the newest sample: the average follows the last ~1/kWeight requests.
  static constexpr double kWeight = 0.1;

  /// Adds the compute time of one request, s (negative or NaN values are ignored). The first
  /// sample sets the average. Thread-safe.
  void Add(double seconds);

  /// The average, s; negative while no request was measured. Thread-safe.
  double average_s() const { return average_s_.load(std::memory_order_relaxed); }

  /// True when a request was measured and the average is at most `limit_s` (> 0).
  bool AtMost(double limit_s) const {
    const double a = average_s();
    return limit_s > 0.0 && a >= 0.0 && a <= limit_s;
  }

 private:
  std::atomic<double> average_s_{-1.0};
};

}  // namespace curb::dds
