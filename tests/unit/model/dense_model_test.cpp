// The dense model: velocity-bin interpolation, the agreement of its per-cell and map paths,
// its architecture in model.yaml, and the refusal of format-1 model directories.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "curb/core/config_reader.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/model/networks.hpp"
#include "../support/small_model_metadata.hpp"

namespace curb::model {
namespace {

namespace fs = std::filesystem;

// Applies the interpolation to a table of per-bin values.
double Interpolate(const DenseBinWeights& w, const std::vector<double>& table) {
  double v = 0.0, sum = 0.0;
  for (int j = 0; j < 4; ++j) {
    EXPECT_GE(w.weight[j], 0.0);
    EXPECT_GE(w.channel[j], 0);
    EXPECT_LT(w.channel[j], static_cast<int>(table.size()));
    v += w.weight[j] * table[static_cast<std::size_t>(w.channel[j])];
    sum += w.weight[j];
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  return v;
}

// A bilinear function of (vs, vd) tabulated at the bin centres: the interpolation reproduces
// it exactly inside the grid.
double Bilinear(double vs, double vd) { return 0.7 * vs - 1.9 * vd + 0.13 * vs * vd + 2.0; }

std::vector<double> Table(const DenseArchitecture& a) {
  std::vector<double> t;
  for (double vs : a.vs_bins_mps) {
    for (double vd : a.vd_bins_mps) t.push_back(Bilinear(vs, vd));
  }
  return t;
}

TEST(DenseBinsTest, ExactAtBinCentres) {
  const DenseArchitecture a;
  ASSERT_EQ(a.num_bins(), 13 * 5);
  for (std::size_t i = 0; i < a.vs_bins_mps.size(); ++i) {
    for (std::size_t j = 0; j < a.vd_bins_mps.size(); ++j) {
      const DenseBinWeights w = DenseBinsAt(a, a.vs_bins_mps[i], a.vd_bins_mps[j]);
      double on_bin = 0.0;
      for (int k = 0; k < 4; ++k) {
        if (w.channel[k] == static_cast<int>(i * a.vd_bins_mps.size() + j)) on_bin += w.weight[k];
      }
      EXPECT_DOUBLE_EQ(on_bin, 1.0) << "bin (" << i << ", " << j << ")";
    }
  }
}

TEST(DenseBinsTest, LinearBetweenBins) {
  const DenseArchitecture a;
  const std::vector<double> table = Table(a);
  // Half way between vs 2 and 4 at vd = 0: the two bins weigh 1/2 each.
  const DenseBinWeights w = DenseBinsAt(a, 3.0, 0.0);
  EXPECT_NEAR(Interpolate(w, table), 0.5 * (Bilinear(2, 0) + Bilinear(4, 0)), 1e-12);
  // Along vs alone the interpolation is linear: a quarter of the way.
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 10.5, 1.0), table), 0.75 * Bilinear(10, 1) + 0.25 * Bilinear(12, 1), 1e-12);
  // Inside the grid a bilinear function is reproduced exactly.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> vs(0.0, 24.0), vd(-2.0, 2.0);
  for (int n = 0; n < 200; ++n) {
    const double s = vs(rng), d = vd(rng);
    EXPECT_NEAR(Interpolate(DenseBinsAt(a, s, d), table), Bilinear(s, d), 1e-9) << s << ", " << d;
  }
}

TEST(DenseBinsTest, ClampedOutsideTheGrid) {
  const DenseArchitecture a;
  const std::vector<double> table = Table(a);
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, -3.0, 0.5), table), Bilinear(0.0, 0.5), 1e-12);
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 31.0, 0.5), table), Bilinear(24.0, 0.5), 1e-12);
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 7.0, 4.0), table), Bilinear(7.0, 2.0), 1e-12);
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 7.0, -9.0), table), Bilinear(7.0, -2.0), 1e-12);
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 40.0, -9.0), table), Bilinear(24.0, -2.0), 1e-12);
}

