#include "curb/grid/grid_image.hpp"

#include "curb/core/atomic_file.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "curb/grid/grid_encoder.hpp"

namespace curb::grid {
namespace {

Status CheckSpecAndScale(const GridSpec& spec, int scale) {
  if (spec.rows < 1 || spec.cols < 1 || spec.rows > 4096 || spec.cols > 4096) {
    return InvalidArgumentError("grid image: grid of " + std::to_string(spec.rows) + " x " +
                                std::to_string(spec.cols) + " cells is not drawable");
  }
  if (scale < 1 || scale > kMaxImageScale) {
    return InvalidArgumentError("grid image: scale " + std::to_string(scale) + " is outside [1, " +
                                std::to_string(kMaxImageScale) + "]");
  }
  return Status::Ok();
}

cv::Mat Upscale(const cv::Mat& image, int scale) {
  if (scale == 1) return image;
  cv::Mat out;
  cv::resize(image, out, cv::Size(), scale, scale, cv::INTER_NEAREST);
  return out;
}

std::uint8_t Brightness(float normalised_speed) {
  const float v = std::min(std::abs(std::isfinite(normalised_speed) ? normalised_speed : 0.0f), 1.0f);
  return static_cast<std::uint8_t>(90.0f + 165.0f * v + 0.5f);
}

}  // namespace

Result<cv::Mat> GridToImage(const float* grid, const GridSpec& spec, int scale, double road_edge_value) {
  if (grid == nullptr) return InvalidArgumentError("grid image: null grid");
  CURB_RETURN_IF_ERROR(CheckSpecAndScale(spec, scale));
  const std::size_t plane = static_cast<std::size_t>(spec.rows) * spec.cols;
  const float* others = grid + kOthersOccupancy * plane;
  const float* others_vs = grid + kOthersVs * plane;
  const float* markings = grid + kLaneMarkings * plane;
  const float* ego = grid + kEgoOccupancy * plane;
  const float* ego_vs = grid + kEgoVs * plane;
  const float edge = static_cast<float>(road_edge_value);
  cv::Mat image(spec.rows, spec.cols, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int r = 0; r < spec.rows; ++r) {
    auto* row = image.ptr<cv::Vec3b>(r);
    for (int c = 0; c < spec.cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * spec.cols + c;
      const bool is_other = others[i] >= 0.5f;
      const bool is_ego = ego[i] >= 0.5f;
      if (is_other && is_ego) {
        row[c] = cv::Vec3b(255, 0, 255);
      } else if (is_ego) {
        row[c] = cv::Vec3b(0, Brightness(ego_vs[i]), 0);
      } else if (is_other) {
        row[c] = cv::Vec3b(0, 0, Brightness(others_vs[i]));
      } else if (markings[i] >= edge && markings[i] > 0.0f) {
        row[c] = cv::Vec3b(0, 215, 255);
      } else if (markings[i] > 0.0f) {
        row[c] = cv::Vec3b(160, 160, 160);
      }
    }
  }
  return Upscale(image, scale);
}

Result<cv::Mat> ChannelToImage(const float* channel, const GridSpec& spec, double lo, double hi, int scale) {
  if (channel == nullptr) return InvalidArgumentError("grid image: null channel");
  CURB_RETURN_IF_ERROR(CheckSpecAndScale(spec, scale));
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
    return InvalidArgumentError("grid image: value range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                "] must be finite with lo < hi");
  }
  // A header over the caller's floats; convertTo only reads it.
  const cv::Mat values(spec.rows, spec.cols, CV_32F, const_cast<float*>(channel));
  cv::Mat finite = values.clone();
  cv::patchNaNs(finite, lo);
  cv::Mat grey;
  const double alpha = 255.0 / (hi - lo);
  finite.convertTo(grey, CV_8U, alpha, -lo * alpha);
  return Upscale(grey, scale);
}

Result<cv::Mat> MaskSliceToImage(const MaskSlice& slice, const GridSpec& spec, int scale) {
  CURB_RETURN_IF_ERROR(CheckSpecAndScale(spec, scale));
  const std::size_t plane = static_cast<std::size_t>(spec.rows) * spec.cols;
  if (slice.free_probability.size() != plane) {
    return InvalidArgumentError("grid image: mask slice at t = " + std::to_string(slice.t_s) + " s holds " +
                                std::to_string(slice.free_probability.size()) + " cells, expected " +
                                std::to_string(plane));
  }
  const cv::Mat grey(spec.rows, spec.cols, CV_8U, const_cast<std::uint8_t*>(slice.free_probability.data()));
  return Upscale(grey, scale).clone();
}

Status WritePng(const cv::Mat& image, const std::string& path) {
  if (image.empty()) return InvalidArgumentError("PNG " + path + ": empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    return InvalidArgumentError("PNG " + path + ": image must be 8-bit with 1 or 3 channels (convert floats first)");
  }
  std::vector<std::uint8_t> png;
  try {
    if (!cv::imencode(".png", image, png)) return InternalError("PNG " + path + ": cannot encode the image");
  } catch (const cv::Exception& e) {
    return InternalError("PNG " + path + ": cannot encode the image: " + e.what());
  }
  // Whole or not at all (curb/core/atomic_file.hpp).
  const Status written = WriteFileAtomically(path, std::string(png.begin(), png.end()));
  if (!written.ok()) return NotFoundError("PNG " + path + ": cannot write: " + written.message());
  return Status::Ok();
}

Status WriteGridPng(const float* grid, const GridSpec& spec, int scale, const std::string& path,
                    double road_edge_value) {
  CURB_ASSIGN_OR_RETURN(const cv::Mat image, GridToImage(grid, spec, scale, road_edge_value));
  return WritePng(image, path);
}

Status WriteChannelPng(const float* channel, const GridSpec& spec, double lo, double hi, int scale,
                       const std::string& path) {
  CURB_ASSIGN_OR_RETURN(const cv::Mat image, ChannelToImage(channel, spec, lo, hi, scale));
  return WritePng(image, path);
}

Status WriteMaskSlicePng(const MaskSlice& slice, const GridSpec& spec, int scale, const std::string& path) {
  CURB_ASSIGN_OR_RETURN(const cv::Mat image, MaskSliceToImage(slice, spec, scale));
  return WritePng(image, path);
}

}  // namespace curb::grid
