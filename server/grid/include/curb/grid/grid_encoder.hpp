// Ego-centric dynamic occupancy grids (the paper, Sec. III-B and IV): the state-action pairs
// that the density model, the constraint function g and the learning loop consume.
//
// Layout of one grid: float32, CHW, kNumChannels x rows x cols (default 7 x 32 x 128), 0.5 m
// per cell. The grid is centred on the EGO's Frenet position (s_e, d_e) at the grid's time
// slice, with its axes along the road:
//   row r (0 = leftmost)  : cell centre at d_rel = +rows/2*res - (r + 0.5) * res  (+8 m ... -8 m)
//   col c (0 = rearmost)  : cell centre at s_rel = -cols/2*res + (c + 0.5) * res  (-32 m ... +32 m)
// where s_rel = s - s_e and d_rel = d - d_e. The ego's centre is the corner shared by rows
// 15/16 and cols 63/64 of the default grid.
//
// Channels (index = Channel value):
//   0 kOthersOccupancy  1 inside the footprint of another road user, else 0
//   1 kOthersVs         vs / vs_scale_mps of that road user (absolute, along the road), else 0
//   2 kOthersVd         vd / vd_scale_mps of that road user (absolute, left positive), else 0
//   3 kLaneMarkings     road_edge_value (1.0) on road edges, divider_value (0.5) on lane
//                       dividers, else 0; one-cell-wide lines
//   4 kEgoOccupancy     1 inside the ego's footprint (always at the centre), else 0
//   5 kEgoVs            ego vs / vs_scale_mps over the ego's footprint, else 0
//   6 kEgoVd            ego vd / vd_scale_mps over the ego's footprint, else 0
// Channels 0-3 are the state, 4-6 the action. Velocities are NOT clipped: a vehicle faster than
// vs_scale_mps gives values above 1.
//
// Footprints are oriented boxes of the agents' real length and width, rotated by their heading
// relative to the road tangent, drawn in the (s, d) plane (exact for a straight road; on a
// curve of curvature k a box at lateral offset d is stretched along s by 1/(1 - k d), below
// 0.4 % on US-101). A cell belongs to a footprint when its CENTRE lies inside the box
// (half-open on the far sides, so boxes that tile the plane never share a cell): the occupied
// area equals the box area on average over sub-cell positions, at every heading. Where
// footprints of others overlap, the velocities of the later one in `others` win.
//
// Time slices: a state-action sequence has num_slices grids at t_k = k * slice_dt_s
// (default 11 at 0..5 s), stored slice after slice (num_slices * floats_per_grid() floats).
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "curb/core/config_reader.hpp"
#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/road/frenet_scene.hpp"
#include "curb/road/road_model.hpp"

namespace curb::grid {

/// Channel indices of a grid (see the file comment for their contents).
enum Channel : int {
  kOthersOccupancy = 0,
  kOthersVs = 1,
  kOthersVd = 2,
  kLaneMarkings = 3,
  kEgoOccupancy = 4,
  kEgoVs = 5,
  kEgoVd = 6,
};

/// Number of channels of a grid, of its state part (channels 0-3) and of its action part (4-6).
inline constexpr int kNumChannels = 7;
inline constexpr int kNumStateChannels = 4;
inline constexpr int kNumActionChannels = 3;

/// The encoder's parameters. Defaults are the paper's grid and the project's conventions.
struct GridConfig {
  GridSpec spec;                  ///< 32 x 128 cells of 0.5 m; rows and cols must be even.
  double vs_scale_mps = 30.0;     ///< Velocity along the road that maps to 1.0 (channels 1, 5).
  double vd_scale_mps = 5.0;      ///< Lateral velocity that maps to 1.0 (channels 2, 6).
  double road_edge_value = 1.0;   ///< Value of road-edge cells in channel 3.
  double divider_value = 0.5;     ///< Value of lane-divider cells in channel 3 (solid or dashed).
  int num_slices = 11;            ///< Grids per state-action sequence (t_0 .. t_{n-1}).
  double slice_dt_s = 0.5;        ///< Time between slices.
  /// Others whose logged/predicted future ends this long before a slice time are still
  /// extrapolated at constant velocity; beyond it they are left out (OthersAt).
  double max_extrapolation_s = 0.5;

