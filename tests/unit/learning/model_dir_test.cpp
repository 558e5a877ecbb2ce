// Model directory: save/load round trip, and refusal of mismatched or corrupt models.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <random>
#include <thread>

#include "curb/model/learned_oracle.hpp"
#include "curb/model/networks.hpp"
#include "../support/small_model_metadata.hpp"

namespace curb::model {
namespace {

namespace fs = std::filesystem;


class ModelDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("curb_model_dir_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
    torch::manual_seed(3);
    auto m = CreateModel(curb::testing::SmallModelMetadata());
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    model_ = *m;
    ASSERT_TRUE(SaveModelDirectory(dir_, *model_).ok());
  }
  void TearDown() override { fs::remove_all(dir_); }

  void RewriteYaml(const std::string& from, const std::string& to) {
    const std::string path = dir_ + "/model.yaml";
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    const auto pos = text.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    text.replace(pos, from.size(), to);
    std::ofstream(path) << text;
  }

  std::string dir_;
  std::shared_ptr<LearnedModel> model_;
};

TEST_F(ModelDirTest, RoundTripGivesIdenticalOutputs) {
  auto loaded = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::rand({3, 7, 32, 128});
  EXPECT_TRUE(torch::equal(OodScore(model_->density, x), OodScore((*loaded)->density, x)));
  EXPECT_TRUE(torch::equal(model_->constraint->FreeLogit(x), (*loaded)->constraint->FreeLogit(x)));
  const torch::Tensor xd = torch::rand({2, 4, 32, 128});
  EXPECT_TRUE(torch::equal(model_->dense->forward(xd), (*loaded)->dense->forward(xd)));
  EXPECT_EQ((*loaded)->metadata.vae.channels, (std::vector<int>{8, 16}));
  EXPECT_DOUBLE_EQ((*loaded)->metadata.ood_threshold, 0.05);
  EXPECT_EQ((*loaded)->metadata.training_config, "seed: 1\n");
  EXPECT_EQ((*loaded)->metadata.weight_checksums.size(), 3u);
}

TEST_F(ModelDirTest, RefusesAnotherFormatVersion) {
  RewriteYaml("format_version: 3", "format_version: 99");
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("format_version 99"), std::string::npos) << r.status().message();
  // Version 2 (before the fallback thresholds) needs retraining.
  RewriteYaml("format_version: 99", "format_version: 2");
  r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("retrain"), std::string::npos) << r.status().message();
}

