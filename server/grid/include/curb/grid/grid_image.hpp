// Pictures of grids for people: a colour rendering of a full 7-channel grid, grey-scale
// renderings of single channels and of drivable-mask slices, and PNG output.
// Orientation of every picture: forward (increasing s) to the right, left (increasing d) at
// the top, i.e. pixel (row r, col c) of the grid, upscaled by an integer factor with
// nearest-neighbour interpolation (every cell becomes a scale x scale block).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"

namespace curb::grid {

/// Largest upscaling factor the image functions accept.
inline constexpr int kMaxImageScale = 64;

/// Colours of GridToImage, BGR.
///   background          black
///   lane divider        grey (160, 160, 160)        channel 3 value in (0, road edge value)
///   road edge           yellow (0, 215, 255)        channel 3 value >= road edge value
///   other road user     red (0, 0, I)               I = 90 + 165 * min(|channel 1|, 1)
///   ego                 green (0, I, 0)             I = 90 + 165 * min(|channel 5|, 1)
///   ego overlaps other  magenta (255, 0, 255)       (a collision in the picture)
/// Occupancy counts where channel 0 / 4 is >= 0.5; road users are drawn over the markings.
/// `grid` holds one grid of `spec` (7 x rows x cols floats, see grid_encoder.hpp);
/// `road_edge_value` is GridConfig::road_edge_value. Returns a CV_8UC3 image of
/// (rows * scale) x (cols * scale); kInvalidArgument for a null grid, a bad spec or a scale
/// outside [1, kMaxImageScale].
Result<cv::Mat> GridToImage(const float* grid, const GridSpec& spec, int scale, double road_edge_value = 1.0);

/// A grey-scale picture (CV_8UC1) of one channel (rows x cols floats): `lo` maps to 0 and `hi`
/// to 255, values beyond are saturated, NaN becomes 0. Requires lo < hi.
Result<cv::Mat> ChannelToImage(const float* channel, const GridSpec& spec, double lo, double hi, int scale);

/// A grey-scale picture (CV_8UC1) of a drivable-mask slice: free_probability as is (255 =
/// free, white). kInvalidArgument when the slice does not hold rows * cols values.
Result<cv::Mat> MaskSliceToImage(const MaskSlice& slice, const GridSpec& spec, int scale);

/// Writes an 8-bit image (CV_8UC1 or CV_8UC3) as PNG. kInvalidArgument for an empty image or
/// another depth (convert floats to 8 bit first: cv::imwrite would write them unscaled),
/// kNotFound when the file cannot be written (missing directory, no permission).
Status WritePng(const cv::Mat& image, const std::string& path);

/// Shorthands: the picture functions above followed by WritePng.
Status WriteGridPng(const float* grid, const GridSpec& spec, int scale, const std::string& path,
                    double road_edge_value = 1.0);
Status WriteChannelPng(const float* channel, const GridSpec& spec, double lo, double hi, int scale,
                       const std::string& path);
Status WriteMaskSlicePng(const MaskSlice& slice, const GridSpec& spec, int scale, const std::string& path);

}  // namespace curb::grid
