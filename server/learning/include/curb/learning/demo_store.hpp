// Demonstrations prepared for learning: the recordings (owning the roads), every
// demonstration, and per demonstration the Frenet states the grids are made of (the expert
// ego and the others at every slice time), plus labelled state-action pairs that refer to
// them. Grids are encoded on demand (a few tens of microseconds each) rather than stored.
#pragma once

#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/grid/grid_encoder.hpp"
#include "curb/road/frenet_scene.hpp"

namespace curb::learning {

/// All demonstrations of a set of recording files.
struct DemoStore {
  std::vector<Recording> recordings;
  std::vector<Demonstration> demos;
  std::vector<int> recording_index;                            ///< Per demo: its recording.
  std::vector<std::vector<std::vector<FrenetAgentState>>> others;  ///< [demo][slice] others at t_k.
  std::vector<std::vector<FrenetAgentState>> expert;           ///< [demo][slice] the expert ego at t_k.
  std::vector<FrenetAgentState> ego_now;                       ///< [demo] the ego at t = 0.
  std::vector<std::string> data_paths;                         ///< Files loaded, in order.
  int dropped = 0;  ///< Demonstrations left out because their expert could not be sliced.

  /// The road of a demonstration's recording.
  const RoadModel& road(std::size_t demo) const {
    return recordings[static_cast<std::size_t>(recording_index[demo])].road;
  }
  /// Window names of the recordings, in load order.
  std::vector<std::string> WindowNames() const;
  /// Indices of the demonstrations whose window is in `windows`.
  std::vector<int> DemosOfWindows(const std::vector<std::string>& windows) const;
};

/// Loads every file (LoadRecording), builds its demonstrations and the per-slice states.
/// Errors of the loaders are returned with the file named; kInvalidArgument when two files
/// have the same window name (the split key) or no demonstration results.
Result<DemoStore> LoadDemoStore(const std::vector<std::string>& paths, const DemonstrationConfig& demo_config,
                                const grid::GridConfig& grid_config);

/// Where a labelled pair comes from.
enum class PairSource : std::uint8_t {
  kExpert = 0,   ///< The demonstration itself (label free).
  kPlanner = 1,  ///< The planner's solution with low density (label constrained), Algorithm 1.
  kObvious = 2,  ///< Beyond the paper: the ego placed onto another vehicle or off the road (constrained).
  /// Beyond the paper: a planner pair of a scene rare as a whole, above p_th but kept free of
  /// g's constrained label by expert_relative_margin: constrained for the dense model only.
  kPlannerRareScene = 3,
};

/// A state-action pair of demonstration `demo` at slice `slice`, with the ego at `ego`.
struct LabelledPair {
  int demo = 0;
  int slice = 0;
  FrenetAgentState ego;
  bool free = true;
  PairSource source = PairSource::kExpert;
  int iteration = 0;  ///< Algorithm 1 iteration that produced it (0 = before the loop).
};

/// The expert pairs (free) of the given demonstrations, every slice.
std::vector<LabelledPair> ExpertPairs(const DemoStore& store, std::span<const int> demos);

/// Encodes the pair grids of `pairs` (7 x rows x cols each, consecutive) into `out`.
Status EncodePairs(const DemoStore& store, const grid::GridEncoder& encoder, std::span<const LabelledPair> pairs,
                   float* out);

/// The dense model's inputs (the 4 state channels, 4 x rows x cols each, in the MaskSlice
/// frame of the pair's slice; the pair's ego enters only through its cell and velocity) and
/// the flat target cell (row * cols + col) of each pair, or -1 when the pair's ego lies
/// outside its slice's mask.
Status EncodeDenseSamples(const DemoStore& store, const grid::GridEncoder& encoder,
                          std::span<const LabelledPair> pairs, float* inputs, std::vector<int>& cells);

/// Beyond the paper: `per_demo` physically obvious constrained pairs per demonstration, at
/// random slices 1..n-1: alternately the ego centred (with some jitter) on another vehicle
/// within the grid, and the ego with a footprint corner 0.3-3.3 m beyond the left or right road
/// edge. Seeded.
std::vector<LabelledPair> ObviousConstrainedPairs(const DemoStore& store, std::span<const int> demos, int per_demo,
                                                  std::mt19937_64& rng);

/// Beyond the paper: `per_demo` constrained pairs per demonstration at the boundary of a
/// collision, where ObviousConstrainedPairs (deep overlaps) says nothing: at a random slice
/// 1..n-1, the ego (the expert's state, moved) just touching a logged other within 25 m / 7 m,
/// its footprint overlapping that other's by `min_overlap_m`..`max_overlap_m` (uniform)
/// behind, in front of, left or right of it (uniform), offset along the contact by at most
/// 40 % of the other's extent. A demonstration without such an other at the drawn slice gives
/// no pair. Seeded.
std::vector<LabelledPair> ContactConstrainedPairs(const DemoStore& store, std::span<const int> demos, int per_demo,
                                                  double min_overlap_m, double max_overlap_m,
                                                  std::mt19937_64& rng);

/// Figure 2's "too close" variant of an expert pair: the nearest other at that slice moved
/// directly in front of the ego (same d) with `gap_m` between the ego's front and its rear.
/// Returns false (and leaves `out_others` untouched) when there is no other at that slice.
bool TooCloseOthers(const DemoStore& store, int demo, int slice, double gap_m,
                    std::vector<FrenetAgentState>& out_others);

/// The value at quantile q in [0, 1] (linear interpolation between order statistics);
/// NaN for an empty input.
double Quantile(std::vector<double> values, double q);

}  // namespace curb::learning
