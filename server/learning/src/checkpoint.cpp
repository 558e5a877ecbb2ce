#include "curb/learning/checkpoint.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "curb/core/hash.hpp"
#include "training_common.hpp"

namespace curb::learning {
namespace fs = std::filesystem;
namespace {

// A numbered checkpoint directory's name: 6 to 12 digits.
bool IsFilesName(const std::string& name) {
  return name.size() >= 6 && name.size() <= 12 &&
         std::all_of(name.begin(), name.end(), [](char c) { return c >= '0' && c <= '9'; });
}

Status WriteLabels(const std::string& path, const std::vector<LabelledPair>& labels) {
  std::ofstream f(path, std::ios::binary);
  const char magic[8] = {'C', 'U', 'R', 'B', 'L', 'B', 'L', '1'};
  f.write(magic, 8);
  const std::uint64_t n = labels.size();
  f.write(reinterpret_cast<const char*>(&n), sizeof(n));
  for (const auto& p : labels) {
    const std::int32_t ints[3] = {p.demo, p.slice, p.iteration};
    f.write(reinterpret_cast<const char*>(ints), sizeof(ints));
    const std::uint8_t bytes[2] = {static_cast<std::uint8_t>(p.free), static_cast<std::uint8_t>(p.source)};
    f.write(reinterpret_cast<const char*>(bytes), sizeof(bytes));
    f.write(reinterpret_cast<const char*>(&p.ego.id), sizeof(p.ego.id));
    const double d[7] = {p.ego.s_m, p.ego.d_m, p.ego.heading_rad, p.ego.vs_mps, p.ego.vd_mps, p.ego.length_m,
                         p.ego.width_m};
    f.write(reinterpret_cast<const char*>(d), sizeof(d));
  }
  f.close();
  if (!f) return DataLossError(path + ": cannot write checkpoint labels");
  return Status::Ok();
}

Result<std::vector<LabelledPair>> ReadLabels(const std::string& path, std::size_t num_demos) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return DataLossError(path + ": cannot open checkpoint labels");
  char magic[8];
  std::uint64_t n = 0;
  f.read(magic, 8);
  f.read(reinterpret_cast<char*>(&n), sizeof(n));
  if (!f || std::string(magic, 8) != "CURBLBL1" || n > 100000000ULL) return DataLossError(path + ": corrupt labels");
  std::vector<LabelledPair> labels(n);
  for (auto& p : labels) {
    std::int32_t ints[3];
    std::uint8_t bytes[2];
    double d[7];
    f.read(reinterpret_cast<char*>(ints), sizeof(ints));
    f.read(reinterpret_cast<char*>(bytes), sizeof(bytes));
    f.read(reinterpret_cast<char*>(&p.ego.id), sizeof(p.ego.id));
    f.read(reinterpret_cast<char*>(d), sizeof(d));
    if (!f || ints[0] < 0 || static_cast<std::size_t>(ints[0]) >= num_demos || bytes[1] > 3) {
      return DataLossError(path + ": corrupt labels");
    }
    p.demo = ints[0];
    p.slice = ints[1];
    p.iteration = ints[2];
    p.free = bytes[0] != 0;
    p.source = static_cast<PairSource>(bytes[1]);
    p.ego.s_m = d[0];
    p.ego.d_m = d[1];
    p.ego.heading_rad = d[2];
    p.ego.vs_mps = d[3];
    p.ego.vd_mps = d[4];
    p.ego.length_m = d[5];
    p.ego.width_m = d[6];
  }
  return labels;
}

}  // namespace

std::string CheckpointConfigHash(const std::string& config_text) {
  return HashHex(Fnv1a64(config_text));
}

