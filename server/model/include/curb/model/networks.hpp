// The libtorch modules of Curb's learned models and the model directory I/O.
// Includes <torch/torch.h>: include this header only from the few .cpp files that run or
// train the networks (it makes every translation unit that includes it slow to compile),
// never from public headers.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>

#include "curb/core/status.hpp"
#include "curb/model/model_metadata.hpp"
#include "curb/model/network_config.hpp"

namespace curb::model {

/// Encoder output of the VAE: mean and log-variance of the Gaussian latent, [N, latent].
struct LatentGaussian {
  torch::Tensor mean;
  torch::Tensor log_var;
};

/// The density model p (and the core of g): a convolutional VAE over [N, C, rows, cols].
class ConvVaeImpl : public torch::nn::Module {
 public:
  explicit ConvVaeImpl(const VaeArchitecture& arch);

  /// q(z | x).
  LatentGaussian Encode(const torch::Tensor& x);
  /// The reconstruction (linear output, same shape as the input) of latent codes [N, latent].
  torch::Tensor Decode(const torch::Tensor& z);
  /// z = mean + exp(log_var / 2) * eps (eps from torch's generator).
  static torch::Tensor Sample(const LatentGaussian& q);
  /// Per-sample reconstruction error [N]: sqrt of the mean over all elements of
  /// w * (x - reconstruction)^2 with the architecture's cell weights w (plain RMSE when
  /// score_centre_weight = 0).
  torch::Tensor Rmse(const torch::Tensor& x, const torch::Tensor& reconstruction) const;

  const VaeArchitecture& arch() const { return arch_; }

 private:
  VaeArchitecture arch_;
  torch::nn::Sequential encoder_{nullptr};
  torch::nn::Linear to_latent_{nullptr};
  torch::nn::Linear from_latent_{nullptr};
  torch::nn::Sequential decoder_{nullptr};
  int coarse_rows_ = 0;
  int coarse_cols_ = 0;
  torch::Tensor score_weight_;  // [1, 1, rows, cols], mean 1; undefined for plain RMSE
};
TORCH_MODULE(ConvVae);

/// KL(q(z|x) || N(0, I)) per sample, [N].
torch::Tensor KlToStandardNormal(const LatentGaussian& q);

/// Per-sample plain reconstruction RMSE over all elements, [N].
torch::Tensor ReconstructionRmse(const torch::Tensor& x, const torch::Tensor& reconstruction);

/// The OOD score of pairs [N, C, rows, cols] under a VAE (deterministic: decodes the latent
/// mean; ConvVaeImpl::Rmse), [N]. Larger = lower density.
torch::Tensor OodScore(ConvVae& vae, const torch::Tensor& x);

/// The constraint function g: the VAE plus a fully connected classifier on the latent mean
/// giving one logit of "free" (not constrained) per pair.
class ConstraintNetImpl : public torch::nn::Module {
 public:
  ConstraintNetImpl(const VaeArchitecture& vae, const ClassifierArchitecture& classifier);

  /// Logit of "free" from a latent mean, [N].
  torch::Tensor ClassifyLatent(const torch::Tensor& latent_mean);
  /// Logit of "free" for pairs [N, C, rows, cols], [N].
  torch::Tensor FreeLogit(const torch::Tensor& x);

  ConvVae& vae() { return vae_; }
  /// Copies the trained density model's weights into this g's VAE (the paper's initialisation).
  void InitialiseFrom(ConvVae& trained);

 private:
  ConvVae vae_{nullptr};
  torch::nn::Sequential classifier_{nullptr};
};
TORCH_MODULE(ConstraintNet);

/// The bin interpolation of DenseBinsAt for a batch of ego velocities, as tensors:
/// channels [N, 4] (int64) and weights [N, 4] (float).
struct DenseBinTensors {
  torch::Tensor channels;
  torch::Tensor weights;
};
DenseBinTensors DenseBinTensorsAt(const DenseArchitecture& arch, const std::vector<double>& vs_mps,
                                  const std::vector<double>& vd_mps);

/// The dense drivable-area model (see DenseArchitecture): [N, 4, rows, cols] state grids to
/// one logit of "free" per ego cell and velocity bin. Its head is linear, so the logit at an
/// interpolated velocity is the head with interpolated weights: the per-cell path
/// (LogitsAtCells, training and Check) and the map path (MapsAt, DrivableArea) agree up to
/// float rounding.
class DenseNetImpl : public torch::nn::Module {
 public:
  explicit DenseNetImpl(const DenseArchitecture& arch);