TEST(DenseBinsTest, NonUniformAndSingleBinGrids) {
  DenseArchitecture a;
  a.vs_bins_mps = {0.0, 1.0, 5.0};
  a.vd_bins_mps = {0.0};
  ASSERT_TRUE(ValidateDenseArchitecture(a).ok());
  const std::vector<double> table = {10.0, 20.0, 60.0};
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 0.5, 0.7), table), 15.0, 1e-12);
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 2.0, -0.7), table), 30.0, 1e-12);
  EXPECT_NEAR(Interpolate(DenseBinsAt(a, 9.0, 0.0), table), 60.0, 1e-12);
}

TEST(DenseArchitectureTest, YamlRoundTripAndValidation) {
  DenseArchitecture a;
  a.full_channels = 24;
  a.vs_bins_mps = {0.0, 2.5, 30.0};
  a.vd_bins_mps = {-1.5, 0.0, 1.5};
  auto reader = ConfigReader::FromString(ToYaml(a), "test");
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  DenseArchitecture b;
  ReadDenseArchitecture(*reader, b);
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_EQ(b.full_channels, 24);
  EXPECT_EQ(b.vs_bins_mps, a.vs_bins_mps);
  EXPECT_EQ(b.vd_bins_mps, a.vd_bins_mps);
  EXPECT_EQ(b.num_bins(), 9);

  DenseArchitecture bad = a;
  bad.vs_bins_mps = {0.0, 2.0, 2.0};
  Status st = ValidateDenseArchitecture(bad);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("vs_bins_mps"), std::string::npos) << st.message();
  bad = a;
  bad.vd_bins_mps.clear();
  st = ValidateDenseArchitecture(bad);
  EXPECT_NE(st.message().find("vd_bins_mps"), std::string::npos) << st.message();
  // 39 layers (the fuzzer's input: 2^39 overflowed the divisibility check) and too much context.
  bad = a;
  bad.channels.assign(39, 8);
  st = ValidateDenseArchitecture(bad);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("dense.channels: 39 layers, at most 16"), std::string::npos) << st.message();
  bad = a;
  bad.context_layers = 40;
  EXPECT_NE(ValidateDenseArchitecture(bad).message().find("dense.context_layers"), std::string::npos);
}

DenseArchitecture SmallDense() {
  DenseArchitecture a;
  a.channels = {8, 8};
  a.context_layers = 1;
  a.full_channels = 6;
  a.vs_bins_mps = {0, 5, 10, 20};
  a.vd_bins_mps = {-1, 0, 1};
  return a;
}

TEST(DenseNetTest, CellAndMapPathsAgree) {
  torch::manual_seed(1);
  DenseNet net(SmallDense());
  net->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::rand({3, 4, 32, 128});
  const torch::Tensor features = net->Features(x);
  ASSERT_EQ(features.size(1), 6 + 4);
  const torch::Tensor maps = net->HeadMaps(features);  // [3, 12, 32, 128]
  ASSERT_EQ(maps.size(1), 12);
  // Cells on the border (zero padding) and inside, on every map.
  const std::vector<long> map = {0, 1, 2, 2, 0, 1};
  const std::vector<long> cell = {0, 127, 31 * 128, 31 * 128 + 127, 16 * 128 + 64, 5 * 128 + 77};
  const torch::Tensor at = net->HeadAtCells(features, torch::tensor(map), torch::tensor(cell));
  ASSERT_EQ(at.size(0), 6);
  ASSERT_EQ(at.size(1), 12);
  for (std::size_t q = 0; q < map.size(); ++q) {
    const torch::Tensor expected = maps[map[q]].flatten(1).select(1, cell[q]);
    EXPECT_TRUE(torch::allclose(at[static_cast<long>(q)], expected, 1e-4, 1e-5)) << "query " << q;
  }
  // The interpolated logit at (vs, vd) equals the map computed with interpolated head weights.
  for (const auto& [vs, vd] : std::vector<std::pair<double, double>>{{7.3, 0.4}, {0.0, 0.0}, {25.0, -3.0}, {12.0, 1.0}}) {
    const std::vector<double> vss(map.size(), vs), vds(map.size(), vd);
    const torch::Tensor logit = net->LogitsAtCells(features, torch::tensor(map), torch::tensor(cell),
                                                   DenseBinTensorsAt(net->arch(), vss, vds));
    const torch::Tensor m = net->MapsAt(features, vs, vd);  // [3, 32, 128]
    for (std::size_t q = 0; q < map.size(); ++q) {
      EXPECT_NEAR(logit[static_cast<long>(q)].item<double>(), m[map[q]].flatten()[cell[q]].item<double>(), 1e-4)
          << vs << ", " << vd << " query " << q;
    }
  }
}

