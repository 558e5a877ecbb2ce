// `curb train` resumes: a run stopped right after a checkpoint (TrainOptions::stop_after_checkpoints,
// which leaves OUT as a process killed at that moment would) and rerun gives the model of the
// uninterrupted run, bit for bit; a checkpoint of another config or other data is refused and a
// corrupt one is an error naming the file. Real NGSIM windows, config/train_ci.yaml.
#include <gtest/gtest.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <bit>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "curb/learning/demo_store.hpp"
#include "curb/learning/training_pipeline.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/model/networks.hpp"

namespace curb::learning {
namespace {
namespace fs = std::filesystem;

std::string SourcePath(const std::string& rel) { return std::string(CURB_SOURCE_DIR) + "/" + rel; }

const std::vector<std::string>& CiData() {
  static const std::vector<std::string> data = {SourcePath("data/ngsim/us101_crwin_02.csv"),
                                                SourcePath("data/ngsim/us101_crwin_03.csv")};
  return data;
}

// config/train_ci.yaml with `edit` applied to its YAML tree.
TrainConfig CiConfig(const std::function<void(YAML::Node&)>& edit = {}) {
  YAML::Node n = YAML::LoadFile(SourcePath("config/train_ci.yaml"));
  if (edit) edit(n);
  YAML::Emitter out;
  out << n;
  auto c = ParseTrainConfig(out.c_str(), "config/train_ci.yaml (edited by training_resume_test)");
  EXPECT_TRUE(c.ok()) << c.status().ToString();
  return c.ok() ? *c : TrainConfig{};
}

// The CI config with a checkpoint INSIDE every phase after which training continues: 2 VAE
// epochs, 3 Algorithm 1 iterations, 2 dense epochs. Checkpoints of a run, in order:
//   1 vae epoch 1 (phase 0, step 1)   2 vae epoch 2 (0, 2)    3 density calibrated (1, 0)
//   4 alg1 iteration 1 (1, 1)         5 iteration 2 (1, 2)    6 iteration 3 (1, 3)
//   7 g calibrated (2, 0)             8 dense epoch 1 (2, 1)  9 dense epoch 2 (2, 2)
//  10 done (3, 0)
TrainConfig ResumeConfig() {
  return CiConfig([](YAML::Node& n) {
    n["vae"]["epochs"] = 2;
    n["constraint"]["max_iterations"] = 3;
    n["dense"]["epochs"] = 2;
  });
}

struct CheckpointState {
  int phase = -1;
  int step = -1;
  fs::path files;  // the numbered directory state.yaml names
};

CheckpointState ReadState(const std::string& out) {
  const fs::path dir = fs::path(out) / "checkpoint";
  const YAML::Node n = YAML::LoadFile((dir / "state.yaml").string());
  return {n["phase"].as<int>(), n["step"].as<int>(), dir / n["files"].as<std::string>()};
}

// The entries of OUT/checkpoint/.
std::set<std::string> CheckpointEntries(const std::string& out) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(fs::path(out) / "checkpoint")) names.insert(e.path().filename().string());
  return names;
}

std::string ReadText(const fs::path& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

class TrainingResumeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::temp_directory_path() / ("curb_resume_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(root_);
  }

  // Runs the pipeline quietly into root_/name; stop_after as TrainOptions::stop_after_checkpoints.
  Result<TrainSummary> Train(const TrainConfig& config, const std::string& name, int stop_after,
                             const std::vector<std::string>& data = CiData(), bool resume = true) {
    TrainOptions o;
    o.data_paths = data;
    o.out_dir = Dir(name);
    o.resume = resume;
    o.stop_after_checkpoints = stop_after;
    o.log = [](const std::string&) {};
    return RunTraining(config, o);
  }

  // Runs into root_/name until the stop_after-th checkpoint of this call and checks that it
  // stopped there like a killed process: kCancelled, the checkpoint at (phase, step), no model.
  void TrainUntil(const TrainConfig& config, const std::string& name, int stop_after, int phase, int step) {
    auto r = Train(config, name, stop_after);
    ASSERT_FALSE(r.ok()) << name << ": expected a stop after checkpoint " << stop_after;
    ASSERT_EQ(r.status().code(), StatusCode::kCancelled) << r.status().ToString();
    EXPECT_NE(r.status().message().find("stopped after checkpoint"), std::string::npos) << r.status().ToString();
    EXPECT_FALSE(fs::exists(fs::path(Dir(name)) / "model.yaml"));
    EXPECT_FALSE(fs::exists(fs::path(Dir(name)) / "training_log.txt"));
    const CheckpointState s = ReadState(Dir(name));
    EXPECT_EQ(s.phase, phase) << name << " after " << stop_after << " checkpoints";
    EXPECT_EQ(s.step, step) << name << " after " << stop_after << " checkpoints";
    // state.yaml and its own files only: the previous checkpoint's are gone.
    EXPECT_EQ(CheckpointEntries(Dir(name)), (std::set<std::string>{"state.yaml", s.files.filename().string()}));
    EXPECT_TRUE(fs::exists(s.files / "vae.pt"));
    EXPECT_EQ(fs::exists(s.files / "optimizer.pt"), step > 0 && phase < 3) << "optimizer state inside a phase only";
  }

  std::string Dir(const std::string& name) const { return (root_ / name).string(); }

  fs::path root_;
};

