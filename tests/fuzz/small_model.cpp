// The small model directory of tests/fuzz/data/small_model (networks of
// tests/unit/support/small_model_metadata.hpp plus a distilled student, torch::manual_seed(1)). Includes libtorch: compiled
// by GCC (see CMakeLists.txt) and called by curb_fuzz_make_corpus.
#include <torch/torch.h>

#include <string>

#include "curb/model/networks.hpp"
#include "small_model_metadata.hpp"

namespace curb::fuzz {

Status WriteSmallModel(const std::string& dir) {
  torch::manual_seed(1);
  model::ModelMetadata md = testing::SmallModelMetadata();
  // A distilled student as `curb distill` adds one (the dense architecture, read bilinearly), so
  // that the loader's distilled.pt path is fuzzed too.
  model::DenseArchitecture student = md.dense;
  student.bilinear_position = true;
  md.distilled = student;
  md.distilled_free_logit_threshold = 0.5;
  md.distilled_fallback_free_logit_threshold = -0.5;
  CURB_ASSIGN_OR_RETURN(std::shared_ptr<model::LearnedModel> m, model::CreateModel(md));
  return model::SaveModelDirectory(dir, *m);
}

}  // namespace curb::fuzz