Status SaveTrainingCheckpoint(const std::string& dir_name, TrainingCheckpoint& state, model::LearnedModel& model,
                              torch::optim::Optimizer* optimizer, const TrainingLabels& labels,
                              const std::string& log) {
  const fs::path dir = dir_name;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return DataLossError(dir.string() + ": cannot create checkpoint directory: " + ec.message());
  // A directory no state.yaml names: one past every numbered directory present.
  long long next = 1;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (IsFilesName(name)) next = std::max(next, std::stoll(name) + 1);
  }
  if (ec) return DataLossError(dir.string() + ": cannot list checkpoint directory: " + ec.message());
  const std::string files_name = Fmt("%06lld", next);
  const fs::path files = dir / files_name;
  fs::create_directories(files, ec);
  if (ec) return DataLossError(files.string() + ": cannot create checkpoint directory: " + ec.message());
  CURB_RETURN_IF_ERROR(model::SaveModule(*model.density, (files / "vae.pt").string()));
  CURB_RETURN_IF_ERROR(model::SaveModule(*model.constraint, (files / "g.pt").string()));
  CURB_RETURN_IF_ERROR(model::SaveModule(*model.dense, (files / "dense.pt").string()));
  if (optimizer) {
    try {
      torch::save(*optimizer, (files / "optimizer.pt").string());
    } catch (const c10::Error& e) {
      return DataLossError((files / "optimizer.pt").string() + ": " + e.what_without_backtrace());
    }
  }
  std::vector<LabelledPair> all = labels.constrained;
  all.insert(all.end(), labels.planner_free.begin(), labels.planner_free.end());
  all.insert(all.end(), labels.dense_only_constrained.begin(), labels.dense_only_constrained.end());
  CURB_RETURN_IF_ERROR(WriteLabels((files / "labels.bin").string(), all));
  state.files = files_name;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "phase" << YAML::Value << state.phase << YAML::Key << "step" << YAML::Value
      << state.step << YAML::Key << "files" << YAML::Value << YAML::DoubleQuoted << state.files << YAML::Key
      << "ood_threshold" << YAML::Value << state.ood_threshold << YAML::Key << "config_hash" << YAML::Value
      << state.config_hash << YAML::Key << "data_fingerprint" << YAML::Value << state.data_fingerprint << YAML::Key
      << "last_rates" << YAML::Value << YAML::Flow << state.last_rates << YAML::Key << "reports" << YAML::Value
      << YAML::BeginMap;
  for (const auto& [k, v] : state.reports) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap << YAML::Key << "log" << YAML::Value << YAML::Literal << log;
  // Last: a state.yaml cut short (a truncated copy) lacks it.
  out << YAML::Key << "complete" << YAML::Value << true << YAML::EndMap;
  {
    std::ofstream f(dir / "state.yaml.tmp");
    f << out.c_str() << "\n";
    f.close();
    if (!f) return DataLossError((dir / "state.yaml.tmp").string() + ": cannot write checkpoint state");
  }
  fs::rename(dir / "state.yaml.tmp", dir / "state.yaml", ec);
  if (ec) return DataLossError((dir / "state.yaml").string() + ": cannot write checkpoint state: " + ec.message());
  // The previous checkpoint's files and those of a save killed halfway.
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (IsFilesName(name) && name != files_name) stale.push_back(entry.path());
  }
  for (const fs::path& p : stale) fs::remove_all(p, ec);
  return Status::Ok();
}

