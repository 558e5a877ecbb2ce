// The small model directory of tests/fuzz/data/small_model (networks of
// tests/unit/support/small_model_metadata.hpp, torch::manual_seed(1)). Includes libtorch: compiled
// by GCC (see CMakeLists.txt) and called by curb_fuzz_make_corpus.
#include <torch/torch.h>

#include <string>

#include "curb/model/networks.hpp"
#include "small_model_metadata.hpp"

namespace curb::fuzz {

Status WriteSmallModel(const std::string& dir) {
  torch::manual_seed(1);
  CURB_ASSIGN_OR_RETURN(std::shared_ptr<model::LearnedModel> m, model::CreateModel(testing::SmallModelMetadata()));
  return model::SaveModelDirectory(dir, *m);
}

}  // namespace curb::fuzz
