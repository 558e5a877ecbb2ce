// The in-process learned constraint oracles: the paper's constraint function g ("learned")
// the dense drivable-area model ("learned_dense") and g distilled into a dense student
// ("learned_distilled"), behind the ConstraintOracle interface.
// No torch in this header: curbd and the CLI include it freely.
//
// Check ("learned"): every trajectory is interpolated at the slice times t_k = k * 0.5 s
// (k = 0..10) that it covers, the state-action pair grid of each (GridEncoder, others at t_k
// from their logged/predicted futures) is encoded and g gives a logit of "free"; a pair is
// constrained when the logit is below the model's free_logit threshold. The verdict's
// first_violation_index is the first trajectory point at or after the first constrained t_k,
// the margin the smallest logit over the evaluated slices minus the threshold. A relaxed
// check (CheckOptions::relaxed) compares against the model's fallback_free_logit threshold
// instead (dense_fallback_free_logit for "learned_dense"), margins relative to it. Trajectories covering no slice
// time (shorter than the slice step or outside 0..5 s) get kOutsideGrid; malformed ones
// (empty, NaN, non-increasing t) kInvalidInput.
// Check ("learned_dense"): the same slices, each pose looked up in the dense model's output
// for its slice (MaskSlice frame: the grid centred on the ego's constant-velocity prediction
// at t_k): one batched forward pass over the slices the poses need gives, per slice, the
// free-logit of every ego cell for every velocity bin of the model (DenseArchitecture); a
// pose's logit is the head at its cell, bilinearly interpolated over the bins at its own
// Frenet (vs, vd) (clamped to the outermost bins). An ego centre outside the map gives
// kOutsideGrid. With stop_at_first_violation, slices whose poses all belong to trajectories
// already outside an earlier map are not computed and later poses are not reported.
// Check ("learned_distilled"): as "learned_dense", with g's distilled student
// (curb/learning/distillation.hpp) in place of the dense model, its own thresholds
// (distilled_free_logit, distilled_fallback_free_logit), and, when its architecture has
// bilinear_position, each pose's logit interpolated bilinearly between the four nearest cell
// centres of its map (DenseNetImpl::LogitsAtPoints) instead of read at its cell. Its
// DrivableArea is the student's maps at its strict threshold.
// DrivableArea ("learned" and "learned_dense"): the dense model's 11 maps in the MaskSlice frame (one batched
// forward pass), each at the ego's CURRENT Frenet velocity (vs0, vd0) interpolated over the
// bins exactly as Check does (so a pose at slice k in cell c with velocity (vs0, vd0) gets the
// same logit from Check as the mask's cell c of slice k, up to float rounding):
// free_probability = 255 * sigmoid(logit - dense threshold); ood_score = the density VAE's
// reconstruction error (ConvVaeImpl::Rmse) of the scene's t_0 pair (the ego where it is now:
// no plan needed), out_of_distribution when above the model's p_th.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/grid/grid_encoder.hpp"
#include "curb/model/learned_variant.hpp"
#include "curb/model/model_metadata.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb::model {

struct LearnedModel;

/// Channel names of the 7 pair channels in grid order, as written to model.yaml.
const std::vector<std::string>& PairChannelNames();

/// What a model must have been trained with to be used with `grid` (spec, channel order,
/// normalisation constants, horizon).
ExpectedInputs ExpectedInputsFor(const grid::GridConfig& grid);

/// Tuning of the learned oracles.
struct LearnedOracleOptions {
  int batch_size = 128;  ///< Pairs per forward pass of g.
  /// g runs once per distinct (ego pose, slice) of a check: candidates whose poses at a slice
  /// are bit-identical (every planner candidate starts at the ego's pose, so slice 0 holds one
  /// pose for all of them) share that pose's logit. false: every pose is encoded and run.
  bool deduplicate_poses = true;
};

/// Loads DIR (see model_metadata.hpp) for the default grid and returns the oracle `variant`
/// ("learned" | "learned_dense" | "learned_distilled"). kInvalidArgument for another variant;
/// kFailedPrecondition for learned_distilled when DIR has no distilled student; the loader's
/// kNotFound / kFailedPrecondition / kDataLoss otherwise. Sets torch to 1 intra-op thread.
Result<std::unique_ptr<ConstraintOracle>> LoadLearnedOracle(const std::string& model_dir, const std::string& variant);

/// Same for an explicit grid configuration.
Result<std::unique_ptr<ConstraintOracle>> LoadLearnedOracle(const std::string& model_dir, const std::string& variant,
                                                            const grid::GridConfig& grid,
                                                            const LearnedOracleOptions& options = {});

/// An oracle over networks already in memory (shared, not copied: training code keeps
/// updating them between calls). kFailedPrecondition when the model does not fit `grid`.
Result<std::unique_ptr<ConstraintOracle>> MakeLearnedOracle(std::shared_ptr<LearnedModel> model,
                                                            const std::string& variant,
                                                            const grid::GridConfig& grid,
                                                            const LearnedOracleOptions& options = {});

/// The mask-slice frame of slice time t_s for a scene whose ego is at Frenet state `ego_now`:
/// the grid centre (s0 + vs0 * t, d0) (see MaskSlice in curb/core/scene.hpp).
FrenetAgentState MaskCentreAt(const FrenetAgentState& ego_now, double t_s);

/// The cell (row, col) of a mask grid centred on `centre` that contains the point (s, d),
/// or std::nullopt outside the grid.
std::optional<std::pair<int, int>> MaskCellOf(const GridSpec& spec, const FrenetAgentState& centre, double s_m,
                                              double d_m);

/// The continuous position (row_f, col_f) in cell units of the point (s, d) in a mask grid
/// centred on `centre` (the cell MaskCellOf gives is (floor(row_f), floor(col_f))), or
/// std::nullopt outside the grid.
std::optional<std::pair<double, double>> MaskPointOf(const GridSpec& spec, const FrenetAgentState& centre,
                                                     double s_m, double d_m);

/// The dense model's input for one slice: the 4 state channels (others occupancy / vs / vd,
/// lane markings) of the grid centred on `centre` (the slice's mask centre). No ego channels:
/// the model's output covers every ego cell and velocity bin. Writes 4 * rows * cols floats.
Status EncodeDenseInput(const grid::GridEncoder& encoder, const FrenetAgentState& centre,
                        std::span<const FrenetAgentState> others, const RoadModel& road, float* out);

}  // namespace curb::model
