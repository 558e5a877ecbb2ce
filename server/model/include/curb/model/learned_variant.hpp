// The two learned models of a model directory, by one name each: g (the constraint function of
// the pairs, backend "learned") and the dense drivable-area model (backend "learned_dense").
// Everything that differs between them by name only (backend/variant string, the short name of
// the logs and reports, the model.yaml thresholds, the seed step) is looked up here.
#pragma once

#include <array>
#include <optional>
#include <string_view>

#include "curb/model/model_metadata.hpp"

namespace curb::model {

enum class LearnedVariant { kG, kDense };

/// Both variants, g first (the order of training, evaluation and calibration).
inline constexpr std::array<LearnedVariant, 2> kLearnedVariants = {LearnedVariant::kG, LearnedVariant::kDense};

/// The backend / oracle variant name: "learned" or "learned_dense".
constexpr const char* BackendName(LearnedVariant v) {
  return v == LearnedVariant::kDense ? "learned_dense" : "learned";
}

/// The short name of logs and reports: "g" or "dense" (report keys "g_free_logit_threshold", ...).
constexpr const char* ShortName(LearnedVariant v) { return v == LearnedVariant::kDense ? "dense" : "g"; }

/// The variant of a backend name ("learned" | "learned_dense"); nullopt for any other name.
constexpr std::optional<LearnedVariant> ParseLearnedVariant(std::string_view backend) {
  if (backend == "learned") return LearnedVariant::kG;
  if (backend == "learned_dense") return LearnedVariant::kDense;
  return std::nullopt;
}

/// The step of SeedFor(seed, phase, step) of the per-variant phases: 0 for g, 1 for the dense model.
constexpr int SeedStep(LearnedVariant v) { return v == LearnedVariant::kDense ? 1 : 0; }

/// The strict free-logit threshold of the variant: free_logit_threshold or dense_free_logit_threshold.
inline double& FreeLogitThreshold(ModelMetadata& md, LearnedVariant v) {
  return v == LearnedVariant::kDense ? md.dense_free_logit_threshold : md.free_logit_threshold;
}
inline double FreeLogitThreshold(const ModelMetadata& md, LearnedVariant v) {
  return v == LearnedVariant::kDense ? md.dense_free_logit_threshold : md.free_logit_threshold;
}

/// The fallback (relaxed) threshold of the variant: fallback_free_logit_threshold or
/// dense_fallback_free_logit_threshold.
inline double& FallbackFreeLogitThreshold(ModelMetadata& md, LearnedVariant v) {
  return v == LearnedVariant::kDense ? md.dense_fallback_free_logit_threshold : md.fallback_free_logit_threshold;
}
inline double FallbackFreeLogitThreshold(const ModelMetadata& md, LearnedVariant v) {
  return v == LearnedVariant::kDense ? md.dense_fallback_free_logit_threshold : md.fallback_free_logit_threshold;
}

}  // namespace curb::model