Result<std::optional<LoadedCheckpoint>> LoadTrainingCheckpoint(const std::string& dir_name,
                                                               const CheckpointExpectation& expected,
                                                               model::LearnedModel& model) {
  const fs::path dir = dir_name;
  const fs::path state = dir / "state.yaml";
  if (!fs::exists(state)) return std::optional<LoadedCheckpoint>();
  const auto corrupt = [&](const std::string& why) {
    return DataLossError(state.string() + ": corrupt checkpoint state: " + why + "; remove " + dir.string() +
                         " or use --no-resume");
  };
  YAML::Node root;
  try {
    root = YAML::LoadFile(state.string());
  } catch (const YAML::Exception& e) {
    return corrupt(e.what());
  }
  const YAML::Node& n = root;
  if (!n.IsMap()) return corrupt("not a YAML map");
  if (!n["complete"] || !n["complete"].IsScalar() || n["complete"].Scalar() != "true") {
    return corrupt("it does not end with `complete: true` (cut short, or written by an older curb train)");
  }
  LoadedCheckpoint loaded;
  TrainingCheckpoint& ck = loaded.state;
  std::string key;
  try {
    const auto at = [&](const char* k) {
      key = k;
      if (!n[k]) throw YAML::Exception(YAML::Mark::null_mark(), "missing");
      return n[k];
    };
    ck.phase = at("phase").as<int>();
    ck.step = at("step").as<int>();
    ck.files = at("files").as<std::string>();
    ck.ood_threshold = at("ood_threshold").as<double>();
    ck.config_hash = at("config_hash").as<std::string>();
    ck.data_fingerprint = at("data_fingerprint").as<std::string>();
    ck.last_rates = at("last_rates").as<std::vector<double>>();
    const YAML::Node reports = at("reports");
    if (!reports.IsMap()) throw YAML::Exception(YAML::Mark::null_mark(), "not a map");
    for (const auto& kv : reports) ck.reports[kv.first.as<std::string>()] = kv.second.as<double>();
    loaded.log = at("log").as<std::string>();
  } catch (const YAML::Exception& e) {
    return corrupt("key " + key + ": " + e.what());
  }
  if (ck.config_hash != expected.config_hash || ck.data_fingerprint != expected.data_fingerprint) {
    return FailedPreconditionError(dir.string() +
                                   ": checkpoint was written with another config or other data; remove it or use "
                                   "another --out");
  }
  if (ck.phase < kPhaseVae || ck.phase > kPhaseDone) return corrupt(Fmt("phase %d is not 0..3", ck.phase));
  const int last_step = expected.last_step[static_cast<std::size_t>(ck.phase)];
  if (ck.step < 0 || ck.step > last_step) {
    return corrupt(Fmt("step %d of phase %d is not 0..%d", ck.step, ck.phase, last_step));
  }
  if (!ck.last_rates.empty() && ck.last_rates.size() != 3) {
    return corrupt(Fmt("last_rates has %zu values, not 3", ck.last_rates.size()));
  }
  if (!IsFilesName(ck.files)) return corrupt("files \"" + ck.files + "\" is not a numbered checkpoint directory");
  const fs::path files = dir / ck.files;
  CURB_RETURN_IF_ERROR(model::LoadModule(*model.density, (files / "vae.pt").string()));
  CURB_RETURN_IF_ERROR(model::LoadModule(*model.constraint, (files / "g.pt").string()));
  CURB_RETURN_IF_ERROR(model::LoadModule(*model.dense, (files / "dense.pt").string()));
  CURB_ASSIGN_OR_RETURN(std::vector<LabelledPair> labels,
                        ReadLabels((files / "labels.bin").string(), expected.num_demos));
  for (const LabelledPair& l : labels) {
    if (l.free) {
      loaded.labels.planner_free.push_back(l);
    } else if (l.source == PairSource::kPlannerRareScene) {
      loaded.labels.dense_only_constrained.push_back(l);
    } else {
      loaded.labels.constrained.push_back(l);
    }
  }
  return std::optional<LoadedCheckpoint>(std::move(loaded));
}

Status LoadCheckpointOptimizer(const std::string& dir, const TrainingCheckpoint& state, int phase,
                               torch::optim::Optimizer& optimizer) {
  if (state.phase != phase || state.step == 0) return Status::Ok();
  const fs::path path = fs::path(dir) / state.files / "optimizer.pt";
  if (!fs::exists(path)) {
    return DataLossError(path.string() + Fmt(": missing: the checkpoint inside phase %d (step %d) needs the optimizer "
                                             "state; remove %s or use --no-resume",
                                             phase, state.step, dir.c_str()));
  }
  try {
    torch::load(optimizer, path.string());
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what = what.substr(0, nl);
    return DataLossError(path.string() + ": corrupt optimizer state: " + what);
  }
  return Status::Ok();
}

}  // namespace curb::learning
