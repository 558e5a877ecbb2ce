#include "curb/grid/grid_image.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "curb/grid/grid_encoder.hpp"

namespace curb::grid {
namespace {

constexpr int kRows = 32;
constexpr int kCols = 128;
constexpr std::size_t kPlane = kRows * kCols;

std::size_t At(int channel, int r, int c) { return channel * kPlane + static_cast<std::size_t>(r) * kCols + c; }

TEST(GridImageTest, ColoursAndOrientation) {
  std::vector<float> grid(kNumChannels * kPlane, 0.0f);
  grid[At(kLaneMarkings, 4, 10)] = 1.0f;   // road edge
  grid[At(kLaneMarkings, 12, 10)] = 0.5f;  // divider
  grid[At(kOthersOccupancy, 2, 100)] = 1.0f;
  grid[At(kOthersVs, 2, 100)] = 1.0f;      // fast other: bright red
  grid[At(kOthersOccupancy, 3, 100)] = 1.0f;
  grid[At(kOthersVs, 3, 100)] = 0.0f;      // standing other: dim red
  grid[At(kEgoOccupancy, 15, 63)] = 1.0f;
  grid[At(kEgoVs, 15, 63)] = 0.5f;
  grid[At(kEgoOccupancy, 16, 64)] = 1.0f;  // ego over another: magenta
  grid[At(kOthersOccupancy, 16, 64)] = 1.0f;
  const int scale = 3;
  const auto image = GridToImage(grid.data(), GridSpec{}, scale);
  ASSERT_TRUE(image.ok()) << image.status().ToString();
  ASSERT_EQ(image->type(), CV_8UC3);
  ASSERT_EQ(image->rows, kRows * scale);
  ASSERT_EQ(image->cols, kCols * scale);
  auto px = [&](int r, int c) { return image->at<cv::Vec3b>(r * scale + 1, c * scale + 1); };
  EXPECT_EQ(px(4, 10), cv::Vec3b(0, 215, 255));
  EXPECT_EQ(px(12, 10), cv::Vec3b(160, 160, 160));
  EXPECT_EQ(px(2, 100), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(px(3, 100), cv::Vec3b(0, 0, 90));
  EXPECT_EQ(px(15, 63), cv::Vec3b(0, 173, 0));
  EXPECT_EQ(px(16, 64), cv::Vec3b(255, 0, 255));
  EXPECT_EQ(px(0, 0), cv::Vec3b(0, 0, 0));
  // Every pixel of a cell's block has the cell's colour (nearest-neighbour upscaling).
  for (int dy = 0; dy < scale; ++dy)
    for (int dx = 0; dx < scale; ++dx) EXPECT_EQ(image->at<cv::Vec3b>(2 * scale + dy, 100 * scale + dx), px(2, 100));
}

TEST(GridImageTest, PngRoundTrip) {
  std::vector<float> channel(kPlane, 0.0f);
  channel[5 * kCols + 7] = 1.0f;
  channel[6 * kCols + 7] = 0.5f;
  channel[7 * kCols + 7] = 2.0f;                                       // saturates
  channel[8 * kCols + 7] = std::numeric_limits<float>::quiet_NaN();   // becomes lo
  const std::string path = std::string(CURB_BINARY_DIR) + "/grid_image_test_channel.png";
  ASSERT_TRUE(WriteChannelPng(channel.data(), GridSpec{}, 0.0, 1.0, 2, path).ok());
  const cv::Mat back = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(back.empty());
  ASSERT_EQ(back.type(), CV_8UC1);
  ASSERT_EQ(back.rows, 2 * kRows);
  EXPECT_EQ(back.at<std::uint8_t>(10, 14), 255);
  EXPECT_EQ(back.at<std::uint8_t>(12, 14), 128);
  EXPECT_EQ(back.at<std::uint8_t>(14, 15), 255);
  EXPECT_EQ(back.at<std::uint8_t>(16, 14), 0);
  EXPECT_EQ(back.at<std::uint8_t>(0, 0), 0);
  std::remove(path.c_str());
}

TEST(GridImageTest, MaskSlice) {
  MaskSlice slice;
  slice.free_probability.assign(kPlane, 255);
  slice.free_probability[3 * kCols + 4] = 0;
  const auto image = MaskSliceToImage(slice, GridSpec{}, 2);
  ASSERT_TRUE(image.ok());
  EXPECT_EQ(image->at<std::uint8_t>(6, 8), 0);
  EXPECT_EQ(image->at<std::uint8_t>(0, 0), 255);
  slice.free_probability.pop_back();
  EXPECT_EQ(MaskSliceToImage(slice, GridSpec{}, 2).status().code(), StatusCode::kInvalidArgument);
}

TEST(GridImageTest, BadInputsAreErrors) {
  std::vector<float> grid(kNumChannels * kPlane, 0.0f);
  EXPECT_EQ(GridToImage(grid.data(), GridSpec{}, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(GridToImage(grid.data(), GridSpec{}, kMaxImageScale + 1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(GridToImage(nullptr, GridSpec{}, 1).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ChannelToImage(grid.data(), GridSpec{}, 1.0, 1.0, 1).status().code(), StatusCode::kInvalidArgument);
  // Float images are refused: cv::imwrite would write them unscaled.
  const cv::Mat floats(4, 4, CV_32F, cv::Scalar(0.5));
  const Status st = WritePng(floats, std::string(CURB_BINARY_DIR) + "/never_written.png");
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  const Status missing_dir =
      WriteGridPng(grid.data(), GridSpec{}, 1, std::string(CURB_BINARY_DIR) + "/no/such/dir/grid.png");
  EXPECT_EQ(missing_dir.code(), StatusCode::kNotFound) << missing_dir.ToString();
}

}  // namespace
}  // namespace curb::grid