// The fallback thresholds of the relaxed check round-trip; a missing one, or one above its
// strict threshold, is refused naming the key.
TEST_F(ModelDirTest, FallbackThresholdsRoundTripAndMustNotExceedTheStrictOnes) {
  auto plain = ReadModelMetadata(dir_);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  ModelMetadata md = *plain;
  md.free_logit_threshold = 1.5;
  md.fallback_free_logit_threshold = -1.25;
  md.dense_free_logit_threshold = 0.5;
  md.dense_fallback_free_logit_threshold = 0.5;
  ASSERT_TRUE(WriteModelMetadata(dir_, md).ok());
  auto back = ReadModelMetadata(dir_);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_DOUBLE_EQ(back->fallback_free_logit_threshold, -1.25);
  EXPECT_DOUBLE_EQ(back->dense_fallback_free_logit_threshold, 0.5);
  md.fallback_free_logit_threshold = 2.0;
  ASSERT_TRUE(WriteModelMetadata(dir_, md).ok());
  auto above = ReadModelMetadata(dir_);
  ASSERT_FALSE(above.ok());
  EXPECT_EQ(above.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(above.status().message().find("thresholds.fallback_free_logit"), std::string::npos)
      << above.status().message();
  md.fallback_free_logit_threshold = -1.25;
  ASSERT_TRUE(WriteModelMetadata(dir_, md).ok());
  RewriteYaml("dense_fallback_free_logit: 0.5", "");
  auto missing = ReadModelMetadata(dir_);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(missing.status().message().find("dense_fallback_free_logit"), std::string::npos)
      << missing.status().message();
}

// A distilled student (curb distill) round-trips with its thresholds and checksum; a model
// without one refuses the learned_distilled backend naming `curb distill`; a distilled
// architecture without its weight checksum, or a student file deleted, is refused.
TEST_F(ModelDirTest, DistilledStudentRoundTripsAndIsRequiredByItsBackend) {
  auto without = LoadLearnedOracle(dir_, "learned_distilled");
  ASSERT_FALSE(without.ok());
  EXPECT_EQ(without.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(without.status().message().find("curb distill"), std::string::npos) << without.status().message();

  torch::manual_seed(5);
  model_->metadata.distilled = model_->metadata.dense;
  model_->metadata.distilled_free_logit_threshold = 0.75;
  model_->metadata.distilled_fallback_free_logit_threshold = -0.5;
  model_->distilled = DenseNet(*model_->metadata.distilled);
  model_->distilled->eval();
  ASSERT_TRUE(SaveModelDirectory(dir_, *model_).ok());
  auto loaded = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  ASSERT_TRUE((*loaded)->distilled);
  torch::NoGradGuard no_grad;
  const torch::Tensor xd = torch::rand({2, 4, 32, 128});
  EXPECT_TRUE(torch::equal(model_->distilled->forward(xd), (*loaded)->distilled->forward(xd)));
  EXPECT_FALSE(torch::equal(model_->dense->forward(xd), (*loaded)->distilled->forward(xd)));
  EXPECT_DOUBLE_EQ((*loaded)->metadata.distilled_free_logit_threshold, 0.75);
  EXPECT_DOUBLE_EQ((*loaded)->metadata.distilled_fallback_free_logit_threshold, -0.5);
  EXPECT_EQ((*loaded)->metadata.weight_checksums.size(), 4u);
  EXPECT_EQ(ModelVariants((*loaded)->metadata).back(), LearnedVariant::kDistilled);
  auto oracle = LoadLearnedOracle(dir_, "learned_distilled");
  ASSERT_TRUE(oracle.ok()) << oracle.status().ToString();
  EXPECT_EQ((*oracle)->name(), "learned_distilled");

  const std::string yaml_path = dir_ + "/model.yaml";
  std::stringstream ss;
  ss << std::ifstream(yaml_path).rdbuf();
  const std::string original = ss.str();
  const auto line = original.find("  distilled.pt: ");
  ASSERT_NE(line, std::string::npos);
  std::ofstream(yaml_path) << original.substr(0, line) + original.substr(original.find('\n', line) + 1);
  auto unlisted = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(unlisted.ok());
  EXPECT_EQ(unlisted.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(unlisted.status().message().find("distilled.pt"), std::string::npos) << unlisted.status().message();

  std::ofstream(yaml_path) << original;
  fs::remove(dir_ + "/distilled.pt");
  auto missing = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(missing.status().message().find("distilled.pt"), std::string::npos) << missing.status().message();
}

TEST_F(ModelDirTest, RefusesAnotherGridSpec) {
  grid::GridConfig other;
  other.spec.resolution_m = 0.25;
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(other));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("grid spec"), std::string::npos) << r.status().message();
}

TEST_F(ModelDirTest, RefusesAnotherChannelOrderOrNormalisation) {
  RewriteYaml("others_vs, others_vd", "others_vd, others_vs");
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("channel order"), std::string::npos) << r.status().message();
  RewriteYaml("others_vd, others_vs", "others_vs, others_vd");
  grid::GridConfig other;
  other.vs_scale_mps = 40.0;
  r = LoadModelDirectory(dir_, ExpectedInputsFor(other));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("vs_scale_mps"), std::string::npos) << r.status().message();
}

TEST_F(ModelDirTest, RefusesCorruptOrMissingWeights) {
  {
    std::fstream f(dir_ + "/g.pt", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
  }
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("g.pt"), std::string::npos) << r.status().message();
  fs::remove(dir_ + "/dense.pt");
  fs::remove(dir_ + "/g.pt");
  r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("missing"), std::string::npos) << r.status().message();
}

TEST_F(ModelDirTest, TruncatedWeightsWithMatchingChecksumAreDataLossNotACrash) {
  // A file that is not a torch archive at all, with model.yaml updated to its checksum: the
  // torch loader itself must fail cleanly.
  std::ofstream(dir_ + "/vae.pt", std::ios::binary | std::ios::trunc) << "not a zip archive";
  auto fp = FingerprintFile(dir_ + "/vae.pt");
  ASSERT_TRUE(fp.ok());
  RewriteYaml(model_->metadata.weight_checksums.at("vae.pt"), fp->hash);
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("vae.pt"), std::string::npos) << r.status().message();
}

TEST_F(ModelDirTest, CorruptMetadataIsDataLossAndMissingKeysAreNamed) {
  RewriteYaml("grid:", "grid: [unclosed");
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(r.status().message().find("model.yaml"), std::string::npos) << r.status().message();
  fs::remove(dir_ + "/model.yaml");
  r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
}

