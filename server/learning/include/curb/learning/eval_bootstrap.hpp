// The bootstrap over vehicles behind every interval of `curb eval` and `curb pool`: a
// vehicle's demonstrations are consecutive frames of one drive and fail together, so vehicles
// (not demonstrations) are drawn with replacement.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace curb::learning {

/// A two-sided interval of a rate, in percent.
struct RateInterval {
  double lo_pct = 0.0;
  double hi_pct = 0.0;
};

/// The outcomes of one method over the demonstrations of one vehicle (a cluster: the
/// demonstrations of a vehicle are consecutive frames of one drive, so they fail together).
struct VehicleCounts {
  int n = 0;            ///< Demonstrations.
  int collisions = 0;
  int off_road = 0;
  int no_solution = 0;
};

/// Intervals of the collision, off-road and no-solution rates (VehicleBootstrapIntervals).
struct RateIntervals {
  RateInterval collision;
  RateInterval off_road;
  RateInterval no_solution;
};

/// Percentile intervals of the collision, off-road and no-solution rates under a bootstrap
/// over vehicles: `resamples` times, as many vehicles as given are drawn with replacement
/// (std::mt19937_64 seeded with `seed`, so the result is reproducible) and each rate is
/// pooled over the drawn vehicles' demonstrations; the interval holds the central `level`
/// share of those rates. All zero when `vehicles` is empty or `resamples` < 1.
RateIntervals VehicleBootstrapIntervals(std::span<const VehicleCounts> vehicles, int resamples, std::uint64_t seed,
                                        double level = 0.95);

/// The percentile interval of a bootstrap: the central `level` share (clamped to [0, 1]) of
/// `samples`, which it sorts; each end is the sample nearest to its quantile. `samples` must
/// not be empty.
RateInterval PercentileInterval(std::vector<double>& samples, double level);

/// The bootstrap of every curb eval and curb pool table: resamples and seed.
inline constexpr int kEvalBootstrapResamples = 2000;
inline constexpr std::uint64_t kEvalBootstrapSeed = 7;

}  // namespace curb::learning
