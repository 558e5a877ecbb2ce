// A slice of a drivable area as the nav_msgs/OccupancyGrid that Nav2 reads: axis-aligned in
// the scene frame, so that a costmap layer that reads only info.origin.position (Nav2's static
// layer) places every cell right. Part of the conversion layer.
#pragma once

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/msgs/convert.hpp"

namespace curb::msgs {

/// Slice `slice_index` of `mask` resampled onto an axis-aligned grid of `resolution_m` cells in
/// the mask's frame (header.frame_id = mask.frame_id, header.stamp = mask.stamp_s + t_s):
/// - origin: identity orientation, position on a multiple of resolution_m, at the lower-left
///   corner of the smallest such grid that covers the slice's (rotated) footprint;
/// - data row-major from the origin (index j * width + i is the cell whose centre is at
///   origin + ((i + 0.5) r, (j + 0.5) r)): -1 (unknown) when that centre is outside the mask's
///   footprint, else 100 - round(free % of the mask cell under it), 0 = free, 100 = occupied.
/// kInvalidArgument when `slice_index` is out of range, the slice is inconsistent or
/// resolution_m is not in 0.01..10 m; kResourceExhausted when the grid would exceed `max_cells`.
Status ToOccupancyGrid(const DrivableMask& mask, int slice_index, double resolution_m, wire::OccupancyGrid* out,
                       int max_cells = 1 << 20);

}  // namespace curb::msgs
