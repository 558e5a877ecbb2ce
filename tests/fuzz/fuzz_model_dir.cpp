// Fuzz target: a model directory as curbd loads it (model::LoadLearnedOracle: model.yaml, the
// weight checksums, torch::load of the networks, the oracle). Links libtorch.
//
// The base directory is the small model of tests/fuzz/data/small_model (model.yaml + vae.pt,
// g.pt, dense.pt, distilled.pt; networks of tests/unit/support/small_model_metadata.hpp and a
// student, so that a load takes milliseconds, not the shipped model's ~0.1 s). Byte 0 of the
// input chooses:
//   bit 0 clear: the rest is model.yaml, the weights are the small model's intact files;
//   bit 0 set:   the rest replaces one weight file (bits 2-3: vae.pt, g.pt, dense.pt,
//                distilled.pt; corrupted, truncated or foreign bytes) and model.yaml is the small
//                model's, so that the checksums refuse it (what protects curbd from a damaged file);
//   bit 4:       variant learned_distilled; else bit 1: learned_dense; else learned.
// CURB_FUZZ_TORCH_LOAD=1: model.yaml gets the replaced file's checksum, so that the bytes reach
// torch::load. That fuzzes libtorch 1.13's reader, not Curb, and it crashes (a SEGV in
// torch::jit::ScriptTypeParser on a damaged archive: tests/fuzz/known/libtorch/): off by default.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "curb/model/learned_oracle.hpp"
#include "curb/model/model_metadata.hpp"
#include "fuzz_util.hpp"

namespace {

namespace fs = std::filesystem;
namespace model = curb::model;

const char* const kWeightFiles[] = {model::kVaeWeightsFile, model::kConstraintWeightsFile, model::kDenseWeightsFile,
                                    model::kDistilledWeightsFile};

struct Base {
  std::string source;         // tests/fuzz/data/small_model
  std::string dir;            // the private working copy
  model::ModelMetadata metadata;
};

Base& TheBase() {
  static Base* base = [] {
    auto* b = new Base;
    b->source = std::string(CURB_SOURCE_DIR) + "/tests/fuzz/data/small_model";
    b->dir = curb::fuzz::PrivateTempDir() + "/model";
    auto md = model::ReadModelMetadata(b->source);
    if (!md.ok()) {
      std::fprintf(stderr, "%s: %s\n", b->source.c_str(), md.status().ToString().c_str());
      std::abort();
    }
    b->metadata = std::move(md).value();
    fs::create_directories(b->dir);
    return b;
  }();
  return *base;
}

bool TorchLoad() {
  static const bool on = [] {
    const char* v = std::getenv("CURB_FUZZ_TORCH_LOAD");
    return v != nullptr && *v != '\0' && *v != '0';
  }();
  return on;
}

void RestoreWeight(const Base& b, const char* file) {
  fs::copy_file(fs::path(b.source) / file, fs::path(b.dir) / file, fs::copy_options::overwrite_existing);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  Base& b = TheBase();
  for (const char* f : kWeightFiles) RestoreWeight(b, f);
  // The intact small model must load: else every input would stop before torch::load.
  fs::copy_file(fs::path(b.source) / model::kMetadataFile, fs::path(b.dir) / model::kMetadataFile,
                fs::copy_options::overwrite_existing);
  for (const char* variant : {"learned", "learned_dense", "learned_distilled"}) {
    auto oracle = model::LoadLearnedOracle(b.dir, variant);
    if (!oracle.ok()) {
      std::fprintf(stderr, "small model does not load as %s: %s\n", variant, oracle.status().ToString().c_str());
      std::abort();
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Base& b = TheBase();
  static int dirty = -1;  // the weight file last replaced, restored before the next input
  if (dirty >= 0) {
    RestoreWeight(b, kWeightFiles[dirty]);
    dirty = -1;
  }
  const std::uint8_t selector = data[0];
  const char* variant = (selector & 16) != 0 ? "learned_distilled" : (selector & 2) != 0 ? "learned_dense" : "learned";
  if ((selector & 1) == 0) {
    curb::fuzz::WriteFileOrDie(b.dir + "/" + model::kMetadataFile, data + 1, size - 1);
  } else {
    const int which = (selector >> 2) & 3;
    const std::string path = b.dir + "/" + kWeightFiles[which];
    curb::fuzz::WriteFileOrDie(path, data + 1, size - 1);
    dirty = which;
    model::ModelMetadata md = b.metadata;
    if (TorchLoad()) {
      auto fp = model::FingerprintFile(path);
      if (!fp.ok()) std::abort();
      md.weight_checksums[kWeightFiles[which]] = fp->hash;
    }
    if (!model::WriteModelMetadata(b.dir, md).ok()) std::abort();
  }
  auto oracle = model::LoadLearnedOracle(b.dir, variant);
  curb::fuzz::Stage(variant, oracle.status());
  return 0;
}
