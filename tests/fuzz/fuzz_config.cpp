// Fuzz target: every typed YAML config loader. The first input byte chooses the loader (modulo
// the number of loaders), the rest is the YAML text:
//   0 planner      ParsePlannerConfig (config/planner.yaml) + FrenetPlanner::Create
//   1 rule_based   ParseRuleBasedConfig (config/rule_based.yaml) + RuleBasedOracle::Create
//   2 curbd        ParseCurbdConfig (config/curbd.yaml) + ValidateCurbdConfig
//   3 train        ParseTrainConfig (config/train.yaml, train_ci.yaml)
//   4 grid         LoadGridConfig of a private temporary file + GridEncoder::Create
//   5 network      the architecture sections (vae, classifier, dense) as model.yaml and
//                  train.yaml hold them: Read*Architecture + Validate*Architecture
#include <cstddef>
#include <cstdint>
#include <string>

#include "curb/core/config_reader.hpp"
#include "curb/serving/curbd_config.hpp"
#include "curb/grid/grid_encoder.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/model/network_config.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "fuzz_util.hpp"

namespace {

constexpr int kLoaders = 6;
const char* const kOrigin = "fuzz.yaml";

void Planner(const std::string& text) {
  auto c = curb::ParsePlannerConfig(text, kOrigin);
  if (curb::fuzz::Stage("ParsePlannerConfig", c.status())) curb::fuzz::Stage("FrenetPlanner::Create", curb::FrenetPlanner::Create(*c).status());
}

void RuleBased(const std::string& text) {
  auto c = curb::ParseRuleBasedConfig(text, kOrigin);
  if (curb::fuzz::Stage("ParseRuleBasedConfig", c.status())) curb::fuzz::Stage("RuleBasedOracle::Create", curb::RuleBasedOracle::Create(*c).status());
}

void Curbd(const std::string& text) {
  auto c = curb::serving::ParseCurbdConfig(text, kOrigin);
  if (curb::fuzz::Stage("ParseCurbdConfig", c.status())) curb::fuzz::Stage("ValidateCurbdConfig", curb::serving::ValidateCurbdConfig(*c));
}

void Train(const std::string& text) { curb::fuzz::Stage("ParseTrainConfig", curb::learning::ParseTrainConfig(text, kOrigin).status()); }

void Grid(const std::string& text) {
  static const std::string path = curb::fuzz::PrivateTempDir() + "/grid.yaml";
  curb::fuzz::WriteFileOrDie(path, text.data(), text.size());
  auto c = curb::grid::LoadGridConfig(path);
  if (curb::fuzz::Stage("LoadGridConfig", c.status())) curb::fuzz::Stage("GridEncoder::Create", curb::grid::GridEncoder::Create(*c).status());
}

void Network(const std::string& text) {
  auto reader = curb::ConfigReader::FromString(text, kOrigin);
  if (!reader.ok()) return;
  curb::model::VaeArchitecture vae;
  curb::model::ClassifierArchitecture classifier;
  curb::model::DenseArchitecture dense;
  reader->Section("vae", [&](curb::ConfigReader& r) { curb::model::ReadVaeArchitecture(r, vae); });
  reader->Section("classifier", [&](curb::ConfigReader& r) { curb::model::ReadClassifierArchitecture(r, classifier); });
  reader->Section("dense", [&](curb::ConfigReader& r) { curb::model::ReadDenseArchitecture(r, dense); });
  if (!curb::fuzz::Stage("Read*Architecture", reader->Finish())) return;
  if (curb::fuzz::Stage("ValidateVaeArchitecture", curb::model::ValidateVaeArchitecture(vae))) (void)curb::model::ToYaml(vae);
  if (curb::fuzz::Stage("ValidateClassifierArchitecture", curb::model::ValidateClassifierArchitecture(classifier))) {
    (void)curb::model::ToYaml(classifier);
  }
  if (curb::fuzz::Stage("ValidateDenseArchitecture", curb::model::ValidateDenseArchitecture(dense))) {
    (void)curb::model::ToYaml(dense);
    (void)curb::model::DenseBinsAt(dense, 7.5, -0.25);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % kLoaders) {
    case 0: Planner(text); break;
    case 1: RuleBased(text); break;
    case 2: Curbd(text); break;
    case 3: Train(text); break;
    case 4: Grid(text); break;
    default: Network(text); break;
  }
  return 0;
}
