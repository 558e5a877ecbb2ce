// Demonstrations (the paper, Sec. III-C): for every (vehicle, frame) with at least T seconds
// of future, the scene around the vehicle and its logged future poses.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/data/recording.hpp"

namespace curb {

/// How demonstrations are cut from a recording.
struct DemonstrationConfig {
  double horizon_s = 5.0;           ///< T: required logged future of the ego.
  double dt_s = 0.5;                ///< Sampling step of the ego future and of the grids.
  double neighbour_radius_m = 60.0; ///< Others farther than this from the ego are left out.
  int frame_stride = 1;             ///< Use every n-th frame as a start frame.
};

/// One demonstration instance.
struct Demonstration {
  std::string window_name;      ///< Recording window (the train/validation split key).
  std::int64_t ego_id = 0;
  int frame = 0;                ///< Start frame within the recording.
  Scene scene;                  ///< Ego at the start; others with their logged futures.
  Trajectory expert;            ///< Ego poses at t = 0, dt, ..., T (horizon_s/dt_s + 1 points).
};

/// The scene around `vehicle_id` at `frame`: ego state, others within the radius with their
/// logged futures up to the horizon (sampled every recording frame), and the road geometry.
/// kNotFound when the vehicle has no sample at the frame.
Result<Scene> SceneAt(const Recording& recording, std::int64_t vehicle_id, int frame,
                      const DemonstrationConfig& config);

/// Every demonstration of a recording, ordered by (vehicle, frame).
std::vector<Demonstration> BuildDemonstrations(const Recording& recording,
                                               const DemonstrationConfig& config);

/// Splits window names into (train, validation) deterministically by a seeded shuffle;
/// `validation_fraction` of the windows (at least one when there are two or more) go to
/// validation. Instances are never split: a window is wholly in one set.
std::pair<std::vector<std::string>, std::vector<std::string>> SplitWindows(
    std::vector<std::string> window_names, double validation_fraction, std::uint64_t seed);

}  // namespace curb
