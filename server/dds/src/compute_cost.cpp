#include "curb/dds/compute_cost.hpp"

namespace curb::dds {

void ComputeCost::Add(double seconds) {
  if (!(seconds >= 0.0)) return;
  double old = average_s_.load(std::memory_order_relaxed);
  for (;;) {
    const double next = old < 0.0 ? seconds : old + kWeight * (seconds - old);
    if (average_s_.compare_exchange_weak(old, next, std::memory_order_relaxed)) return;
  }
}

}  // namespace curb::dds
