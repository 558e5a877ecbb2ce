// The model directory: what a trained Curb model is on disk and how it is checked before use.
//
//   DIR/model.yaml   this metadata (format_version, grid spec, channel order, normalisation,
//                    thresholds, architectures, data fingerprint, source revision, training
//                    config, checksums of the weight files, training reports)
//   DIR/vae.pt       density model p (torch::save of ConvVae)
//   DIR/g.pt         constraint function g (torch::save of ConstraintNet)
//   DIR/dense.pt     dense drivable-area model (torch::save of DenseNet)
//   DIR/distilled.pt optional: g distilled into a DenseNet (`curb distill`), present exactly when
//                    model.yaml has a `distilled` architecture
//
// Loading refuses a directory that does not match what the loading code computes:
// kFailedPrecondition for a format version, grid spec, channel order or normalisation
// mismatch, kDataLoss for missing, truncated or corrupt files (checksum or torch error),
// kInvalidArgument for malformed model.yaml fields (naming the key).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "curb/core/scene.hpp"
#include "curb/core/status.hpp"
#include "curb/model/network_config.hpp"

namespace curb::model {

/// The model.yaml format this code writes and reads. Bumped on incompatible changes:
/// 2 = the dense model takes the 4 state channels only and outputs one logit map per ego
/// velocity bin (DenseArchitecture::vs_bins_mps / vd_bins_mps); version 1 directories (one
/// map per forward pass with the ego's speed as input planes) are refused and need retraining.
/// 3 = thresholds.fallback_free_logit and dense_fallback_free_logit (the relaxed constraint
/// of CheckOptions::relaxed) are required; version 2 directories are refused.
inline constexpr int kModelFormatVersion = 3;

/// File names inside a model directory.
inline constexpr const char* kMetadataFile = "model.yaml";
inline constexpr const char* kVaeWeightsFile = "vae.pt";
inline constexpr const char* kConstraintWeightsFile = "g.pt";
inline constexpr const char* kDenseWeightsFile = "dense.pt";
inline constexpr const char* kDistilledWeightsFile = "distilled.pt";

/// One input data file of the training run and its content hash.
struct DataFileFingerprint {
  std::string name;   ///< File name (without directory).
  std::string hash;   ///< Fnv1a64 (curb/core/hash.hpp) of the file's bytes, 16 hex digits.
  std::uint64_t size_bytes = 0;
};

/// Where the free-logit thresholds came from when `curb calibrate` set them after training
/// (absent: from the training run's own calibration).
struct RecalibrationRecord {
  std::string data_fingerprint;             ///< Of the calibration data files (FingerprintFiles).
  std::vector<DataFileFingerprint> data_files;
  bool consistent_only = true;              ///< Only the consistent demonstrations were swept.
  int demos = 0;                            ///< Demonstrations swept (g; the dense model the same set).
  std::string source_revision;              ///< `git rev-parse HEAD` of the calibrating build.
  std::string created_utc;                  ///< ISO 8601 time of the calibration.
};

/// Everything model.yaml holds.
struct ModelMetadata {
  int format_version = kModelFormatVersion;
  GridSpec grid;                            ///< Rows, cols and resolution of every grid.
  std::vector<std::string> channels;        ///< Channel order of the pair grids (7).
  /// Normalisation constants of the grid encoder, by name (e.g. speed scale), so that a
  /// model trained with other constants is refused.
  std::map<std::string, double> normalisation;
  double horizon_s = 5.0;                   ///< Slices t_k = k * slice_dt_s up to horizon_s.
  double slice_dt_s = 0.5;

  VaeArchitecture vae;
  ClassifierArchitecture classifier;
  DenseArchitecture dense;
  /// The architecture of g's distilled student (a DenseNet, `curb distill`); absent when the
  /// directory has no distilled.pt.
  std::optional<DenseArchitecture> distilled;

