#include "curb/msgs/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>

namespace curb::msgs {

Status ToOccupancyGrid(const DrivableMask& mask, int slice_index, double resolution_m, wire::OccupancyGrid* out,
                       int max_cells) {
  if (slice_index < 0 || slice_index >= static_cast<int>(mask.slices.size())) {
    return InvalidArgumentError("slice " + std::to_string(slice_index) + " outside 0.." +
                                std::to_string(static_cast<int>(mask.slices.size()) - 1));
  }
  if (!(resolution_m >= 0.01 && resolution_m <= 10.0)) {
    return InvalidArgumentError("grid resolution " + std::to_string(resolution_m) + " m is outside 0.01..10 m");
  }
  const MaskSlice& s = mask.slices[static_cast<size_t>(slice_index)];
  const int rows = mask.spec.rows;
  const int cols = mask.spec.cols;
  const double res = mask.spec.resolution_m;
  if (rows <= 0 || cols <= 0 || !(res > 0.0) || s.free_probability.size() != static_cast<size_t>(rows) * cols) {
    return InvalidArgumentError("slice " + std::to_string(slice_index) + ": " +
                                std::to_string(s.free_probability.size()) + " cells for a " + std::to_string(rows) +
                                " x " + std::to_string(cols) + " grid");
  }
  if (!std::isfinite(s.origin.x_m) || !std::isfinite(s.origin.y_m) || !std::isfinite(s.origin.yaw_rad)) {
    return InvalidArgumentError("slice " + std::to_string(slice_index) + ": origin is not finite");
  }
  const double c = std::cos(s.origin.yaw_rad);
  const double sn = std::sin(s.origin.yaw_rad);
  const double half_l = 0.5 * cols * res;  // along the slice's yaw
  const double half_w = 0.5 * rows * res;  // across it
  // Footprint corners in the scene frame, and the grid that covers them.
  double x_min = s.origin.x_m, x_max = s.origin.x_m, y_min = s.origin.y_m, y_max = s.origin.y_m;
  for (const double a : {-half_l, half_l}) {
    for (const double b : {-half_w, half_w}) {
      const double x = s.origin.x_m + c * a - sn * b;
      const double y = s.origin.y_m + sn * a + c * b;
      x_min = std::min(x_min, x);
      x_max = std::max(x_max, x);
      y_min = std::min(y_min, y);
      y_max = std::max(y_max, y);
    }
  }
  const double r = resolution_m;
  const double ox = std::floor(x_min / r) * r;
  const double oy = std::floor(y_min / r) * r;
  const long width = std::max(1L, static_cast<long>(std::ceil((x_max - ox) / r - 1e-9)));
  const long height = std::max(1L, static_cast<long>(std::ceil((y_max - oy) / r - 1e-9)));
  if (width * height > max_cells) {
    return ResourceExhaustedError("grid of " + std::to_string(width) + " x " + std::to_string(height) +
                                  " cells exceeds " + std::to_string(max_cells));
  }
  out->header().stamp(TimeToWire(mask.stamp_s + s.t_s));
  out->header().frame_id(mask.frame_id);
  auto& info = out->info();
  info.map_load_time(TimeToWire(mask.stamp_s));
  info.resolution(static_cast<float>(r));
  info.width(static_cast<uint32_t>(width));
  info.height(static_cast<uint32_t>(height));
  info.origin().position().x(ox);
  info.origin().position().y(oy);
  info.origin().position().z(0.0);
  info.origin().orientation().x(0.0);
  info.origin().orientation().y(0.0);
  info.origin().orientation().z(0.0);
  info.origin().orientation().w(1.0);
  auto& data = out->data();
  data.assign(static_cast<size_t>(width * height), static_cast<int8_t>(-1));
  for (long j = 0; j < height; ++j) {
    const double dy = oy + (static_cast<double>(j) + 0.5) * r - s.origin.y_m;
    for (long i = 0; i < width; ++i) {
      const double dx = ox + (static_cast<double>(i) + 0.5) * r - s.origin.x_m;
      // Into the slice's frame: s_rel ahead along yaw, d_rel to the left (scene.hpp's convention:
      // cell (row, col) centre at s_rel = (col + 0.5 - cols/2) res, d_rel = (rows/2 - row - 0.5) res).
      const double s_rel = c * dx + sn * dy;
      const double d_rel = -sn * dx + c * dy;
      const double col_f = std::floor(s_rel / res + 0.5 * cols);
      const double row_f = std::floor(0.5 * rows - d_rel / res);
      if (col_f < 0 || col_f >= cols || row_f < 0 || row_f >= rows) continue;
      const std::uint8_t free = s.free_probability[static_cast<size_t>(row_f) * cols + static_cast<size_t>(col_f)];
      const int free_pct = static_cast<int>(std::lround(free * 100.0 / 255.0));
      data[static_cast<size_t>(j * width + i)] = static_cast<int8_t>(100 - free_pct);
    }
  }
  return Status::Ok();
}

}  // namespace curb::msgs
