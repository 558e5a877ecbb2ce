// `curb figures`: the paper's Figure 2 (VAE input and reconstruction of an expert pair and of
// the same pair with a vehicle moved too close to the ego) and Figure 3 (the drivable region
// of one scene at every time slice: g evaluated for the ego at every cell, the dense model,
// and the rule-based baseline for comparison) as PNG files.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "curb/core/status.hpp"

namespace curb::learning {

/// Inputs of `curb figures`.
struct FigureOptions {
  std::string model_dir;
  std::string data_path;               ///< One recording file.
  std::string out_dir;                 ///< Created when missing.
  std::optional<std::int64_t> vehicle; ///< The ego of the scene; default: the busiest scene.
  std::optional<int> frame;            ///< Start frame of the scene (with vehicle).
  int scale = 4;                       ///< Pixels per grid cell.
  std::function<void(const std::string&)> log;
};

/// Writes fig2_vae.png (rows: expert, too close; columns: input, reconstruction, and the
/// same as grey others-occupancy) and fig3_drivable_area.png (rows: slices t = 0 .. 5 s;
/// columns: g, dense, rule-based; green = free for the ego centred there). Returns the paths.
Result<std::vector<std::string>> WriteFigures(const FigureOptions& options);

}  // namespace curb::learning