// Bit patterns of doubles: equal vectors mean bitwise-identical outputs (NaN included).
std::vector<std::uint64_t> Bits(const std::vector<double>& v) {
  std::vector<std::uint64_t> b;
  for (double x : v) b.push_back(std::bit_cast<std::uint64_t>(x));
  return b;
}

// Both model directories hold the same model: thresholds, weights (checksums of the weight
// files), every report but the wall-clock ones, and bitwise-identical outputs of the density
// model, g and the dense model on real grids of the validation window.
void ExpectSameModel(const std::string& a_dir, const std::string& b_dir, const TrainConfig& config) {
  const model::ExpectedInputs expected = model::ExpectedInputsFor(config.grid);
  auto a = model::LoadModelDirectory(a_dir, expected);
  auto b = model::LoadModelDirectory(b_dir, expected);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  ASSERT_TRUE(b.ok()) << b.status().ToString();
  const model::ModelMetadata& ma = (*a)->metadata;
  const model::ModelMetadata& mb = (*b)->metadata;
  EXPECT_EQ(ma.ood_threshold, mb.ood_threshold);
  EXPECT_EQ(ma.free_logit_threshold, mb.free_logit_threshold);
  EXPECT_EQ(ma.dense_free_logit_threshold, mb.dense_free_logit_threshold);
  EXPECT_EQ(ma.fallback_free_logit_threshold, mb.fallback_free_logit_threshold);
  EXPECT_EQ(ma.dense_fallback_free_logit_threshold, mb.dense_fallback_free_logit_threshold);
  EXPECT_EQ(ma.weight_checksums, mb.weight_checksums);
  EXPECT_EQ(ma.data_fingerprint, mb.data_fingerprint);
  const std::set<std::string> wall_clock = {"train_wall_s_this_run",         "g_pairs_per_s",
                                            "dense_drivable_area_ms_median", "dense_drivable_area_ms_p99",
                                            "dense_check_ms_median",         "dense_check_ms_p99"};
  EXPECT_EQ(ma.reports.size(), mb.reports.size());
  for (const auto& [key, value] : ma.reports) {
    if (wall_clock.count(key)) continue;
    ASSERT_TRUE(mb.reports.count(key)) << key;
    EXPECT_EQ(value, mb.reports.at(key)) << key;
  }

  auto store = LoadDemoStore({CiData()[0]}, MakeDemonstrationConfig(config), config.grid);
  ASSERT_TRUE(store.ok()) << store.status().ToString();
  auto encoder = grid::GridEncoder::Create(config.grid);
  ASSERT_TRUE(encoder.ok());
  const std::vector<int> demos = {0, 7, 14, 21, 28};
  const std::vector<LabelledPair> pairs = ExpertPairs(*store, demos);
  ASSERT_EQ(pairs.size(), 55u);
  auto score_a = ScorePairs((*a)->density, *store, *encoder, pairs, 64);
  auto score_b = ScorePairs((*b)->density, *store, *encoder, pairs, 64);
  auto g_a = FreeLogits((*a)->constraint, *store, *encoder, pairs, 64);
  auto g_b = FreeLogits((*b)->constraint, *store, *encoder, pairs, 64);
  auto dense_a = DenseLogits((*a)->dense, *store, *encoder, pairs, 16);
  auto dense_b = DenseLogits((*b)->dense, *store, *encoder, pairs, 16);
  ASSERT_TRUE(score_a.ok() && score_b.ok() && g_a.ok() && g_b.ok() && dense_a.ok() && dense_b.ok());
  EXPECT_EQ(Bits(*score_a), Bits(*score_b)) << "density model outputs differ";
  EXPECT_EQ(Bits(*g_a), Bits(*g_b)) << "g outputs differ";
  EXPECT_EQ(Bits(*dense_a), Bits(*dense_b)) << "dense model outputs differ";
  // The outputs are those of a trained model: not constant across the real grids.
  EXPECT_NE(*std::min_element(g_a->begin(), g_a->end()), *std::max_element(g_a->begin(), g_a->end()));
}

