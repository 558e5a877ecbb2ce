// Test support: model metadata with small networks, quick to build, train for a few steps and
// save in unit tests.
#pragma once

#include <string>
#include <vector>

#include "curb/model/learned_oracle.hpp"

namespace curb::testing {

/// Sizes of the small networks; the defaults are the smallest the tests use.
struct SmallModelSizes {
  std::vector<int> vae_channels = {8, 16};  ///< VAE encoder channels (latent dim 8).
  std::vector<int> classifier_hidden = {8};
  std::vector<int> dense_channels = {8, 8};  ///< Dense model, one context layer.
};

/// Metadata for the paper's grid (the expected inputs of grid::GridConfig{}) with networks of
/// `sizes`, an OOD threshold of 0.05 at quantile 0.95 and fixed provenance fields (fingerprint,
/// source revision, training config), as a saved model directory needs them.
inline model::ModelMetadata SmallModelMetadata(const SmallModelSizes& sizes = {}) {
  model::ModelMetadata md;
  const model::ExpectedInputs e = model::ExpectedInputsFor(grid::GridConfig{});
  md.grid = e.grid;
  md.channels = e.channels;
  md.normalisation = e.normalisation;
  md.vae.channels = sizes.vae_channels;
  md.vae.latent_dim = 8;
  md.classifier.hidden = sizes.classifier_hidden;
  md.dense.channels = sizes.dense_channels;
  md.dense.context_layers = 1;
  md.ood_threshold = 0.05;
  md.ood_quantile = 0.95;
  md.data_fingerprint = "0123456789abcdef";
  md.source_revision = "test";
  md.training_config = "seed: 1\n";
  return md;
}

}  // namespace curb::testing