// `curb calibrate`'s record of where the thresholds came from survives a write and a read, a
// model without one reads as without, and a malformed record is refused naming the key.
TEST_F(ModelDirTest, RecalibrationRecordRoundTripsAndAMalformedOneIsNamed) {
  auto plain = ReadModelMetadata(dir_);
  ASSERT_TRUE(plain.ok()) << plain.status().ToString();
  EXPECT_FALSE(plain->recalibration.has_value());
  ModelMetadata md = *plain;
  RecalibrationRecord rec;
  rec.data_fingerprint = "0123456789abcdef";
  rec.data_files = {{"us101_crwin_02.csv", "7b254ca079c4090a", 250245}, {"us101_crwin_16.csv", "7ccb0d7f3ad4211e", 136483}};
  rec.consistent_only = true;
  rec.demos = 812;
  rec.source_revision = "b0e939c";
  rec.created_utc = "2026-12-12T23:50:00Z";
  md.recalibration = rec;
  md.free_logit_threshold = -0.75;
  md.fallback_free_logit_threshold = -0.75;
  ASSERT_TRUE(WriteModelMetadata(dir_, md).ok());
  auto back = ReadModelMetadata(dir_);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  ASSERT_TRUE(back->recalibration.has_value());
  EXPECT_EQ(back->recalibration->data_fingerprint, rec.data_fingerprint);
  ASSERT_EQ(back->recalibration->data_files.size(), 2u);
  EXPECT_EQ(back->recalibration->data_files[1].name, "us101_crwin_16.csv");
  EXPECT_EQ(back->recalibration->data_files[1].size_bytes, 136483u);
  EXPECT_TRUE(back->recalibration->consistent_only);
  EXPECT_EQ(back->recalibration->demos, 812);
  EXPECT_EQ(back->recalibration->source_revision, "b0e939c");
  EXPECT_EQ(back->recalibration->created_utc, rec.created_utc);
  EXPECT_DOUBLE_EQ(back->free_logit_threshold, -0.75);
  // The weights are untouched: the model still loads.
  EXPECT_TRUE(LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{})).ok());
  RewriteYaml("demos: 812", "demos: many");
  auto bad = ReadModelMetadata(dir_);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("recalibration"), std::string::npos) << bad.status().message();
}

TEST_F(ModelDirTest, LoadLearnedOracleRefusesUnknownVariant) {
  auto o = LoadLearnedOracle(dir_, "learned_fancy");
  ASSERT_FALSE(o.ok());
  EXPECT_EQ(o.status().code(), StatusCode::kInvalidArgument);
  auto ok = LoadLearnedOracle(dir_, "learned_dense");
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ((*ok)->name(), "learned_dense");
}

// Saving over an existing model keeps what else the directory holds (checkpoints, logs,
// reports), replaces the model, and leaves no staging directory behind.
TEST_F(ModelDirTest, SavingOverAModelKeepsTheOtherFilesAndLeavesNoStaging) {
  fs::create_directories(dir_ + "/checkpoint/000001");
  std::ofstream(dir_ + "/checkpoint/000001/state.yaml") << "phase: vae\n";
  std::ofstream(dir_ + "/eval_heldout.json") << "{}\n";
  const std::string leftover = (fs::path(dir_).parent_path() / ("." + fs::path(dir_).filename().string() +
                                                                ".staging-1")).string();
  fs::create_directories(leftover);  // as a writer killed before its swap leaves it
  torch::manual_seed(11);
  auto other = CreateModel(curb::testing::SmallModelMetadata());
  ASSERT_TRUE(other.ok());
  ASSERT_TRUE(SaveModelDirectory(dir_ + "/", **other).ok());
  EXPECT_TRUE(fs::exists(dir_ + "/checkpoint/000001/state.yaml"));
  EXPECT_TRUE(fs::exists(dir_ + "/eval_heldout.json"));
  EXPECT_FALSE(fs::exists(leftover));
  for (const auto& e : fs::directory_iterator(fs::path(dir_).parent_path())) {
    EXPECT_EQ(e.path().filename().string().find("." + fs::path(dir_).filename().string() + ".staging-"),
              std::string::npos) << e.path();
  }
  auto loaded = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::rand({2, 7, 32, 128});
  EXPECT_TRUE(torch::equal((*other)->constraint->FreeLogit(x), (*loaded)->constraint->FreeLogit(x)));
}

// A writer killed at any moment of saving over a model leaves a directory that loads (the old
// model or the new one), never a mix that the checksums refuse.
TEST_F(ModelDirTest, AWriterKilledWhileSavingOverAModelLeavesALoadableModel) {
  std::mt19937 rng(5);
  int replaced = 0;  // rounds in which the writer swapped in at least one new model
  std::map<std::string, std::string> last = model_->metadata.weight_checksums;
  for (int round = 0; round < 12; ++round) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      for (int i = 0;; ++i) {
        torch::manual_seed(static_cast<std::uint64_t>(100 + i));
        auto m = CreateModel(curb::testing::SmallModelMetadata());
        if (!m.ok() || !SaveModelDirectory(dir_, **m).ok()) _exit(3);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(5, 400)(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer failed on its own, status " << status;
    auto loaded = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
    ASSERT_TRUE(loaded.ok()) << "round " << round << ": " << loaded.status().ToString();
    if ((*loaded)->metadata.weight_checksums != last) ++replaced;
    last = (*loaded)->metadata.weight_checksums;
  }
  EXPECT_GT(replaced, 0) << "the writer never completed a save: the kills tested nothing";
}

}  // namespace
}  // namespace curb::model
