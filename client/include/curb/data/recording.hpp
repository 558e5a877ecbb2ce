// Recordings of real traffic: NGSIM trajectory files (18 columns, feet) and CommonRoad 2020a
// scenarios, both loaded into one Recording in SI units with the footprint centre as position.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/road/road_model.hpp"

namespace curb {

/// One sample of a track, SI units, in the recording's frame.
struct TrackSample {
  int frame = 0;                    ///< Frame index within the recording (0-based).
  Vec2 center_m = Vec2::Zero();     ///< Footprint centre (NGSIM's front centre is converted).
  double yaw_rad = 0.0;             ///< Heading (derived from smoothed motion for NGSIM).
  Vec2 velocity_mps = Vec2::Zero();
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
  int lane_id = 0;                  ///< NGSIM Lane_ID convention (1 = leftmost), 0 if unknown.
};

/// A vehicle track: contiguous frames of one vehicle.
struct Track {
  std::int64_t vehicle_id = 0;
  double length_m = 0.0;
  double width_m = 0.0;
  ObjectClass object_class = ObjectClass::kCar;
  std::vector<TrackSample> samples;  ///< Sorted by frame, no gaps.

  int first_frame() const { return samples.empty() ? 0 : samples.front().frame; }
  int last_frame() const { return samples.empty() ? -1 : samples.back().frame; }
  /// The sample at `frame`, or nullptr when the track has none.
  const TrackSample* At(int frame) const;
};

/// A whole recording window with its road.
struct Recording {
  std::string source_path;   ///< File it was loaded from.
  std::string window_name;   ///< Stem of the file name, e.g. "us101_crwin_02"; the split key.
  double dt_s = 0.1;         ///< Time between frames.
  int num_frames = 0;        ///< Frames 0..num_frames-1.
  std::vector<Track> tracks;
  RoadModel road;

  /// The track of `vehicle_id`, or nullptr.
  const Track* FindTrack(std::int64_t vehicle_id) const;
  /// The agent state of a track at a frame, in the recording's frame (future left empty).
  AgentState StateAt(const Track& track, const TrackSample& sample) const;
};

/// Options for loading.
struct LoadOptions {
  /// Half-width of the centred moving-average window used to smooth NGSIM positions before
  /// differentiating them for heading and velocity, frames.
  int smoothing_half_window = 2;
};

/// Loads a recording; the format is chosen by content: CommonRoad XML (root <commonRoad>) or
/// NGSIM text (comma- or whitespace-separated, optional header). Errors name the file, line
/// and field (kInvalidArgument), or the file (kNotFound) when it cannot be opened.
Result<Recording> LoadRecording(const std::string& path, const LoadOptions& options = {});

}  // namespace curb