  /// OK when every field is in range; else kInvalidArgument naming the field.
  Status Validate() const;
};

/// Reads a GridConfig from the current mapping of `reader` (keys: rows, cols, resolution_m,
/// vs_scale_mps, vd_scale_mps, road_edge_value, divider_value, num_slices, slice_dt_s,
/// max_extrapolation_s; all optional, defaults as above). Range errors are recorded in
/// `reader` (reported by its Finish()); cross-field checks are left to Validate().
void ReadGridConfig(ConfigReader& reader, GridConfig& config);

/// Loads a GridConfig from a YAML file holding the keys above at its root (strict: unknown
/// keys are errors), validated.
Result<GridConfig> LoadGridConfig(const std::string& path);

/// Rasterises state-action pairs into grids. Immutable; Encode* may be called concurrently
/// from several threads. Every Encode* overwrites all floats it is documented to write (no
/// need to clear `out`), and validates its inputs first: a NaN/inf field or a non-positive
/// length/width of the ego or of any other gives kInvalidArgument naming the agent (index and
/// id) and the field, and leaves `out` unspecified. Agents wholly outside the window are
/// skipped; partly outside ones are clipped.
class GridEncoder {
 public:
  /// An encoder with the default GridConfig.
  GridEncoder();
  /// An encoder for `config`; kInvalidArgument when config.Validate() fails.
  static Result<GridEncoder> Create(const GridConfig& config);

  const GridConfig& config() const { return config_; }
  /// rows * cols.
  std::size_t floats_per_channel() const { return plane_; }
  /// kNumChannels * rows * cols (7 * 32 * 128 = 28672 by default).
  std::size_t floats_per_grid() const { return kNumChannels * plane_; }
  /// num_slices * floats_per_grid().
  std::size_t floats_per_sequence() const { return static_cast<std::size_t>(config_.num_slices) * floats_per_grid(); }

  /// One full grid (channels 0-6) for the ego's Frenet state `ego` and the others' Frenet
  /// states `others` at the same time (others must not contain the ego). Writes
  /// floats_per_grid() floats to `out`.
  Status Encode(const FrenetAgentState& ego, std::span<const FrenetAgentState> others, const RoadModel& road,
                float* out) const;
  /// The state part only (channels 0-3, placed relative to `ego`'s position); writes
  /// kNumStateChannels * rows * cols floats.
  Status EncodeState(const FrenetAgentState& ego, std::span<const FrenetAgentState> others, const RoadModel& road,
                     float* out) const;
  /// The action part only (channels 4-6: the ego's footprint at the centre with its
  /// velocities); writes kNumActionChannels * rows * cols floats.
  Status EncodeAction(const FrenetAgentState& ego, float* out) const;

  /// A sequence of grids: grid k from ego_per_slice[k] and others_per_slice[k]. Both spans
  /// must hold num_slices entries (kInvalidArgument otherwise). Writes floats_per_sequence().
  Status EncodeSequence(std::span<const FrenetAgentState> ego_per_slice,
                        std::span<const std::vector<FrenetAgentState>> others_per_slice, const RoadModel& road,
                        float* out) const;

  /// The expert's state-action sequence of a demonstration: the ego from demo.expert (which
  /// must hold num_slices points at t_k = k * slice_dt_s, within 1 ms; footprint size from
  /// demo.scene.ego), the others from OthersAt(demo.scene, road, t_k). `road` is the road of
  /// the demonstration's recording. Writes floats_per_sequence().
  Status EncodeDemonstration(const Demonstration& demo, const RoadModel& road, float* out) const;

  /// A candidate's state-action sequence: the candidate ego states at t_k (e.g. from
  /// EgoAtSlices on a planned trajectory) against the others of `scene` at t_k
  /// (OthersAt). Writes floats_per_sequence().
  Status EncodeCandidate(const Scene& scene, const RoadModel& road, std::span<const FrenetAgentState> ego_per_slice,
                         float* out) const;

 private:
  explicit GridEncoder(const GridConfig& config);
  void DrawMarkings(double ego_s_m, double ego_d_m, const RoadModel& road, float* channel) const;

  GridConfig config_;
  std::size_t plane_ = 0;
};

/// The others of `scene` at every slice time t_k = k * config.slice_dt_s, k < num_slices, in
/// the Frenet frame of `road` (OthersAt with config.max_extrapolation_s). Compute once per
/// scene and reuse for every candidate.
std::vector<std::vector<FrenetAgentState>> OthersAtSlices(const Scene& scene, const RoadModel& road,
                                                          const GridConfig& config);

/// The Frenet states of the ego (footprint of `ego`) following `trajectory` (scene frame,
/// t relative to the scene stamp) at every slice time t_k: the trajectory is interpolated
/// linearly between its points. kOutOfRange when it does not cover a slice time (naming the
/// slice), kInvalidArgument when its times are not strictly increasing or a value is NaN.
Result<std::vector<FrenetAgentState>> EgoAtSlices(const AgentState& ego, const Trajectory& trajectory,
                                                  const RoadModel& road, const GridConfig& config);

}  // namespace curb::grid
