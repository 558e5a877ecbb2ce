// Distillation of the constraint function g into a dense student (beyond the paper, GitHub
// issue 17): the "learned_distilled" backend. g judges one state-action pair per forward pass
// (a check of the planner's 91 candidates is ~1,000 passes); the student has the dense model's
// architecture (one forward pass per slice gives a logit for every ego cell and velocity bin)
// and is trained to reproduce g's free-logit, not the paper's labels:
//
//   1. Teacher pairs (TeacherPairs): for every training demonstration, the poses the planner
//      asks about at serving time (each of its candidates at t_1 .. t_n-1) and the expert's own,
//      each scored once by g (its logit).
//   2. Student training (TrainDistilled): per step `batch_slices` (demonstration, slice) maps,
//      one forward pass each, and the weighted Huber loss between the student's logit at every
//      teacher pose of that map (read as the learned_distilled Check reads it: bilinear between
//      cell centres with bilinear_position, else at the pose's cell; interpolated at its
//      (vs, vd)) and g's, clipped to +-logit_clip_abs. Initialised from the trained dense model
//      when asked.
//   3. Thresholds: the planner calibration of g and the dense model (curb/learning/calibration.hpp),
//      for the student's own logits.
//
// `curb distill` (DistillModel) runs the three on a trained model directory and adds
// distilled.pt and its thresholds to it; the other networks are left as they are.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/demo_store.hpp"
#include "curb/model/networks.hpp"
#include "curb/planner/frenet_planner.hpp"

namespace curb::learning {

/// config/distill.yaml: the student's training.
struct DistillConfig {
  int epochs = 6;                   ///< Passes over the training maps.
  int batch_slices = 16;            ///< (demonstration, slice) maps per gradient step.
  double learning_rate = 1e-3;      ///< Adam.
  double logit_clip_abs = 8.0;      ///< g's logits are clipped to +-this before the loss.
  double huber_delta = 1.0;         ///< Huber loss transition, in logits.
  int teacher_batch_size = 128;     ///< Pairs per forward pass of g while labelling.
  bool initialise_from_dense = true;  ///< Start from the trained dense model's weights.
  /// Read a pose's logit bilinearly between cell centres (DenseArchitecture::bilinear_position)
  /// rather than at its cell: g's grid is centred on the pose itself, so its logit changes
  /// within a cell.
  bool bilinear_position = true;
  /// Weight of a pose in the loss: 1 + boundary_weight * exp(-(g - t)^2 / (2 w^2)), t = g's
  /// strict threshold, w = boundary_width_logit: the poses near g's decision count more.
  double boundary_weight = 4.0;
  double boundary_width_logit = 1.5;
  /// A further factor on poses g constrains (below t) where the student is more lenient than g.
  double false_free_weight = 2.0;
  int torch_threads = 1;
  /// Validation demonstrations (every k-th, k = ceil(n / this)) whose poses measure the
  /// student's agreement with g after training.
  int agreement_demos = 250;
};

/// Loads a DistillConfig strictly (unknown keys and out-of-range values are kInvalidArgument
/// naming the file and key; a missing file kNotFound).
Result<DistillConfig> LoadDistillConfig(const std::string& path);
/// Same from text; `origin` names it in messages.
Result<DistillConfig> ParseDistillConfig(const std::string& yaml_text, const std::string& origin);

/// The teacher's judgement of the poses of some demonstrations, grouped by map: map m is the
/// (demo, slice) pair maps[m], its queries are begin[m] .. begin[m + 1] - 1.
struct TeacherSet {
  std::vector<std::pair<int, int>> maps;  ///< (demonstration, slice) of each map.
  std::vector<int> begin;                 ///< maps.size() + 1 offsets into the query arrays.
  std::vector<long> cell;                 ///< row * cols + col of the pose in its map (MaskCellOf).
  std::vector<float> row_f, col_f;        ///< Its continuous position in cell units (MaskPointOf).
  std::vector<double> vs_mps, vd_mps;     ///< The pose's Frenet velocity.
  std::vector<float> logit;               ///< g's free-logit of the pair.
  int outside = 0;                        ///< Poses outside their slice's mask (left out).
  std::size_t queries() const { return logit.size(); }
};

/// g's logits for every candidate of `planner` on each demonstration (its poses at slices 1 ..
/// n-1, EgoAtSlices) and the expert's poses there. Demonstrations whose candidates cannot be
/// generated are skipped (counted in `skipped` when given).
Result<TeacherSet> TeacherPairs(model::ConstraintNet& g, const DemoStore& store, const grid::GridEncoder& encoder,
                                const FrenetPlanner& planner, std::span<const int> demos, int batch_size,
                                int* skipped = nullptr);

/// The student's logits of a teacher set's queries, read as the learned_distilled Check reads
/// them (bilinear between cell centres when its architecture has bilinear_position, else at the
/// pose's cell; interpolated over the velocity bins), in query order.
Result<std::vector<float>> StudentLogits(model::DenseNet& student, const DemoStore& store,
                                         const grid::GridEncoder& encoder, const TeacherSet& set, int maps_per_pass);

/// How closely a student follows g on a teacher set, at g's threshold for both.
struct DistillationAgreement {
  double agreement_pct = 0.0;       ///< Same verdict (free / constrained) as g.
  double mean_abs_error = 0.0;      ///< |student - g| over clipped logits.
  double g_free_pct = 0.0;
  double student_free_pct = 0.0;
  std::size_t queries = 0;
};
DistillationAgreement MeasureAgreement(const TeacherSet& set, std::span<const float> student, double threshold,
                                       double logit_clip_abs);

/// Trains `student` on `set` (see the file comment); `seed` seeds the order of the maps;
/// `threshold` is g's strict threshold (the centre of the boundary weighting).
/// `log` receives one line per epoch.
Status TrainDistilled(model::DenseNet& student, const DemoStore& store, const grid::GridEncoder& encoder,
                      const TeacherSet& set, const DistillConfig& config, double threshold, std::uint64_t seed,
                      const std::function<void(const std::string&)>& log);

/// What `curb distill` is asked to do.
struct DistillOptions {
  std::string model_dir;                  ///< A trained model directory; distilled.pt is added to it.
  std::vector<std::string> data_paths;    ///< The windows the model was trained on (split as training did).
  std::string config_path;                ///< config/distill.yaml.
  std::function<void(const std::string&)> log;  ///< Progress lines (stdout when empty).
};

/// Teacher pairs on the model's training windows, the student's training, its planner
/// calibration on the validation windows (as `curb train` calibrates g and the dense model) and
/// its agreement with g there; then writes the model directory (SaveModelDirectory: atomic).
/// The split is the training config's (model.yaml): the same data give the same windows.
Status DistillModel(const DistillOptions& options);

}  // namespace curb::learning