  /// OOD threshold p_th on the reconstruction score (RMSE): a pair scoring above it is of
  /// low density ("p < p_th" in Algorithm 1).
  double ood_threshold = 0.0;
  double ood_quantile = 0.0;                ///< Quantile of the validation experts' scores used.
  /// A pair is free when g's free-logit is >= this (0 = probability 0.5; training may
  /// calibrate it on the validation experts, see ConstraintTrainConfig::expert_free_quantile).
  double free_logit_threshold = 0.0;
  /// The same for the dense model's logits.
  double dense_free_logit_threshold = 0.0;
  /// The relaxed constraint (CheckOptions::relaxed): a pair is free under it when g's
  /// free-logit is >= this; at most free_logit_threshold (equal: no relaxation). Training's
  /// planner calibration sets it (ConstraintTrainConfig::planner_calibration_fallback).
  double fallback_free_logit_threshold = 0.0;
  /// The same for the dense model (at most dense_free_logit_threshold).
  double dense_fallback_free_logit_threshold = 0.0;
  /// The same pair for the distilled student (model.yaml keys distilled_free_logit and
  /// distilled_fallback_free_logit, required exactly when `distilled` is set).
  double distilled_free_logit_threshold = 0.0;
  double distilled_fallback_free_logit_threshold = 0.0;

  std::string data_fingerprint;             ///< Fnv1a64 over the per-file hashes' hex text, in order.
  std::vector<DataFileFingerprint> data_files;
  std::string source_revision;              ///< `git rev-parse HEAD` at training time.
  std::string training_config;              ///< The training config file's text, verbatim.
  std::string created_utc;                  ///< ISO 8601 time of writing.
  /// Fnv1a64 of each weight file (16 hex digits), by file name.
  std::map<std::string, std::string> weight_checksums;
  /// Numbers measured by training (separation, agreement, rates), by name.
  std::map<std::string, double> reports;
  /// Set by `curb calibrate` (the thresholds above are then its own).
  std::optional<RecalibrationRecord> recalibration;
};

/// Fnv1a64 (curb/core/hash.hpp) of a file's bytes as 16 lower-case hex digits, and its size.
/// kNotFound when it cannot be opened, kDataLoss on a read error.
Result<DataFileFingerprint> FingerprintFile(const std::string& path);

/// Hashes every file and combines the per-file hashes (Fnv1a64 over their hex text, in the
/// given order) into one.
Result<std::pair<std::string, std::vector<DataFileFingerprint>>> FingerprintFiles(
    const std::vector<std::string>& paths);

/// Writes DIR/model.yaml (the directory must exist). kInternal/kDataLoss on I/O failure.
Status WriteModelMetadata(const std::string& dir, const ModelMetadata& metadata);

/// Reads DIR/model.yaml strictly (LoadConfig). kNotFound when it cannot be opened, kDataLoss
/// when it is not YAML or not a mapping, kFailedPrecondition for another format_version,
/// kInvalidArgument for missing, unknown or malformed keys (naming them).
Result<ModelMetadata> ReadModelMetadata(const std::string& dir);

/// What the loading code expects a model to have been trained with.
struct ExpectedInputs {
  GridSpec grid;
  std::vector<std::string> channels;
  std::map<std::string, double> normalisation;
  double horizon_s = 5.0;
  double slice_dt_s = 0.5;
};

/// kFailedPrecondition naming the first mismatch (grid spec, channels, normalisation,
/// horizon) between a model's metadata and the expected inputs, else OK. Also checks that the
/// architectures are valid and agree with the grid spec.
Status CheckCompatible(const ModelMetadata& metadata, const ExpectedInputs& expected);

/// Verifies that every weight file listed in weight_checksums exists in DIR and has that
/// checksum; kDataLoss naming the file otherwise.
Status VerifyWeightChecksums(const std::string& dir, const ModelMetadata& metadata);

}  // namespace curb::model
