// Fuzz target: model.yaml. The input is written as model.yaml into a private temporary
// directory and read by ReadModelMetadata (it reads DIR/model.yaml), then checked against what
// curbd expects (CheckCompatible; the expected inputs are those of the shipped
// models/default/model.yaml, i.e. of grid::GridConfig{}) and written back (WriteModelMetadata,
// which `curb calibrate` does to a model it read).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "curb/model/model_metadata.hpp"
#include "fuzz_util.hpp"

namespace {

const curb::model::ExpectedInputs& Expected() {
  static const curb::model::ExpectedInputs expected = [] {
    auto md = curb::model::ReadModelMetadata(std::string(CURB_SOURCE_DIR) + "/models/default");
    if (!md.ok()) {
      std::fprintf(stderr, "models/default: %s\n", md.status().ToString().c_str());
      std::abort();
    }
    curb::model::ExpectedInputs e;
    e.grid = md->grid;
    e.channels = md->channels;
    e.normalisation = md->normalisation;
    e.horizon_s = md->horizon_s;
    e.slice_dt_s = md->slice_dt_s;
    return e;
  }();
  return expected;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  (void)Expected();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string dir = curb::fuzz::PrivateTempDir() + "/model";
  static const std::string out_dir = curb::fuzz::PrivateTempDir() + "/rewritten";
  static const bool made = [] {
    std::filesystem::create_directories(dir);
    std::filesystem::create_directories(out_dir);
    return true;
  }();
  (void)made;
  curb::fuzz::WriteFileOrDie(dir + "/model.yaml", data, size);
  auto md = curb::model::ReadModelMetadata(dir);
  if (!curb::fuzz::Stage("ReadModelMetadata", md.status())) return 0;
  if (!curb::fuzz::Stage("CheckCompatible", curb::model::CheckCompatible(*md, Expected()))) return 0;
  // What is read can be written and read back (curb calibrate rewrites model.yaml).
  if (!curb::fuzz::Stage("WriteModelMetadata", curb::model::WriteModelMetadata(out_dir, *md))) return 0;
  curb::fuzz::Stage("ReadModelMetadata(rewritten)", curb::model::ReadModelMetadata(out_dir).status());
  return 0;
}