// The distilled student's bilinear read (bilinear_position): the cell path at cell centres, the
// linear blend of the two neighbouring cells halfway between their centres, the edge cell beyond
// the map, and gradients reaching the head.
TEST(DenseNetTest, PointPathIsBilinearBetweenCellCentres) {
  torch::manual_seed(2);
  DenseNet net(SmallDense());
  net->eval();
  const torch::Tensor x = torch::rand({2, 4, 32, 128});
  torch::Tensor features;
  {
    torch::NoGradGuard no_grad;
    features = net->Features(x);
  }
  const std::vector<long> map = {0, 1, 1};
  const std::vector<long> rows = {0, 16, 31}, cols = {0, 64, 127};
  std::vector<long> cell;
  std::vector<float> rf, cf;
  for (std::size_t q = 0; q < map.size(); ++q) {
    cell.push_back(rows[q] * 128 + cols[q]);
    rf.push_back(static_cast<float>(rows[q]) + 0.5f);
    cf.push_back(static_cast<float>(cols[q]) + 0.5f);
  }
  const std::vector<double> vs(map.size(), 7.3), vd(map.size(), 0.4);
  const DenseBinTensors bins = DenseBinTensorsAt(net->arch(), vs, vd);
  const torch::Tensor tm = torch::tensor(map);
  const torch::Tensor at_cells = net->LogitsAtCells(features, tm, torch::tensor(cell), bins);
  const torch::Tensor at_centres = net->LogitsAtPoints(features, tm, torch::tensor(rf), torch::tensor(cf), bins);
  EXPECT_TRUE(torch::allclose(at_cells, at_centres, 1e-4, 1e-5));
  // Halfway between (16, 64) and (16, 65) along the road, and beyond the map's first row.
  std::vector<long> next = cell;
  next[1] = 16 * 128 + 65;
  std::vector<float> halfway = cf;
  halfway[1] = 65.0f;
  std::vector<float> beyond = rf;
  beyond[0] = 0.1f;  // above row 0's centre: row 0 repeated
  const torch::Tensor mid = net->LogitsAtPoints(features, tm, torch::tensor(rf), torch::tensor(halfway), bins);
  const torch::Tensor right = net->LogitsAtCells(features, tm, torch::tensor(next), bins);
  EXPECT_NEAR(mid[1].item<double>(), 0.5 * (at_cells[1].item<double>() + right[1].item<double>()), 1e-4);
  const torch::Tensor edge = net->LogitsAtPoints(features, tm, torch::tensor(beyond), torch::tensor(cf), bins);
  EXPECT_NEAR(edge[0].item<double>(), at_cells[0].item<double>(), 1e-4);
  // Differentiable: the loss reaches the head.
  net->zero_grad();
  net->LogitsAtPoints(net->Features(x), tm, torch::tensor(rf), torch::tensor(halfway), bins).sum().backward();
  double grad = 0.0;
  for (const auto& p : net->named_parameters()) {
    if (p.key().rfind("head", 0) == 0 && p.value().grad().defined()) grad += p.value().grad().abs().sum().item<double>();
  }
  EXPECT_GT(grad, 0.0);
}

