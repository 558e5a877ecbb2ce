// The learned models of a model directory, by one name each: g (the constraint function of the
// pairs, backend "learned"), the dense drivable-area model (backend "learned_dense") and, when
// `curb distill` added it, g distilled into a dense student (backend "learned_distilled",
// curb/learning/distillation.hpp).
// Everything that differs between them by name only (backend/variant string, the short name of
// the logs and reports, the model.yaml thresholds, the seed step) is looked up here.
#pragma once

#include <array>
#include <optional>
#include <string_view>
#include <vector>

#include "curb/model/model_metadata.hpp"

namespace curb::model {

enum class LearnedVariant { kG, kDense, kDistilled };

/// The variants every model directory has, g first (the order of training, evaluation and
/// calibration). ModelVariants adds the distilled student where there is one.
inline constexpr std::array<LearnedVariant, 2> kLearnedVariants = {LearnedVariant::kG, LearnedVariant::kDense};

/// The variants of a model directory with this metadata: kLearnedVariants, then kDistilled when
/// metadata.distilled is set.
inline std::vector<LearnedVariant> ModelVariants(const ModelMetadata& md) {
  std::vector<LearnedVariant> v(kLearnedVariants.begin(), kLearnedVariants.end());
  if (md.distilled) v.push_back(LearnedVariant::kDistilled);
  return v;
}

/// The backend / oracle variant name: "learned", "learned_dense" or "learned_distilled".
constexpr const char* BackendName(LearnedVariant v) {
  switch (v) {
    case LearnedVariant::kDense: return "learned_dense";
    case LearnedVariant::kDistilled: return "learned_distilled";
    case LearnedVariant::kG: break;
  }
  return "learned";
}

/// The short name of logs and reports: "g", "dense" or "distilled" (report keys
/// "g_free_logit_threshold", ...).
constexpr const char* ShortName(LearnedVariant v) {
  switch (v) {
    case LearnedVariant::kDense: return "dense";
    case LearnedVariant::kDistilled: return "distilled";
    case LearnedVariant::kG: break;
  }
  return "g";
}

/// The variant of a backend name ("learned" | "learned_dense" | "learned_distilled"); nullopt
/// for any other name.
constexpr std::optional<LearnedVariant> ParseLearnedVariant(std::string_view backend) {
  if (backend == "learned") return LearnedVariant::kG;
  if (backend == "learned_dense") return LearnedVariant::kDense;
  if (backend == "learned_distilled") return LearnedVariant::kDistilled;
  return std::nullopt;
}

/// The step of SeedFor(seed, phase, step) of the per-variant phases: 0 for g, 1 for the dense
/// model, 2 for the distilled student.
constexpr int SeedStep(LearnedVariant v) {
  return v == LearnedVariant::kDense ? 1 : v == LearnedVariant::kDistilled ? 2 : 0;
}

/// The strict free-logit threshold of the variant: free_logit_threshold,
/// dense_free_logit_threshold or distilled_free_logit_threshold.
inline double& FreeLogitThreshold(ModelMetadata& md, LearnedVariant v) {
  return v == LearnedVariant::kDense       ? md.dense_free_logit_threshold
         : v == LearnedVariant::kDistilled ? md.distilled_free_logit_threshold
                                           : md.free_logit_threshold;
}
inline double FreeLogitThreshold(const ModelMetadata& md, LearnedVariant v) {
  return FreeLogitThreshold(const_cast<ModelMetadata&>(md), v);
}

/// The fallback (relaxed) threshold of the variant: fallback_free_logit_threshold,
/// dense_fallback_free_logit_threshold or distilled_fallback_free_logit_threshold.
inline double& FallbackFreeLogitThreshold(ModelMetadata& md, LearnedVariant v) {
  return v == LearnedVariant::kDense       ? md.dense_fallback_free_logit_threshold
         : v == LearnedVariant::kDistilled ? md.distilled_fallback_free_logit_threshold
                                           : md.fallback_free_logit_threshold;
}
inline double FallbackFreeLogitThreshold(const ModelMetadata& md, LearnedVariant v) {
  return FallbackFreeLogitThreshold(const_cast<ModelMetadata&>(md), v);
}

}  // namespace curb::model