TEST_F(TrainingResumeTest, RunStoppedInEveryPhaseAndResumedEqualsTheUninterruptedRun) {
  const TrainConfig config = ResumeConfig();
  auto full = Train(config, "a", 0);
  ASSERT_TRUE(full.ok()) << full.status().ToString();
  EXPECT_FALSE(fs::exists(fs::path(Dir("a")) / "checkpoint")) << "a finished run removes its checkpoint";
  EXPECT_EQ(Count(ReadText(fs::path(Dir("a")) / "training_log.txt"), "[checkpoint] resuming"), 0);

  // One run into b, stopped four times: inside the VAE phase, inside Algorithm 1 (its next
  // iteration plans with the learned g), inside the dense phase, and after the last checkpoint.
  TrainUntil(config, "b", 1, 0, 1);
  // As a process killed while writing the next checkpoint leaves it: a newer numbered
  // directory with a partial vae.pt that state.yaml does not name. Resuming ignores it.
  {
    const CheckpointState s = ReadState(Dir("b"));
    const fs::path next = s.files.parent_path() / "000002";
    ASSERT_NE(s.files, next);
    fs::create_directories(next);
    const std::string vae = ReadText(s.files / "vae.pt");
    std::ofstream(next / "vae.pt", std::ios::binary) << vae.substr(0, vae.size() / 2);
  }
  TrainUntil(config, "b", 4, 1, 2);
  TrainUntil(config, "b", 3, 2, 1);
  TrainUntil(config, "b", 2, 3, 0);
  auto resumed = Train(config, "b", 0);
  ASSERT_TRUE(resumed.ok()) << resumed.status().ToString();
  EXPECT_FALSE(fs::exists(fs::path(Dir("b")) / "checkpoint"));

  const std::string log = ReadText(fs::path(Dir("b")) / "training_log.txt");
  EXPECT_EQ(Count(log, "[checkpoint] resuming from "), 4) << log;
  for (const char* at : {"phase 0, step 1", "phase 1, step 2", "phase 2, step 1", "phase 3, step 0"}) {
    EXPECT_EQ(Count(log, std::string(": ") + at + "\n"), 1) << at << "\n" << log;
  }
  ExpectSameModel(Dir("a"), Dir("b"), config);
}

TEST_F(TrainingResumeTest, CheckpointOfAnotherConfigOrOtherDataIsRefused) {
  const TrainConfig config = CiConfig();
  TrainUntil(config, "c", 1, 0, 1);
  const TrainConfig other_config = CiConfig([](YAML::Node& n) { n["vae"]["learning_rate"] = 0.002; });
  const std::vector<std::string> other_data = {CiData()[0], SourcePath("data/ngsim/us101_crwin_04.csv")};
  const auto expect_refused = [&](const std::string& what, const Result<TrainSummary>& r) {
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition) << what << ": " << r.status().ToString();
    EXPECT_NE(r.status().message().find(Dir("c") + "/checkpoint: checkpoint was written with another config or other data"),
              std::string::npos)
        << what << ": " << r.status().ToString();
  };
  expect_refused("another config", Train(other_config, "c", 0));
  expect_refused("other data", Train(config, "c", 0, other_data));
  // The refused checkpoint is left as it was.
  const CheckpointState s = ReadState(Dir("c"));
  EXPECT_EQ(s.phase, 0);
  EXPECT_EQ(s.step, 1);
  EXPECT_FALSE(fs::exists(fs::path(Dir("c")) / "model.yaml"));
}

