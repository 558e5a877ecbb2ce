#include "curb/learning/eval_bootstrap.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace curb::learning {

RateInterval PercentileInterval(std::vector<double>& samples, double level) {
  std::sort(samples.begin(), samples.end());
  const double tail = 0.5 * (1.0 - std::clamp(level, 0.0, 1.0));
  const auto at = [&](double q) {
    return samples[static_cast<std::size_t>(std::lround(q * static_cast<double>(samples.size() - 1)))];
  };
  return RateInterval{at(tail), at(1.0 - tail)};
}

RateIntervals VehicleBootstrapIntervals(std::span<const VehicleCounts> vehicles, int resamples, std::uint64_t seed,
                                        double level) {
  RateIntervals out;
  if (vehicles.empty() || resamples < 1) return out;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> pick(0, vehicles.size() - 1);
  std::vector<double> collision, off_road, no_solution;
  collision.reserve(static_cast<std::size_t>(resamples));
  off_road.reserve(static_cast<std::size_t>(resamples));
  no_solution.reserve(static_cast<std::size_t>(resamples));
  for (int b = 0; b < resamples; ++b) {
    VehicleCounts sum;
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      const VehicleCounts& c = vehicles[pick(rng)];
      sum.n += c.n;
      sum.collisions += c.collisions;
      sum.off_road += c.off_road;
      sum.no_solution += c.no_solution;
    }
    const double scale = sum.n > 0 ? 100.0 / sum.n : 0.0;
    collision.push_back(sum.collisions * scale);
    off_road.push_back(sum.off_road * scale);
    no_solution.push_back(sum.no_solution * scale);
  }
  out.collision = PercentileInterval(collision, level);
  out.off_road = PercentileInterval(off_road, level);
  out.no_solution = PercentileInterval(no_solution, level);
  return out;
}

}  // namespace curb::learning
