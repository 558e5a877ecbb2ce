// Gradient steps and scoring of the three networks. Includes torch (via curb/model/networks.hpp):
// used by the training pipeline, the figures and the tests only.
#pragma once

#include <span>
#include <vector>

#include "curb/grid/grid_encoder.hpp"
#include "curb/learning/demo_store.hpp"
#include "curb/model/networks.hpp"

namespace curb::learning {

/// Losses of a VAE batch: total = reconstruction + beta * kl; reconstruction is the batch
/// mean of the per-pair RMSE, kl the batch mean of KL / kl_normaliser.
struct VaeLosses {
  double total = 0.0;
  double reconstruction = 0.0;
  double kl = 0.0;
  double beta = 0.0;
};

/// One Adam step of the density VAE on a batch [N, 7, rows, cols] (reparameterised sample).
VaeLosses VaeStep(model::ConvVae& vae, torch::optim::Optimizer& optimizer, const torch::Tensor& x, double beta,
                  double kl_normaliser);

/// The same losses without a gradient step, decoding the latent mean (deterministic).
VaeLosses VaeEvaluate(model::ConvVae& vae, const torch::Tensor& x, double beta, double kl_normaliser);

/// The grids of `pairs` as a tensor [N, 7, rows, cols] that owns its data (EncodePairs into
/// `buffer`, resized to fit, then copied). Errors of the encoding are returned.
Result<torch::Tensor> EncodeGrids(const DemoStore& store, const grid::GridEncoder& encoder,
                                  std::span<const LabelledPair> pairs, std::vector<float>& buffer);

/// OOD scores (reconstruction RMSE) of labelled pairs, encoded in batches.
Result<std::vector<double>> ScorePairs(model::ConvVae& vae, const DemoStore& store, const grid::GridEncoder& encoder,
                                       std::span<const LabelledPair> pairs, int batch_size);

/// Losses of a g batch (the paper's Eq. 2, batch-averaged): classification = binary cross
/// entropy of the free-logit (expert pairs free, constrained pairs constrained; the two
/// halves weighted equally); reconstruction and kl on the expert pairs only.
struct ConstraintLosses {
  double total = 0.0;
  double classification = 0.0;
  double reconstruction = 0.0;
  double kl = 0.0;
  double expert_free_rate = 0.0;        ///< Share of the expert pairs g calls free.
  double constrained_caught_rate = 0.0; ///< Share of the constrained pairs g calls constrained.
};

/// Weights of the auxiliary terms of g's loss.
struct ConstraintLossWeights {
  double reconstruction = 1.0;
  double kl = 1.0;
  double kl_normaliser = 28672.0;
  double free_logit_threshold = 0.0;
};

/// One Adam step of g on expert pairs (free) and constrained pairs (either may be empty).
/// `planner_free` (may be undefined or empty) are further free pairs: they join the experts
/// in the classification term only (reconstruction and KL stay on the experts).
ConstraintLosses ConstraintStep(model::ConstraintNet& g, torch::optim::Optimizer& optimizer,
                                const torch::Tensor& expert, const torch::Tensor& constrained,
                                const ConstraintLossWeights& weights, const torch::Tensor& planner_free = {});

/// g's free-logits of labelled pairs, encoded in batches.
Result<std::vector<double>> FreeLogits(model::ConstraintNet& g, const DemoStore& store,
                                       const grid::GridEncoder& encoder, std::span<const LabelledPair> pairs,
                                       int batch_size);

/// A training batch of the dense model: the state inputs [N, 4, rows, cols] of the samples'
/// slices, each sample's flat target cell [N] (int64, row * cols + col of the ego relative to
/// its slice's mask centre), its velocity bins (interpolation at the sample's own (vs, vd))
/// and its label [N] (1 = free). Samples whose ego lies outside its slice's mask are left out.
struct DenseBatch {
  torch::Tensor inputs;
  torch::Tensor cells;
  model::DenseBinTensors bins;
  torch::Tensor labels;
  int size() const { return inputs.defined() ? static_cast<int>(inputs.size(0)) : 0; }
};

/// Encodes `pairs` into a DenseBatch for `arch`'s bins (EncodeDenseSamples).
Result<DenseBatch> MakeDenseBatch(const DemoStore& store, const grid::GridEncoder& encoder,
                                  const model::DenseArchitecture& arch, std::span<const LabelledPair> pairs);

/// Losses of a dense batch: class-balanced binary cross entropy of the interpolated logit at
/// each sample's cell and velocity, and the share of samples classified correctly at logit 0.
struct DenseLosses {
  double bce = 0.0;
  double accuracy = 0.0;
};

/// The class-balanced BCE of a batch without a gradient step.
DenseLosses DenseEvaluate(model::DenseNet& dense, const DenseBatch& batch);

/// One Adam step of the dense model on a batch (the loss reaches the up to four bins
/// neighbouring each sample's velocity).
DenseLosses DenseStep(model::DenseNet& dense, torch::optim::Optimizer& optimizer, const DenseBatch& batch);

/// The dense model's logit at each pair's cell, interpolated at the pair's own (vs, vd) as the
/// learned_dense oracle's Check does (NaN when the ego lies outside its slice's mask). Pairs of
/// one demonstration and slice share one forward pass; up to `batch_size` slices per pass.
Result<std::vector<double>> DenseLogits(model::DenseNet& dense, const DemoStore& store,
                                        const grid::GridEncoder& encoder, std::span<const LabelledPair> pairs,
                                        int batch_size);

}  // namespace curb::learning
