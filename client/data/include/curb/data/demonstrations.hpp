// Demonstrations (the paper, Sec. III-C): for every (vehicle, frame) with at least T seconds
// of future, the scene around the vehicle and its logged future poses.
//
// Missing vehicles (data/ngsim/README.md, "Data quirks"), which matter for every scene cut
// here:
//  * The bundled windows contain only vehicles present at the first frame: vehicles entering
//    later from upstream are absent, so scenes late in a window lack followers and rear
//    neighbours of upstream egos (leaders are reliable). Prefer early frames for rear
//    neighbour features; the scenes are not padded with invented vehicles.
//  * One real vehicle per window (the CommonRoad planning-problem ego) is absent from every
//    scene. Recording::missing_ego / MissingEgoAt (recording.hpp) give its frame-0 state and
//    a constant-velocity estimate, so that consumers can mask the empty spot around it
//    instead of learning it as free space.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/data/recording.hpp"

namespace curb {

/// How demonstrations are cut from a recording.
struct DemonstrationConfig {
  double horizon_s = 5.0;           ///< T: required logged future of the ego (> 0).
  double dt_s = 0.5;                ///< Sampling step of the ego future and of the grids (> 0, <= T).
  double neighbour_radius_m = 60.0; ///< Others farther than this from the ego are left out (>= 0).
  int frame_stride = 1;             ///< Use every n-th frame (frame % n == 0) as a start frame (>= 1).
};

/// OK when every field of `config` is in range; else kInvalidArgument naming the field.
Status ValidateDemonstrationConfig(const DemonstrationConfig& config);

/// One demonstration instance.
struct Demonstration {
  std::string window_name;      ///< Recording window (the train/validation split key).
  std::int64_t ego_id = 0;
  int frame = 0;                ///< Start frame within the recording.
  Scene scene;                  ///< Ego at the start; others with their logged futures.
  Trajectory expert;            ///< Ego poses at t = 0, dt, ..., T (horizon_s/dt_s + 1 points).
};

/// The scene around `vehicle_id` at `frame`: ego state (its `future` left empty: the logged
/// future is the expert, not something a planner knows), others with a sample at the frame
/// whose centre lies within the radius of the ego's, each with its logged future from t = 0
/// up to the horizon sampled every recording frame (shorter when its track ends), and the
/// road geometry. stamp_s = frame * dt of the recording; frame_id "map" (the recording's
/// frame). kNotFound when the vehicle has no sample at the frame; kInvalidArgument for an
/// invalid config.
Result<Scene> SceneAt(const Recording& recording, std::int64_t vehicle_id, int frame,
                      const DemonstrationConfig& config);

/// Every demonstration of a recording, ordered by (vehicle, frame): every (vehicle, frame)
/// with frame % frame_stride == 0 whose track has at least horizon_s of logged future.
/// The expert holds floor(horizon_s / dt_s) + 1 points at t = k * dt_s (interpolated
/// linearly between frames when dt_s is not a multiple of the recording's dt).
/// Requires a valid config (ValidateDemonstrationConfig); an invalid one yields none.
/// Cost is dominated by copying the other vehicles' futures into each demonstration.
std::vector<Demonstration> BuildDemonstrations(const Recording& recording,
                                               const DemonstrationConfig& config);

/// The number of demonstrations BuildDemonstrations would return, without building them.
std::size_t CountDemonstrations(const Recording& recording, const DemonstrationConfig& config);

/// Splits window names into (train, validation) deterministically by a seeded shuffle;
/// `validation_fraction` of the windows (at least one when there are two or more) go to
/// validation. Instances are never split: a window is wholly in one set.
/// Details: names are deduplicated and sorted first, so the result depends only on the set
/// of names and the seed; the shuffle is a Fisher-Yates over std::mt19937_64 with unbiased
/// bounded draws (identical on every platform). The validation count is
/// round(fraction * n) clamped to [1, n - 1] for n >= 2 and fraction > 0 (0 for fraction
/// <= 0 or NaN; fractions above 1 count as 1). Both lists are returned sorted.
std::pair<std::vector<std::string>, std::vector<std::string>> SplitWindows(
    std::vector<std::string> window_names, double validation_fraction, std::uint64_t seed);

}  // namespace curb
