// Architectures of Curb's learned models, as plain structs (no torch): the density model p
// (a convolutional VAE), the constraint function g (the same VAE plus a classifier on the
// latent, the paper's Fig. 1) and the dense drivable-area model (fully convolutional).
// They are part of the model directory's model.yaml and of config/train.yaml.
#pragma once

#include <string>
#include <vector>

#include "curb/core/config_reader.hpp"
#include "curb/core/status.hpp"

namespace curb::model {

/// The convolutional VAE over C x rows x cols state-action grids.
/// Encoder: a patchifying convolution (kernel = stride = patch) to channels[0], then one
/// 3x3 stride-2 convolution per further entry of `channels`, then a linear layer to the mean
/// and log-variance of a Gaussian latent. Decoder: the mirror image with transposed
/// convolutions. rows and cols must be divisible by patch * 2^(channels.size() - 1).
struct VaeArchitecture {
  int in_channels = 7;
  int rows = 32;
  int cols = 128;
  int patch = 4;
  std::vector<int> channels = {32, 64, 64};
  int latent_dim = 32;
  /// Weighting of the reconstruction error (training loss and OOD score): per cell weight
  /// 1 + score_centre_weight * exp(-(dr^2 / (2 sr^2) + dc^2 / (2 sc^2))) around the grid centre
  /// (the ego), normalised to mean 1. 0 gives the paper's plain RMSE over the grid.
  double score_centre_weight = 0.0;
  double score_sigma_rows = 6.0;   ///< sr, cells.
  double score_sigma_cols = 16.0;  ///< sc, cells.
};

/// The fully connected classifier of g on the latent mean: hidden layers (ReLU) then one
/// logit of "free" (not constrained).
struct ClassifierArchitecture {
  std::vector<int> hidden = {64};
};

/// The dense drivable-area model: input = the 4 state channels of a mask slice (others
/// occupancy / vs / vd, lane markings; no ego channels); encoder of 4x4 stride-2 convolutions
/// (channels), `context_layers` dilated 3x3 residual convolutions at the coarsest scale,
/// decoder of transposed convolutions with skip connections, a transposed convolution to
/// `full_channels` features at full resolution, and a linear 3x3 head on [those features,
/// the input] with one output channel per ego velocity bin: channel i_vs * |vd_bins| + i_vd
/// is the logit of "free" for an ego centred on each cell moving at (vs_bins_mps[i_vs],
/// vd_bins_mps[i_vd]) in the Frenet frame. Between bins the logit is bilinear in (vs, vd)
/// (DenseBinWeights), clamped to the outermost bins.
struct DenseArchitecture {
  int in_channels = 4;
  int rows = 32;
  int cols = 128;
  std::vector<int> channels = {16, 32, 32};
  int context_layers = 2;
  int full_channels = 16;  ///< Width of the full-resolution decoder features.
  /// Centres of the velocity bins, m/s, strictly increasing.
  std::vector<double> vs_bins_mps = {0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24};
  std::vector<double> vd_bins_mps = {-2, -1, 0, 1, 2};
  /// How a pose's logit is read from its slice's map: false = the head at the cell holding the
  /// pose's centre (the dense model); true = bilinear between the four nearest cell centres
  /// (DenseNetImpl::LogitsAtPoints; the distilled student, which follows g's sub-cell changes).
  /// YAML key `bilinear_position`, written only when true.
  bool bilinear_position = false;

  /// Output channels = |vs_bins| * |vd_bins|.
  int num_bins() const { return static_cast<int>(vs_bins_mps.size() * vd_bins_mps.size()); }
};

/// The bilinear interpolation of the dense model's bins at one ego velocity: the logit is
/// sum_j weight[j] * logit[channel[j]]. Exact at a bin centre (one weight 1), linear between
/// neighbouring centres, and clamped outside the grid (the outermost bin's value). Weights
/// are >= 0 and sum to 1; unused entries have weight 0.
struct DenseBinWeights {
  int channel[4] = {0, 0, 0, 0};
  double weight[4] = {1, 0, 0, 0};
};

/// The interpolation weights of (vs_mps, vd_mps) over `arch`'s bins (NaN is treated as the
/// lowest bin; callers reject non-finite speeds before).
DenseBinWeights DenseBinsAt(const DenseArchitecture& arch, double vs_mps, double vd_mps);

/// Reads an architecture from a YAML section (keys as the field names); errors name the key.
void ReadVaeArchitecture(ConfigReader& reader, VaeArchitecture& arch);
void ReadClassifierArchitecture(ConfigReader& reader, ClassifierArchitecture& arch);
void ReadDenseArchitecture(ConfigReader& reader, DenseArchitecture& arch);

/// Checks the divisibility and positivity rules above; kInvalidArgument naming the field.
Status ValidateVaeArchitecture(const VaeArchitecture& arch);
Status ValidateClassifierArchitecture(const ClassifierArchitecture& arch);
Status ValidateDenseArchitecture(const DenseArchitecture& arch);

/// YAML flow text of an architecture (e.g. "{in_channels: 7, rows: 32, ...}"), readable by
/// the Read functions.
std::string ToYaml(const VaeArchitecture& arch);
std::string ToYaml(const ClassifierArchitecture& arch);
std::string ToYaml(const DenseArchitecture& arch);

}  // namespace curb::model