TEST_F(TrainingResumeTest, CorruptCheckpointIsDataLossNamingTheFile) {
  const TrainConfig config = CiConfig();
  TrainUntil(config, "d", 1, 0, 1);  // inside the VAE phase: the optimizer state is needed
  const fs::path checkpoint = fs::path(Dir("d")) / "checkpoint";
  fs::copy(checkpoint, root_ / "pristine", fs::copy_options::recursive);
  const CheckpointState pristine = ReadState(Dir("d"));
  const fs::path state = checkpoint / "state.yaml";
  const std::string good = ReadText(state);
  // Each case starts from the pristine checkpoint, breaks one thing and expects kDataLoss
  // naming the file, with nothing trained or written.
  const auto expect_data_loss = [&](const std::string& what, const std::function<void()>& corrupt,
                                    const std::string& message) {
    fs::remove_all(Dir("d"));
    fs::create_directories(Dir("d"));
    fs::copy(root_ / "pristine", checkpoint, fs::copy_options::recursive);
    corrupt();
    auto r = Train(config, "d", 0);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << what << ": " << r.status().ToString();
    EXPECT_NE(r.status().message().find(message), std::string::npos) << what << ": " << r.status().ToString();
    EXPECT_FALSE(fs::exists(fs::path(Dir("d")) / "model.yaml")) << what;
  };
  const auto write = [](const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  };
  const auto edited = [&](const std::function<void(YAML::Node&)>& edit) {
    YAML::Node n = YAML::Load(good);
    edit(n);
    YAML::Emitter out;
    out << n;
    return std::string(out.c_str());
  };
  const std::string bad_state = state.string() + ": corrupt checkpoint state: ";
  expect_data_loss("unparsable", [&] { write(state, "phase: [0, 1\nstep: 1\n"); }, bad_state);
  expect_data_loss("cut short", [&] { write(state, good.substr(0, good.size() * 2 / 3)); },
                   bad_state + "it does not end with `complete: true`");
  expect_data_loss("step not a number", [&] { write(state, edited([](YAML::Node& n) { n["step"] = "one"; })); },
                   bad_state + "key step: ");
  expect_data_loss("no phase", [&] { write(state, edited([](YAML::Node& n) { n.remove("phase"); })); },
                   bad_state + "key phase: missing");
  expect_data_loss("phase out of range", [&] { write(state, edited([](YAML::Node& n) { n["phase"] = 7; })); },
                   bad_state + "phase 7 is not 0..3");
  expect_data_loss("negative step", [&] { write(state, edited([](YAML::Node& n) { n["step"] = -1; })); },
                   bad_state + "step -1 of phase 0 is not 0..1");
  expect_data_loss("files outside the checkpoint",
                   [&] { write(state, edited([](YAML::Node& n) { n["files"] = "../../a"; })); },
                   bad_state + "files \"../../a\" is not a numbered checkpoint directory");
  const fs::path files = checkpoint / pristine.files.filename();
  expect_data_loss("truncated labels",
                   [&] {
                     const std::string labels = ReadText(files / "labels.bin");
                     write(files / "labels.bin", labels.substr(0, labels.size() - 1));
                   },
                   (files / "labels.bin").string() + ": corrupt labels");
  expect_data_loss("garbage weights", [&] { write(files / "g.pt", "not a torch archive"); },
                   (files / "g.pt").string() + ": corrupt or mismatched weight file");
  expect_data_loss("missing optimizer state", [&] { fs::remove(files / "optimizer.pt"); },
                   (files / "optimizer.pt").string() + ": missing");
  expect_data_loss("garbage optimizer state", [&] { write(files / "optimizer.pt", "not a torch archive"); },
                   (files / "optimizer.pt").string() + ": corrupt optimizer state");
  // The pristine checkpoint itself resumes.
  fs::remove_all(checkpoint);
  fs::copy(root_ / "pristine", checkpoint, fs::copy_options::recursive);
  auto r = Train(config, "d", 0);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_EQ(Count(ReadText(fs::path(Dir("d")) / "training_log.txt"), "[checkpoint] resuming from"), 1);
}

}  // namespace
}  // namespace curb::learning
