// The in-process learned constraint oracles: the paper's constraint function g ("learned")
// and the dense drivable-area model ("learned_dense"), behind the ConstraintOracle interface.
// No torch in this header: curbd and the CLI include it freely.
//
// Check ("learned"): every trajectory is interpolated at the slice times t_k = k * 0.5 s
// (k = 0..10) that it covers, the state-action pair grid of each (GridEncoder, others at t_k
// from their logged/predicted futures) is encoded and g gives a logit of "free"; a pair is
// constrained when the logit is below the model's free_logit threshold. The verdict's
// first_violation_index is the first trajectory point at or after the first constrained t_k,
// the margin the smallest logit over the evaluated slices. Trajectories covering no slice
// time (shorter than the slice step or outside 0..5 s) get kOutsideGrid; malformed ones
// (empty, NaN, non-increasing t) kInvalidInput.
// Check ("learned_dense"): the same slices, but each pair is looked up in the dense model's
// map of its slice (MaskSlice frame; the ego's speed planes of the map are the pair's vs
// rounded to the configured bin and vd = 0 by default, so pairs of similar speed share one
// map: ~10 maps per slice for the planner's 91 candidates); an ego centre outside the map
// gives kOutsideGrid.
// DrivableArea (both variants): the dense model's 11 maps in the MaskSlice frame (one batched
// forward pass, speed planes from the ego's current Frenet velocity), free_probability =
// 255 * sigmoid(logit); ood_score = the density VAE's reconstruction error (ConvVaeImpl::Rmse) of the scene's t_0
// pair (the ego where it is now: no plan needed), out_of_distribution when above the
// model's p_th.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/grid/grid_encoder.hpp"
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
  int batch_size = 128;            ///< Pairs per forward pass of g.
  double dense_vs_bin_mps = 2.0;   ///< Bin of vs in the dense Check, m/s.
  /// Bin of vd in the dense Check, m/s; 0 puts vd = 0 into every map (one map per vs bin).
  double dense_vd_bin_mps = 0.0;
};

/// Loads DIR (see model_metadata.hpp) for the default grid and returns the oracle `variant`
/// ("learned" | "learned_dense"). kInvalidArgument for another variant; the loader's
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

/// The dense model's input for one slice: channels 0-3 the state grid centred on `centre`
/// (others and markings), channels 4 and 5 constant planes vs / vs_scale and vd / vd_scale of
/// the ego. Writes 6 * rows * cols floats.
Status EncodeDenseInput(const grid::GridEncoder& encoder, const FrenetAgentState& centre, double ego_vs_mps,
                        double ego_vd_mps, std::span<const FrenetAgentState> others, const RoadModel& road,
                        float* out);

}  // namespace curb::model