TEST(DenseNetTest, LossReachesOnlyTheNeighbouringBins) {
  torch::manual_seed(2);
  const DenseArchitecture a = SmallDense();
  DenseNet net(a);
  const torch::Tensor x = torch::rand({1, 4, 32, 128});
  // vs 7 lies between bins 5 and 10 (indices 1, 2), vd 0.5 between 0 and 1 (indices 1, 2).
  const torch::Tensor logit = net->LogitsAtCells(net->Features(x), torch::zeros({1}, torch::kLong),
                                                 torch::tensor(std::vector<long>{16 * 128 + 64}),
                                                 DenseBinTensorsAt(a, {7.0}, {0.5}));
  logit.sum().backward();
  const torch::Tensor grad = net->named_parameters()["head.bias"].grad();
  ASSERT_TRUE(grad.defined());
  const std::vector<int> expected = {1 * 3 + 1, 2 * 3 + 1, 1 * 3 + 2, 2 * 3 + 2};
  const std::vector<double> weight = {0.6 * 0.5, 0.4 * 0.5, 0.6 * 0.5, 0.4 * 0.5};
  for (int ch = 0; ch < a.num_bins(); ++ch) {
    const auto it = std::find(expected.begin(), expected.end(), ch);
    const double want = it == expected.end() ? 0.0 : weight[static_cast<std::size_t>(it - expected.begin())];
    EXPECT_NEAR(grad[ch].item<double>(), want, 1e-6) << "bin " << ch;
  }
}

// The small test networks, with the dense model of SmallDense.
ModelMetadata SmallMetadata() {
  ModelMetadata md = curb::testing::SmallModelMetadata();
  md.dense = SmallDense();
  return md;
}

class DenseModelDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() / ("curb_dense_model_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
    torch::manual_seed(3);
    auto m = CreateModel(SmallMetadata());
    ASSERT_TRUE(m.ok()) << m.status().ToString();
    model_ = *m;
    ASSERT_TRUE(SaveModelDirectory(dir_, *model_).ok());
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string ReadYaml() const {
    std::ifstream in(dir_ + "/model.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  void WriteYaml(const std::string& text) const { std::ofstream(dir_ + "/model.yaml") << text; }

  std::string dir_;
  std::shared_ptr<LearnedModel> model_;
};

TEST_F(DenseModelDirTest, MetadataRecordsTheBinsAndRoundTrips) {
  const std::string text = ReadYaml();
  EXPECT_NE(text.find("format_version: 3"), std::string::npos);
  EXPECT_NE(text.find("vs_bins_mps: [0, 5, 10, 20]"), std::string::npos) << text;
  EXPECT_NE(text.find("vd_bins_mps: [-1, 0, 1]"), std::string::npos) << text;
  EXPECT_NE(text.find("full_channels: 6"), std::string::npos) << text;
  auto loaded = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_TRUE(loaded.ok()) << loaded.status().ToString();
  const DenseArchitecture& d = (*loaded)->metadata.dense;
  EXPECT_EQ(d.in_channels, 4);
  EXPECT_EQ(d.full_channels, 6);
  EXPECT_EQ(d.vs_bins_mps, (std::vector<double>{0, 5, 10, 20}));
  EXPECT_EQ(d.vd_bins_mps, (std::vector<double>{-1, 0, 1}));
  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::rand({2, 4, 32, 128});
  EXPECT_TRUE(torch::equal(model_->dense->forward(x), (*loaded)->dense->forward(x)));
}

TEST_F(DenseModelDirTest, RefusesFormatOneWithAClearMessage) {
  std::string text = ReadYaml();
  const auto pos = text.find("format_version: 3");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 17, "format_version: 1");
  WriteYaml(text);
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("format_version 1 is not supported"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("retrain"), std::string::npos) << r.status().message();
  auto o = LoadLearnedOracle(dir_, "learned_dense");
  ASSERT_FALSE(o.ok());
  EXPECT_EQ(o.status().code(), StatusCode::kFailedPrecondition);
}

TEST_F(DenseModelDirTest, RefusesADenseModelWithSpeedPlanesAsInput) {
  std::string text = ReadYaml();
  const auto pos = text.find("dense: {in_channels: 4");
  ASSERT_NE(pos, std::string::npos) << text;
  text.replace(pos, 22, "dense: {in_channels: 6");
  WriteYaml(text);
  auto r = LoadModelDirectory(dir_, ExpectedInputsFor(grid::GridConfig{}));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("4 state channels"), std::string::npos) << r.status().message();
}

}  // namespace
}  // namespace curb::model