  /// The head's input: [N, full_channels + in_channels, rows, cols].
  torch::Tensor Features(const torch::Tensor& x);
  /// Every bin's logit at selected cells: features [M, F, rows, cols], map [P] (int64, the
  /// map of each query), cells [P] (int64, row * cols + col) -> [P, num_bins].
  torch::Tensor HeadAtCells(const torch::Tensor& features, const torch::Tensor& map, const torch::Tensor& cells);
  /// The interpolated logit of each query at its velocity (bins from DenseBinTensorsAt), [P].
  /// Differentiable: training's loss reaches the (up to) four neighbouring bins.
  torch::Tensor LogitsAtCells(const torch::Tensor& features, const torch::Tensor& map, const torch::Tensor& cells,
                              const DenseBinTensors& bins);
  /// The same at continuous positions: rows_f / cols_f [P] in cell units (the cell (r, c)
  /// spans [r, r + 1) x [c, c + 1), its centre at r + 0.5, c + 0.5), the logit bilinearly
  /// interpolated between the four nearest cell centres (edge cells repeated beyond the map).
  /// Equal to LogitsAtCells at cell centres, continuous in between. Differentiable.
  torch::Tensor LogitsAtPoints(const torch::Tensor& features, const torch::Tensor& map, const torch::Tensor& rows_f,
                               const torch::Tensor& cols_f, const DenseBinTensors& bins);
  /// Full maps of every bin, [N, num_bins, rows, cols].
  torch::Tensor HeadMaps(const torch::Tensor& features);
  /// Full maps at one velocity (vs, vd), interpolated over the bins, [N, rows, cols].
  torch::Tensor MapsAt(const torch::Tensor& features, double vs_mps, double vd_mps);
  /// HeadMaps(Features(x)).
  torch::Tensor forward(const torch::Tensor& x);

  const DenseArchitecture& arch() const { return arch_; }

 private:
  torch::Tensor Patches(const torch::Tensor& features, const torch::Tensor& map, const torch::Tensor& cells) const;
  torch::Tensor HeadOfPatches(const torch::Tensor& patches, const DenseBinTensors& bins) const;

  DenseArchitecture arch_;
  torch::nn::ModuleList down_{nullptr};
  torch::nn::ModuleList context_{nullptr};
  torch::nn::ModuleList up_{nullptr};
  torch::nn::ConvTranspose2d to_full_{nullptr};
  torch::nn::Conv2d head_{nullptr};
};
TORCH_MODULE(DenseNet);

/// A loaded (or freshly trained) model: metadata and the three networks, in eval mode, and
/// g's distilled student when the directory has one (null otherwise; metadata.distilled set
/// exactly when it is not).
struct LearnedModel {
  ModelMetadata metadata;
  ConvVae density{nullptr};
  ConstraintNet constraint{nullptr};
  DenseNet dense{nullptr};
  DenseNet distilled{nullptr};
};

/// Builds the networks of `metadata`'s architectures (random initialisation): three, and the
/// distilled student when metadata.distilled is set.
Result<std::shared_ptr<LearnedModel>> CreateModel(const ModelMetadata& metadata);

/// torch::save / torch::load of one module; torch errors become kDataLoss naming the file
/// (a file from another architecture does not load: its tensor shapes differ).
Status SaveModule(torch::nn::Module& module, const std::string& path);
Status LoadModule(torch::nn::Module& module, const std::string& path);

/// Writes the weights of the networks (distilled.pt too when the model has a student) and model.yaml (with their checksums) into DIR,
/// creating it, so that a kill at any moment leaves DIR holding either the old model or the new
/// one, never a mix: the new files are written into a sibling staging directory
/// (".<name>.staging-<pid>"), which also receives hard links to everything else DIR holds
/// (checkpoints, logs, reports), and is then swapped with DIR in one renameat2(RENAME_EXCHANGE);
/// the old model is removed afterwards. A staging directory left by a killed writer is removed
/// by the next save. kDataLoss / kInternal on I/O failure.
Status SaveModelDirectory(const std::string& dir, LearnedModel& model);

/// Reads model.yaml, checks it against `expected` (kFailedPrecondition on a mismatch),
/// verifies the weight checksums and loads the weights (kDataLoss for a missing, corrupt or
/// mismatched file). Never throws.
Result<std::shared_ptr<LearnedModel>> LoadModelDirectory(const std::string& dir, const ExpectedInputs& expected);

/// Sets libtorch's intra-op threads to `threads` (Curb uses 1: the convolutions run in
/// oneDNN/OpenBLAS; more torch threads oversubscribe a 2-core machine).
void ConfigureTorchThreads(int threads);

/// Sets the size of OpenBLAS's thread pool, process-wide (1: every BLAS call runs on its calling
/// thread only). Found at run time (openblas_set_num_threads), so that any BLAS behind libtorch
/// links; returns false when the loaded BLAS is not OpenBLAS (nothing was set).
bool SetBlasThreads(int threads);

}  // namespace curb::model
