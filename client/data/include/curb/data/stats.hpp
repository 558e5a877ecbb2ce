// Scene statistics of recordings: per window the vehicles, frames, demonstrations and the
// distributions of speed and gap (bumper-to-bumper distance to the vehicle ahead in the same
// lane), and a plain-text table of them (printed by `curb stats`).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"

namespace curb {

/// Summary of a sample of values. All fields are 0 when count == 0.
struct Distribution {
  std::size_t count = 0;
  double min = 0.0;
  double p5 = 0.0;   ///< Percentiles by linear interpolation between order statistics.
  double p50 = 0.0;
  double p95 = 0.0;
  double max = 0.0;
  double mean = 0.0;
};

/// Summarises `values` (NaN values are not expected: recordings hold finite numbers only).
Distribution Summarize(std::vector<double> values);

/// Statistics of one recording window (or of several pooled: `window_name` "total").
struct WindowStats {
  std::string window_name;
  std::size_t vehicles = 0;        ///< Tracks (a reused NGSIM id split into tracks counts each).
  int frames = 0;                  ///< Frames of the window (sum over windows for the total).
  double duration_s = 0.0;         ///< frames * dt.
  std::size_t samples = 0;         ///< (vehicle, frame) samples.
  double vehicles_per_frame = 0.0; ///< samples / frames.
  std::size_t demonstrations = 0;  ///< CountDemonstrations with the given config.
  Distribution speed_mps;          ///< Over all samples.
  /// Over every sample with a vehicle ahead in the same lane (lane_id != 0) at the same
  /// frame: (s_ahead - length_ahead / 2) - (s + length / 2) in the road's Frenet frame.
  /// Negative values are overlaps in the data (noise, lane-change instants), kept as they are.
  Distribution gap_m;
};

/// Per-window statistics and the pooled total.
struct StatsTable {
  std::vector<WindowStats> windows;  ///< In the order of the input recordings.
  WindowStats total;                 ///< Pooled over all windows (percentiles of the union).
};

/// Statistics of one recording.
WindowStats ComputeWindowStats(const Recording& recording, const DemonstrationConfig& config = {});

/// Statistics of several recordings with their pooled total.
StatsTable ComputeStatsTable(const std::vector<Recording>& recordings, const DemonstrationConfig& config = {});

/// A plain-text table: one line per window plus a "total" line, fixed-width columns, speeds
/// in m/s and gaps in m; ends with a newline.
std::string FormatStatsTable(const StatsTable& table);

}  // namespace curb
