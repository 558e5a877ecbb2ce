#include "curb/learning/pipeline.hpp"

#include "curb/core/atomic_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <sstream>

#include "curb/learning/threshold_sweep.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/metrics.hpp"
#include "curb/planner/unconstrained_oracle.hpp"

namespace curb::learning {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

std::string Hms(double s) {
  if (!std::isfinite(s) || s < 0) s = 0;
  const long t = std::lround(s);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

std::string Fmt(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Fmt(const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  va_end(ap);
  return buf;
}

std::uint64_t Fnv(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return h;
}

// Deterministic seeds per phase and epoch/iteration, so that a resumed run repeats exactly.
std::uint64_t SeedFor(int seed, int phase, int step) {
  return static_cast<std::uint64_t>(seed) * 1000003ULL + static_cast<std::uint64_t>(phase) * 10007ULL +
         static_cast<std::uint64_t>(step);
}

void SeedAll(int seed, int phase, int step, std::mt19937_64& rng) {
  const std::uint64_t s = SeedFor(seed, phase, step);
  torch::manual_seed(s);
  rng.seed(s);
}

// Phases of the pipeline, in order.
enum Phase : int { kPhaseVae = 0, kPhaseConstraint = 1, kPhaseDense = 2, kPhaseDone = 3 };

// OUT/checkpoint/ holds state.yaml and the numbered directory it names (`files`) with the
// weights, the optimizer and the labels of the same checkpoint. A save writes a new numbered
// directory, then replaces state.yaml (rename), then removes the other numbered directories:
// a process killed at any moment leaves a state.yaml whose files are complete and its own.
struct Checkpoint {
  int phase = kPhaseVae;
  int step = 0;  // next epoch (VAE, dense) or iteration (Algorithm 1) to run
  double ood_threshold = 0.0;
  std::map<std::string, double> reports;
  std::vector<double> last_rates;  // Algorithm 1: no-solution, collision, off-road % of the last iteration
  std::string config_hash;
  std::string data_fingerprint;
  std::string files;  // the numbered directory of this checkpoint's files
};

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

class Pipeline {
 public:
  Pipeline(const TrainConfig& config, const TrainOptions& options) : cfg_(config), opt_(options) {}

  Result<TrainSummary> Run();

 private:
  void Log(const std::string& line) {
    if (opt_.log) {
      opt_.log(line);
    } else {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    }
    log_lines_ += line + "\n";
  }
  std::string CheckpointDir() const { return (fs::path(opt_.out_dir) / "checkpoint").string(); }
  Status SaveCheckpoint(torch::optim::Optimizer* optimizer);
  Result<bool> LoadCheckpoint();
  Status ResumeOptimizer(int phase);
  Result<torch::Tensor> Batch(std::span<const LabelledPair> pairs);
  Status TrainVae();
  Status CalibrateDensity();
  Status RunAlgorithm1();
  Status TrainDense();
  Status MeasureDense();
  Status CalibrateThresholds(bool dense);
  Status CalibrateOnPlanner(bool dense);

  const TrainConfig& cfg_;
  const TrainOptions& opt_;
  DemoStore store_;
  std::vector<std::string> train_windows_, val_windows_;
  std::vector<int> train_demos_, val_demos_;
  std::vector<LabelledPair> train_experts_, val_experts_;
  std::vector<LabelledPair> constrained_;
  std::vector<LabelledPair> planner_free_;  // beyond the paper: ordinary-density planner pairs, free
  // Beyond the paper: rare-scene planner pairs constrained for the dense model only
  // (dense_learns_rare_scene_pairs).
  std::vector<LabelledPair> dense_only_constrained_;
  std::unique_ptr<grid::GridEncoder> encoder_;
  std::shared_ptr<model::LearnedModel> model_;
  Checkpoint ck_;
  int checkpoints_written_ = 0;  // by this run (TrainOptions::stop_after_checkpoints)
  std::string log_lines_;
  std::vector<float> buffer_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  Clock::time_point start_ = Clock::now();
};

Result<torch::Tensor> Pipeline::Batch(std::span<const LabelledPair> pairs) {
  buffer_.resize(pairs.size() * encoder_->floats_per_grid());
  CURB_RETURN_IF_ERROR(EncodePairs(store_, *encoder_, pairs, buffer_.data()));
  return torch::from_blob(buffer_.data(), {static_cast<long>(pairs.size()), grid::kNumChannels,
                                           cfg_.grid.spec.rows, cfg_.grid.spec.cols})
      .clone();
}

Status Pipeline::SaveCheckpoint(torch::optim::Optimizer* optimizer) {
  if (!cfg_.checkpoints) return Status::Ok();
  const fs::path dir = CheckpointDir();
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
  CURB_RETURN_IF_ERROR(model::SaveModule(*model_->density, (files / "vae.pt").string()));
  CURB_RETURN_IF_ERROR(model::SaveModule(*model_->constraint, (files / "g.pt").string()));
  CURB_RETURN_IF_ERROR(model::SaveModule(*model_->dense, (files / "dense.pt").string()));
  if (optimizer) {
    try {
      torch::save(*optimizer, (files / "optimizer.pt").string());
    } catch (const c10::Error& e) {
      return DataLossError((files / "optimizer.pt").string() + ": " + e.what_without_backtrace());
    }
  }
  std::vector<LabelledPair> labels = constrained_;
  labels.insert(labels.end(), planner_free_.begin(), planner_free_.end());
  labels.insert(labels.end(), dense_only_constrained_.begin(), dense_only_constrained_.end());
  CURB_RETURN_IF_ERROR(WriteLabels((files / "labels.bin").string(), labels));
  ck_.files = files_name;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap << YAML::Key << "phase" << YAML::Value << ck_.phase << YAML::Key << "step" << YAML::Value
      << ck_.step << YAML::Key << "files" << YAML::Value << YAML::DoubleQuoted << ck_.files << YAML::Key
      << "ood_threshold" << YAML::Value << ck_.ood_threshold << YAML::Key << "config_hash" << YAML::Value
      << ck_.config_hash << YAML::Key << "data_fingerprint" << YAML::Value << ck_.data_fingerprint << YAML::Key
      << "last_rates" << YAML::Value << YAML::Flow << ck_.last_rates << YAML::Key << "reports" << YAML::Value
      << YAML::BeginMap;
  for (const auto& [k, v] : ck_.reports) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap << YAML::Key << "log" << YAML::Value << YAML::Literal << log_lines_;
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
  ++checkpoints_written_;
  if (opt_.stop_after_checkpoints > 0 && checkpoints_written_ == opt_.stop_after_checkpoints) {
    return Status(StatusCode::kCancelled,
                  Fmt("%s: stopped after checkpoint %d of this run (phase %d, step %d) as "
                      "TrainOptions::stop_after_checkpoints asked; rerun to resume",
                      dir.string().c_str(), checkpoints_written_, ck_.phase, ck_.step));
  }
  return Status::Ok();
}

Result<bool> Pipeline::LoadCheckpoint() {
  const fs::path dir = CheckpointDir();
  const fs::path state = dir / "state.yaml";
  if (!cfg_.checkpoints || !opt_.resume || !fs::exists(state)) return false;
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
  Checkpoint ck;
  std::string log;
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
    log = at("log").as<std::string>();
  } catch (const YAML::Exception& e) {
    return corrupt("key " + key + ": " + e.what());
  }
  if (ck.config_hash != ck_.config_hash || ck.data_fingerprint != ck_.data_fingerprint) {
    return FailedPreconditionError(dir.string() +
                                   ": checkpoint was written with another config or other data; remove it or use "
                                   "another --out");
  }
  const int last_step[] = {cfg_.vae.epochs, cfg_.constraint.max_iterations, cfg_.dense.epochs, 0};
  if (ck.phase < kPhaseVae || ck.phase > kPhaseDone) return corrupt(Fmt("phase %d is not 0..3", ck.phase));
  if (ck.step < 0 || ck.step > last_step[ck.phase]) {
    return corrupt(Fmt("step %d of phase %d is not 0..%d", ck.step, ck.phase, last_step[ck.phase]));
  }
  if (!ck.last_rates.empty() && ck.last_rates.size() != 3) {
    return corrupt(Fmt("last_rates has %zu values, not 3", ck.last_rates.size()));
  }
  if (!IsFilesName(ck.files)) return corrupt("files \"" + ck.files + "\" is not a numbered checkpoint directory");
  const fs::path files = dir / ck.files;
  CURB_RETURN_IF_ERROR(model::LoadModule(*model_->density, (files / "vae.pt").string()));
  CURB_RETURN_IF_ERROR(model::LoadModule(*model_->constraint, (files / "g.pt").string()));
  CURB_RETURN_IF_ERROR(model::LoadModule(*model_->dense, (files / "dense.pt").string()));
  CURB_ASSIGN_OR_RETURN(std::vector<LabelledPair> labels, ReadLabels((files / "labels.bin").string(), store_.demos.size()));
  constrained_.clear();
  planner_free_.clear();
  dense_only_constrained_.clear();
  for (const LabelledPair& l : labels) {
    if (l.free) {
      planner_free_.push_back(l);
    } else if (l.source == PairSource::kPlannerRareScene) {
      dense_only_constrained_.push_back(l);
    } else {
      constrained_.push_back(l);
    }
  }
  ck_ = ck;
  log_lines_ = log;
  return true;
}

// A phase resumed inside it (the checkpoint is of this phase, step > 0) continues with the
// optimizer state of the checkpoint (Adam's moments and step counts are part of the run).
Status Pipeline::ResumeOptimizer(int phase) {
  if (ck_.phase != phase || ck_.step == 0) return Status::Ok();
  const fs::path path = fs::path(CheckpointDir()) / ck_.files / "optimizer.pt";
  if (!fs::exists(path)) {
    return DataLossError(path.string() + Fmt(": missing: the checkpoint inside phase %d (step %d) needs the optimizer "
                                             "state; remove %s or use --no-resume",
                                             phase, ck_.step, CheckpointDir().c_str()));
  }
  try {
    torch::load(*optimizer_, path.string());
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what = what.substr(0, nl);
    return DataLossError(path.string() + ": corrupt optimizer state: " + what);
  }
  return Status::Ok();
}

Status Pipeline::TrainVae() {
  auto& vae = model_->density;
  const auto& vc = cfg_.vae;
  const int n = static_cast<int>(train_experts_.size());
  const int steps_per_epoch = (n + vc.batch_size - 1) / vc.batch_size;
  CyclicalBetaSchedule schedule{std::max(1, vc.epochs * steps_per_epoch), vc.beta_cycles, vc.beta_ramp_proportion,
                                vc.beta_max};
  schedule.cycles = std::min(schedule.cycles, schedule.total_steps);
  CURB_RETURN_IF_ERROR(schedule.Validate());
  optimizer_ = std::make_unique<torch::optim::Adam>(vae->parameters(), torch::optim::AdamOptions(vc.learning_rate));
  CURB_RETURN_IF_ERROR(ResumeOptimizer(kPhaseVae));
  Log(Fmt("[vae] %d train pairs, %d validation pairs, %d epochs x %d steps, batch %d, beta: %d cycles, R=%.2f",
          n, static_cast<int>(val_experts_.size()), vc.epochs, steps_per_epoch, vc.batch_size, schedule.cycles,
          schedule.ramp_proportion));
  std::mt19937_64 rng;
  const auto phase_start = Clock::now();
  const int first_epoch = ck_.step;
  for (int epoch = ck_.step; epoch < vc.epochs; ++epoch) {
    SeedAll(cfg_.seed, kPhaseVae, epoch, rng);
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    double sum_rec = 0, sum_kl = 0, sum_total = 0;
    const auto epoch_start = Clock::now();
    std::vector<LabelledPair> batch;
    for (int s = 0; s < steps_per_epoch; ++s) {
      batch.clear();
      for (int i = s * vc.batch_size; i < std::min(n, (s + 1) * vc.batch_size); ++i) {
        batch.push_back(train_experts_[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])]);
      }
      CURB_ASSIGN_OR_RETURN(torch::Tensor x, Batch(batch));
      const double beta = schedule(epoch * steps_per_epoch + s);
      const VaeLosses l = VaeStep(vae, *optimizer_, x, beta, vc.kl_normaliser);
      sum_rec += l.reconstruction;
      sum_kl += l.kl;
      sum_total += l.total;
      const int every = std::max(1, steps_per_epoch / 5);
      if ((s + 1) % every == 0 && s + 1 < steps_per_epoch) {
        const double done = (epoch - first_epoch) * steps_per_epoch + s + 1;
        const double total = (vc.epochs - first_epoch) * steps_per_epoch;
        const double el = Seconds(phase_start);
        Log(Fmt("[vae] epoch %d/%d step %d/%d beta %.3f rec %.4f kl %.4f | %.0f pairs/s, ETA vae %s", epoch + 1,
                vc.epochs, s + 1, steps_per_epoch, beta, sum_rec / (s + 1), sum_kl / (s + 1),
                (s + 1) * vc.batch_size / Seconds(epoch_start), Hms(el / done * (total - done)).c_str()));
      }
    }
    // Validation losses at beta_max (a fixed yardstick across epochs).
    double vrec = 0, vkl = 0;
    int vb = 0;
    const std::size_t vmax = std::min<std::size_t>(val_experts_.size(), 2048);
    for (std::size_t i = 0; i < vmax; i += 128) {
      const std::size_t m = std::min<std::size_t>(128, vmax - i);
      CURB_ASSIGN_OR_RETURN(torch::Tensor x, Batch(std::span(val_experts_).subspan(i, m)));
      const VaeLosses l = VaeEvaluate(vae, x, vc.beta_max, vc.kl_normaliser);
      vrec += l.reconstruction;
      vkl += l.kl;
      ++vb;
    }
    Log(Fmt("[vae] epoch %d/%d done in %s: train loss %.4f (rec %.4f, kl %.4f) | validation rec %.4f kl %.4f", epoch + 1,
            vc.epochs, Hms(Seconds(epoch_start)).c_str(), sum_total / steps_per_epoch, sum_rec / steps_per_epoch,
            sum_kl / steps_per_epoch, vb ? vrec / vb : 0.0, vb ? vkl / vb : 0.0));
    ck_.reports["vae_validation_rmse"] = vb ? vrec / vb : 0.0;
    ck_.step = epoch + 1;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(optimizer_.get()));
  }
  return Status::Ok();
}

Status Pipeline::CalibrateDensity() {
  CURB_ASSIGN_OR_RETURN(std::vector<double> scores, ScorePairs(model_->density, store_, *encoder_, val_experts_, 128));
  ck_.ood_threshold = Quantile(scores, cfg_.vae.ood_quantile);
  ck_.reports["ood_threshold"] = ck_.ood_threshold;
  ck_.reports["validation_expert_score_median"] = Quantile(scores, 0.5);
  Log(Fmt("[density] p_th = %.5f (quantile %.3f of %zu validation expert scores; median %.5f)", ck_.ood_threshold,
          cfg_.vae.ood_quantile, scores.size(), Quantile(scores, 0.5)));
  // Figure 2: expert pairs and the same pairs with the nearest other moved too close.
  std::mt19937_64 rng(SeedFor(cfg_.seed, 9, 0));
  std::vector<std::size_t> idx(val_experts_.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::shuffle(idx.begin(), idx.end(), rng);
  std::vector<double> expert_scores, close_scores;
  std::vector<float> grid(encoder_->floats_per_grid());
  torch::NoGradGuard no_grad;
  for (std::size_t j = 0; j < idx.size() && close_scores.size() < static_cast<std::size_t>(cfg_.figure2.max_samples); ++j) {
    const LabelledPair& p = val_experts_[idx[j]];
    std::vector<FrenetAgentState> others;
    if (!TooCloseOthers(store_, p.demo, p.slice, cfg_.figure2.gap_m, others)) continue;
    expert_scores.push_back(scores[idx[j]]);
    CURB_RETURN_IF_ERROR(encoder_->Encode(p.ego, others, store_.road(static_cast<std::size_t>(p.demo)), grid.data()));
    const torch::Tensor x = torch::from_blob(grid.data(), {1, grid::kNumChannels, cfg_.grid.spec.rows, cfg_.grid.spec.cols});
    close_scores.push_back(model::OodScore(model_->density, x).item<double>());
  }
  const double ref = Quantile(scores, cfg_.figure2.reference_quantile);
  const auto above = [](const std::vector<double>& v, double t) {
    return v.empty() ? 0.0 : 100.0 * std::count_if(v.begin(), v.end(), [&](double s) { return s > t; }) / v.size();
  };
  ck_.reports["figure2_samples"] = static_cast<double>(close_scores.size());
  ck_.reports["figure2_too_close_above_expert_q95_pct"] = above(close_scores, ref);
  ck_.reports["figure2_too_close_above_p_th_pct"] = above(close_scores, ck_.ood_threshold);
  ck_.reports["figure2_expert_above_p_th_pct"] = above(expert_scores, ck_.ood_threshold);
  ck_.reports["figure2_expert_score_median"] = Quantile(expert_scores, 0.5);
  ck_.reports["figure2_too_close_score_median"] = Quantile(close_scores, 0.5);
  Log(Fmt("[figure2] %zu validation pairs, nearest other moved to %.1f m ahead: median score expert %.5f vs too-close "
          "%.5f; too-close above the experts' %.0fth percentile (%.5f): %.1f%%, above p_th: %.1f%%",
          close_scores.size(), cfg_.figure2.gap_m, Quantile(expert_scores, 0.5), Quantile(close_scores, 0.5),
          100 * cfg_.figure2.reference_quantile, ref, above(close_scores, ref), above(close_scores, ck_.ood_threshold)));
  return Status::Ok();
}

Status Pipeline::RunAlgorithm1() {
  const auto& gc = cfg_.constraint;
  auto& g = model_->constraint;
  model_->metadata.ood_threshold = ck_.ood_threshold;
  if (ck_.step == 0) {
    g->InitialiseFrom(model_->density);
    const bool fresh = constrained_.empty();
    if (gc.obvious_per_demo > 0 && fresh) {
      std::mt19937_64 rng(SeedFor(cfg_.seed, kPhaseConstraint, 999));
      constrained_ = ObviousConstrainedPairs(store_, train_demos_, gc.obvious_per_demo, rng);
      Log(Fmt("[alg1] beyond the paper: %zu obvious constrained pairs (ego on another vehicle / off the road)",
              constrained_.size()));
    }
    if (gc.obvious_contact_per_demo > 0 && fresh) {
      std::mt19937_64 rng(SeedFor(cfg_.seed, kPhaseConstraint, 998));
      const std::vector<LabelledPair> contact =
          ContactConstrainedPairs(store_, train_demos_, gc.obvious_contact_per_demo, gc.contact_min_overlap_m,
                                  gc.contact_max_overlap_m, rng);
      constrained_.insert(constrained_.end(), contact.begin(), contact.end());
      Log(Fmt("[alg1] beyond the paper: %zu contact constrained pairs (ego touching another vehicle, "
              "overlap %.2f-%.2f m)",
              contact.size(), gc.contact_min_overlap_m, gc.contact_max_overlap_m));
    }
  }
  optimizer_ = std::make_unique<torch::optim::Adam>(g->parameters(), torch::optim::AdamOptions(gc.learning_rate));
  CURB_RETURN_IF_ERROR(ResumeOptimizer(kPhaseConstraint));
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(cfg_.planner));
  CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> learned,
                        model::MakeLearnedOracle(model_, "learned", cfg_.grid));
  UnconstrainedOracle unconstrained;
  const ConstraintLossWeights weights{gc.reconstruction_weight, gc.kl_weight, cfg_.vae.kl_normaliser,
                                      model_->metadata.free_logit_threshold};
  // The experts' own density scores per (demonstration, slice), for expert_relative_margin.
  std::map<std::pair<int, int>, double> expert_score;
  if (gc.expert_relative_margin > 0.0) {
    CURB_ASSIGN_OR_RETURN(std::vector<double> s, ScorePairs(model_->density, store_, *encoder_, train_experts_, 128));
    int rare = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      expert_score[{train_experts_[i].demo, train_experts_[i].slice}] = s[i];
      rare += s[i] > ck_.ood_threshold ? 1 : 0;
    }
    Log(Fmt("[alg1] beyond the paper: %d of %zu training expert pairs score above p_th; planner pairs there are "
            "constrained only above (1 + %.2f) x the expert's score",
            rare, s.size(), gc.expert_relative_margin));
  }
  std::mt19937_64 rng;
  const auto phase_start = Clock::now();
  const int first_iteration = ck_.step;
  for (int it = ck_.step; it < gc.max_iterations; ++it) {
    SeedAll(cfg_.seed, kPhaseConstraint, it, rng);
    const auto it_start = Clock::now();
    std::vector<int> subset = train_demos_;
    std::shuffle(subset.begin(), subset.end(), rng);
    if (gc.demos_per_iteration > 0 && subset.size() > static_cast<std::size_t>(gc.demos_per_iteration)) {
      subset.resize(static_cast<std::size_t>(gc.demos_per_iteration));
    }
    // The first iteration plans with the empty constraint set (g allows everything).
    ConstraintOracle& oracle = it == 0 ? static_cast<ConstraintOracle&>(unconstrained) : *learned;
    MetricsAccumulator metrics;
    std::vector<LabelledPair> planned;
    std::vector<char> violating;  // the pair collides or leaves the road (metrics at that slice)
    std::vector<char> clean;      // the pair's whole trajectory neither collides nor leaves the road
    int planner_errors = 0;
    int fallback_pairs = 0;  // pairs of no-solution fallback candidates (no_solution_fallback_candidates)
    std::string first_error;
    // The pair of a planned candidate at slice k: constrained until labelled otherwise.
    const auto planner_pair = [&](int demo_index, std::size_t k, const Candidate& candidate) {
      LabelledPair p;
      p.demo = demo_index;
      p.slice = static_cast<int>(k);
      p.ego = candidate.ego_at_slices[k];
      p.free = false;
      p.source = PairSource::kPlanner;
      p.iteration = it + 1;
      return p;
    };
    for (std::size_t j = 0; j < subset.size(); ++j) {
      const auto d = static_cast<std::size_t>(subset[j]);
      const Demonstration& demo = store_.demos[d];
      auto plan = planner.Plan(demo.scene, store_.road(d), oracle);
      if (!plan.ok()) {
        if (planner_errors++ == 0) first_error = plan.status().ToString();
        continue;
      }
      if (!plan->has_solution) {
        metrics.AddNoSolution();
        if (gc.no_solution_fallback_candidates > 0) {
          std::vector<std::size_t> order(plan->candidates.size());
          std::iota(order.begin(), order.end(), std::size_t{0});
          std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            return plan->candidates[a].cost < plan->candidates[b].cost;
          });
          int taken = 0;
          for (std::size_t idx : order) {
            if (taken >= gc.no_solution_fallback_candidates) break;
            const Candidate& fc = plan->candidates[idx];
            auto fo = EvaluateOutcome(fc.trajectory, demo.scene, store_.road(d), cfg_.planner.metrics);
            if (!fo.ok() || fo->collision || fo->off_road) continue;
            ++taken;
            for (std::size_t k = 1; k < fc.ego_at_slices.size(); ++k) {
              planned.push_back(planner_pair(subset[j], k, fc));
              violating.push_back(0);
              clean.push_back(1);
              ++fallback_pairs;
            }
          }
        }
        continue;
      }
      const Candidate& c = plan->chosen();
      auto outcome = EvaluateOutcome(c.trajectory, demo.scene, store_.road(d), cfg_.planner.metrics);
      auto errors = ComputeDisplacementErrors(c.trajectory, demo.expert);
      if (outcome.ok()) {
        metrics.AddSolved(*outcome, errors.ok() ? std::optional(*errors) : std::nullopt);
      }
      for (std::size_t k = 1; k < c.ego_at_slices.size(); ++k) {
        planned.push_back(planner_pair(subset[j], k, c));
        bool bad = false;
        if (gc.label_metric_violations && outcome.ok() && (outcome->collision || outcome->off_road)) {
          const double t = static_cast<double>(k) * cfg_.grid.slice_dt_s;
          for (const TrajectoryPoint& pt : c.trajectory.points) {
            if (std::abs(pt.t_s - t) > 1e-6) continue;
            Trajectory single;
            single.points.push_back(pt);
            auto o = EvaluateOutcome(single, demo.scene, store_.road(d), cfg_.planner.metrics);
            bad = o.ok() && (o->collision || o->off_road);
            break;
          }
        }
        violating.push_back(bad ? 1 : 0);
        clean.push_back(outcome.ok() && !outcome->collision && !outcome->off_road ? 1 : 0);
      }
      if ((j + 1) % std::max<std::size_t>(1, subset.size() / 4) == 0 && j + 1 < subset.size()) {
        Log(Fmt("[alg1] iteration %d: planned %zu/%zu demonstrations (%.1f/s)", it + 1, j + 1, subset.size(),
                (j + 1) / Seconds(it_start)));
      }
    }
    if (planner_errors > 0) {
      Log(Fmt("[alg1] iteration %d: the planner failed on %d demonstrations (first: %s)", it + 1, planner_errors,
              first_error.c_str()));
    }
    CURB_ASSIGN_OR_RETURN(std::vector<double> scores, ScorePairs(model_->density, store_, *encoder_, planned, 128));
    int added = 0, added_metric = 0, added_free = 0, added_dense_only = 0;
    for (std::size_t i = 0; i < planned.size(); ++i) {
      double threshold = ck_.ood_threshold;
      if (gc.expert_relative_margin > 0.0) {
        const auto e = expert_score.find({planned[i].demo, planned[i].slice});
        if (e != expert_score.end()) threshold = std::max(threshold, (1.0 + gc.expert_relative_margin) * e->second);
      }
      if (scores[i] > threshold) {  // p < p_th: low density -> constrained
        constrained_.push_back(planned[i]);
        ++added;
      } else if (violating[i]) {  // beyond the paper: a collision / off-road pair of ordinary density
        planned[i].source = PairSource::kObvious;
        constrained_.push_back(planned[i]);
        ++added_metric;
      } else if (gc.dense_learns_rare_scene_pairs && scores[i] > ck_.ood_threshold) {
        // beyond the paper: kept from g's constrained label by the margin only
        planned[i].source = PairSource::kPlannerRareScene;
        dense_only_constrained_.push_back(planned[i]);
        ++added_dense_only;
      } else if (gc.planner_free_share > 0.0 && clean[i]) {  // beyond the paper: ordinary density, no violation
        planned[i].free = true;
        planner_free_.push_back(planned[i]);
        ++added_free;
      }
    }
    if (gc.planner_free_share > 0.0) {
      Log(Fmt("[alg1] iteration %d: %d planner pairs of ordinary density without a violation labelled free (total "
              "%zu, beyond the paper)",
              it + 1, added_free, planner_free_.size()));
    }
    if (gc.dense_learns_rare_scene_pairs) {
      Log(Fmt("[alg1] iteration %d: %d rare-scene planner pairs above p_th kept free of g's constrained label by the "
              "margin, constrained for the dense model (total %zu, beyond the paper)",
              it + 1, added_dense_only, dense_only_constrained_.size()));
    }
    if (gc.no_solution_fallback_candidates > 0) {
      Log(Fmt("[alg1] iteration %d: %d pairs of violation-free fallback candidates of no-solution demonstrations "
              "labelled by density (beyond the paper)",
              it + 1, fallback_pairs));
    }
    if (gc.label_metric_violations) {
      Log(Fmt("[alg1] iteration %d: %d of the new constrained labels have p < p_th, %d more collide or leave the "
              "road with p >= p_th (beyond the paper)",
              it + 1, added, added_metric));
    }
    added += added_metric;
    const EvalSummary sum = metrics.Summary();
    const double plan_s = Seconds(it_start);
    // Update g.
    double cls = 0, rec = 0, kl = 0, free_rate = 0, caught = 0;
    const int half = gc.batch_size / 2;
    const int half_planner_free =
        planner_free_.empty() ? 0 : static_cast<int>(std::lround(half * gc.planner_free_share));
    std::uniform_int_distribution<std::size_t> pick_expert(0, train_experts_.size() - 1);
    for (int s = 0; s < gc.steps_per_iteration; ++s) {
      std::vector<LabelledPair> eb, cb, fb;
      for (int i = 0; i < half - half_planner_free; ++i) eb.push_back(train_experts_[pick_expert(rng)]);
      if (half_planner_free > 0) {
        std::uniform_int_distribution<std::size_t> pick(0, planner_free_.size() - 1);
        for (int i = 0; i < half_planner_free; ++i) fb.push_back(planner_free_[pick(rng)]);
      }
      if (!constrained_.empty()) {
        std::uniform_int_distribution<std::size_t> pick(0, constrained_.size() - 1);
        for (int i = 0; i < gc.batch_size - half; ++i) cb.push_back(constrained_[pick(rng)]);
      }
      CURB_ASSIGN_OR_RETURN(torch::Tensor ex, Batch(eb));
      torch::Tensor cx;
      if (!cb.empty()) {
        CURB_ASSIGN_OR_RETURN(cx, Batch(cb));
      }
      torch::Tensor fx;
      if (!fb.empty()) {
        CURB_ASSIGN_OR_RETURN(fx, Batch(fb));
      }
      const ConstraintLosses l = ConstraintStep(g, *optimizer_, ex, cx, weights, fx);
      cls += l.classification;
      rec += l.reconstruction;
      kl += l.kl;
      free_rate += l.expert_free_rate;
      caught += l.constrained_caught_rate;
    }
    const double steps = std::max(1, gc.steps_per_iteration);
    const double total_done = it + 1 - first_iteration;
    const double eta = Seconds(phase_start) / total_done * (gc.max_iterations - it - 1);
    Log(Fmt("[alg1] iteration %d/%d: planned %d (%.1f s) | no solution %.2f%% collision %.2f%% off-road %.2f%% ADE "
            "%.2f m | labels +%d constrained (total %zu constrained, %zu expert free) | g: cls %.4f rec %.4f kl %.4f, "
            "expert free %.1f%%, constrained caught %.1f%% | %s, ETA (max iterations) %s",
            it + 1, gc.max_iterations, sum.n, plan_s, sum.no_solution_pct, sum.collision_pct, sum.offroad_pct,
            sum.ade_m, added, constrained_.size(), train_experts_.size(), cls / steps, rec / steps, kl / steps,
            100 * free_rate / steps, 100 * caught / steps, Hms(Seconds(it_start)).c_str(), Hms(eta).c_str()));
    const std::vector<double> rates = {sum.no_solution_pct, sum.collision_pct, sum.offroad_pct};
    bool converged = false;
    if (it + 1 >= gc.min_iterations && ck_.last_rates.size() == 3 && sum.n > 0) {
      double change = 0;
      for (int i = 0; i < 3; ++i) change = std::max(change, std::abs(rates[i] - ck_.last_rates[i]));
      const double per_demo = static_cast<double>(added) / sum.n;
      converged = change < gc.rate_tolerance_pct && per_demo < gc.label_tolerance;
      Log(Fmt("[alg1] convergence: largest rate change %.2f%% (tolerance %.2f), new labels per demonstration %.3f "
              "(tolerance %.3f)%s",
              change, gc.rate_tolerance_pct, per_demo, gc.label_tolerance, converged ? ": converged" : ""));
    }
    ck_.last_rates = rates;
    ck_.reports["alg1_iterations"] = it + 1;
    ck_.reports["alg1_last_no_solution_pct"] = sum.no_solution_pct;
    ck_.reports["alg1_last_collision_pct"] = sum.collision_pct;
    ck_.reports["alg1_last_offroad_pct"] = sum.offroad_pct;
    ck_.reports["alg1_constrained_labels"] = static_cast<double>(constrained_.size());
    ck_.reports["alg1_planner_free_labels"] = static_cast<double>(planner_free_.size());
    ck_.reports["alg1_converged"] = converged ? 1.0 : 0.0;
    ck_.step = it + 1;
    if (converged) ck_.step = gc.max_iterations;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(optimizer_.get()));
    if (converged) break;
  }
  return Status::Ok();
}

Status Pipeline::TrainDense() {
  const auto& dc = cfg_.dense;
  auto& dense = model_->dense;
  optimizer_ = std::make_unique<torch::optim::Adam>(dense->parameters(), torch::optim::AdamOptions(dc.learning_rate));
  CURB_RETURN_IF_ERROR(ResumeOptimizer(kPhaseDense));
  std::vector<LabelledPair> samples = train_experts_;
  samples.insert(samples.end(), constrained_.begin(), constrained_.end());
  samples.insert(samples.end(), dense_only_constrained_.begin(), dense_only_constrained_.end());
  const int n = static_cast<int>(samples.size());
  const int steps = (n + dc.batch_size - 1) / dc.batch_size;
  long parameters = 0;
  for (const auto& p : dense->parameters()) parameters += p.numel();
  Log(Fmt("[dense] %d samples (%zu free, %zu constrained, %zu of them for the dense model only), %d epochs x %d "
          "steps; %d velocity bins (vs %zu from %g to %g m/s, vd %zu from %g to %g m/s), %ld parameters",
          n, train_experts_.size(), constrained_.size() + dense_only_constrained_.size(),
          dense_only_constrained_.size(), dc.epochs, steps, dc.arch.num_bins(),
          dc.arch.vs_bins_mps.size(), dc.arch.vs_bins_mps.front(), dc.arch.vs_bins_mps.back(),
          dc.arch.vd_bins_mps.size(), dc.arch.vd_bins_mps.front(), dc.arch.vd_bins_mps.back(), parameters));
  std::mt19937_64 rng;
  const auto phase_start = Clock::now();
  const int first_epoch = ck_.step;
  for (int epoch = ck_.step; epoch < dc.epochs; ++epoch) {
    SeedAll(cfg_.seed, kPhaseDense, epoch, rng);
    std::vector<int> order(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    double bce = 0, acc = 0;
    int used = 0;
    const auto epoch_start = Clock::now();
    for (int s = 0; s < steps; ++s) {
      std::vector<LabelledPair> batch;
      for (int i = s * dc.batch_size; i < std::min(n, (s + 1) * dc.batch_size); ++i) {
        batch.push_back(samples[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])]);
      }
      CURB_ASSIGN_OR_RETURN(const DenseBatch b, MakeDenseBatch(store_, *encoder_, dc.arch, batch));
      if (b.size() == 0) continue;
      const DenseLosses l = DenseStep(dense, *optimizer_, b);
      bce += l.bce;
      acc += l.accuracy;
      ++used;
      const int every = std::max(1, steps / 4);
      if ((s + 1) % every == 0 && s + 1 < steps) {
        const double done = (epoch - first_epoch) * steps + s + 1;
        const double total = (dc.epochs - first_epoch) * steps;
        Log(Fmt("[dense] epoch %d/%d step %d/%d bce %.4f acc %.1f%% | ETA dense %s", epoch + 1, dc.epochs, s + 1,
                steps, bce / used, 100 * acc / used,
                Hms(Seconds(phase_start) / done * (total - done)).c_str()));
      }
    }
    Log(Fmt("[dense] epoch %d/%d done in %s: bce %.4f, balanced-batch accuracy %.1f%%", epoch + 1, dc.epochs,
            Hms(Seconds(epoch_start)).c_str(), used ? bce / used : 0.0, used ? 100 * acc / used : 0.0));
    ck_.step = epoch + 1;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(optimizer_.get()));
  }
  return Status::Ok();
}

// Lowers the free-logit threshold of g (or of the dense model) to the configured quantile of
// the validation experts' logits (never above 0).
Status Pipeline::CalibrateThresholds(bool dense) {
  const double q = dense ? cfg_.dense.expert_free_quantile : cfg_.constraint.expert_free_quantile;
  std::mt19937_64 rng(SeedFor(cfg_.seed, 7, dense ? 1 : 0));
  std::vector<LabelledPair> pairs = val_experts_;
  std::shuffle(pairs.begin(), pairs.end(), rng);
  pairs.resize(std::min<std::size_t>(pairs.size(), 6000));
  std::vector<double> logits;
  if (dense) {
    CURB_ASSIGN_OR_RETURN(logits, DenseLogits(model_->dense, store_, *encoder_, pairs, 64));
    logits.erase(std::remove_if(logits.begin(), logits.end(), [](double v) { return std::isnan(v); }), logits.end());
  } else {
    CURB_ASSIGN_OR_RETURN(logits, FreeLogits(model_->constraint, store_, *encoder_, pairs, 128));
  }
  const double threshold = q > 0.0 ? std::min(0.0, Quantile(logits, q)) : 0.0;
  const double free_pct =
      logits.empty() ? 0.0
                     : 100.0 * std::count_if(logits.begin(), logits.end(), [&](double v) { return v >= threshold; }) /
                           logits.size();
  const double free_at_0 =
      logits.empty() ? 0.0
                     : 100.0 * std::count_if(logits.begin(), logits.end(), [](double v) { return v >= 0.0; }) /
                           logits.size();
  const std::string name = dense ? "dense" : "g";
  ck_.reports[name + "_free_logit_threshold"] = threshold;
  ck_.reports[name + "_validation_expert_free_pct"] = free_pct;
  ck_.reports[name + "_validation_expert_free_pct_at_0"] = free_at_0;
  (dense ? model_->metadata.dense_free_logit_threshold : model_->metadata.free_logit_threshold) = threshold;
  // No relaxation until the planner calibration sets a fallback threshold.
  (dense ? model_->metadata.dense_fallback_free_logit_threshold : model_->metadata.fallback_free_logit_threshold) =
      threshold;
  ck_.reports[name + "_fallback_free_logit_threshold"] = threshold;
  Log(Fmt("[%s] validation expert pairs free: %.2f%% at logit 0; threshold %.3f (quantile %.4f) -> %.2f%% free (%zu pairs)",
          name.c_str(), free_at_0, threshold, q, free_pct, logits.size()));
  return Status::Ok();
}

// The free-logit threshold from the planner's rates on validation demonstrations
// (constraint.planner_calibration_*; CalibrateFreeLogitThreshold, shared with curb calibrate).
Status Pipeline::CalibrateOnPlanner(bool dense) {
  const CalibrationConfig& cc = cfg_.constraint.planner_calibration;
  if (cc.max_demos <= 0) return Status::Ok();
  const auto start = Clock::now();
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(cfg_.planner));
  const char* variant = dense ? "learned_dense" : "learned";
  double& threshold = dense ? model_->metadata.dense_free_logit_threshold : model_->metadata.free_logit_threshold;
  CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> oracle, model::MakeLearnedOracle(model_, variant, cfg_.grid));
  std::vector<CalibrationDemo> demos;
  for (int d : val_demos_) {
    const auto di = static_cast<std::size_t>(d);
    demos.push_back({&store_.demos[di].scene, &store_.road(di), &store_.demos[di].expert});
  }
  CURB_ASSIGN_OR_RETURN(CalibrationResult cal,
                        CalibrateFreeLogitThreshold(planner, *oracle, threshold, demos, cc,
                                                    PlannerCalibrationSeed(cfg_.seed, dense), cfg_.planner.metrics));
  const double before = threshold;
  threshold = cal.threshold;
  const std::string name = dense ? "dense" : "g";
  AddCalibrationReports(name, cal, ck_.reports);
  const ThresholdRates* chosen = cal.chosen();
  const double chosen_collision_pct = chosen ? chosen->summary.collision_pct : 0.0;
  std::istringstream table(ThresholdSweepMarkdown(name, cal.rates));
  for (std::string line; std::getline(table, line);) Log("[calibration] " + line);
  const std::string which =
      cc.consistent_only ? Fmt("%d of the %d consistent of %d validation demonstrations", cal.used, cal.consistent,
                               cal.offered)
                         : Fmt("%d of %d validation demonstrations", cal.used, cal.offered);
  Log(Fmt("[calibration] %s: free-logit threshold %.3f -> %.3f (smallest off-road + no-solution %% of the planner "
          "with collisions <= %.2f %%%s on %s, beyond the paper) in %s",
          name.c_str(), before, threshold, cal.met_cap ? cc.max_collision_pct : chosen_collision_pct,
          cal.met_cap ? "" : ", the fewest of the sweep: none met the cap", which.c_str(), Hms(Seconds(start)).c_str()));
  double& fallback =
      dense ? model_->metadata.dense_fallback_free_logit_threshold : model_->metadata.fallback_free_logit_threshold;
  fallback = threshold;
  ck_.reports[name + "_fallback_free_logit_threshold"] = threshold;
  if (!cc.fallback) return Status::Ok();
  // The oracle shares model_'s metadata: its margins are relative to the new strict threshold.
  const auto fallback_start = Clock::now();
  CURB_ASSIGN_OR_RETURN(CalibrationResult fb,
                        CalibrateFallbackThreshold(planner, *oracle, /*model_threshold=*/threshold, demos, threshold, cc,
                                                   PlannerCalibrationSeed(cfg_.seed, dense), cfg_.planner.metrics));
  fallback = fb.threshold;
  AddFallbackCalibrationReports(name, fb, ck_.reports);
  std::istringstream fb_table(
      ThresholdSweepMarkdown(name + " fallback (strict " + Fmt("%.2f", threshold) + ")", fb.rates));
  for (std::string line; std::getline(fb_table, line);) Log("[calibration] " + line);
  const ThresholdRates* fb_chosen = fb.chosen();
  Log(Fmt("[calibration] %s: fallback free-logit threshold %.3f (smallest off-road + no-solution %% of the planner "
          "with the relaxed check, at most %.2f collision points more than the strict threshold alone, on %d of the "
          "%d consistent of %d validation demonstrations: %.2f / %.2f / %.2f %%, beyond the paper) in %s",
          name.c_str(), fallback, cc.fallback_max_added_collision_pct, fb.used, fb.consistent, fb.offered,
          fb_chosen ? fb_chosen->summary.collision_pct : 0.0, fb_chosen ? fb_chosen->summary.offroad_pct : 0.0,
          fb_chosen ? fb_chosen->summary.no_solution_pct : 0.0, Hms(Seconds(fallback_start)).c_str()));
  return Status::Ok();
}

// Agreement of the dense model with g on validation pairs (the experts' and every candidate
// of a seeded subset of validation demonstrations), and the speed of both.
Status Pipeline::MeasureDense() {
  CURB_ASSIGN_OR_RETURN(FrenetPlanner planner, FrenetPlanner::Create(cfg_.planner));
  std::mt19937_64 rng(SeedFor(cfg_.seed, 8, 0));
  std::vector<int> subset = val_demos_;
  std::shuffle(subset.begin(), subset.end(), rng);
  subset.resize(std::min<std::size_t>(subset.size(), 20));
  std::vector<LabelledPair> pairs = ExpertPairs(store_, subset);
  for (int d : subset) {
    const auto di = static_cast<std::size_t>(d);
    auto cands = planner.Candidates(store_.demos[di].scene, store_.road(di));
    if (!cands.ok()) continue;
    for (const Candidate& c : *cands) {
      for (std::size_t k = 1; k < c.ego_at_slices.size(); ++k) {
        LabelledPair p;
        p.demo = d;
        p.slice = static_cast<int>(k);
        p.ego = c.ego_at_slices[k];
        pairs.push_back(p);
      }
    }
  }
  auto t0 = Clock::now();
  CURB_ASSIGN_OR_RETURN(std::vector<double> g_logits, FreeLogits(model_->constraint, store_, *encoder_, pairs, 128));
  const double g_s = Seconds(t0);
  CURB_ASSIGN_OR_RETURN(std::vector<double> d_logits, DenseLogits(model_->dense, store_, *encoder_, pairs, 64));
  const double th = model_->metadata.free_logit_threshold;
  const double dth = model_->metadata.dense_free_logit_threshold;
  int both = 0, agree = 0, g_free = 0, d_free = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (std::isnan(d_logits[i])) continue;
    ++both;
    const bool gf = g_logits[i] >= th, df = d_logits[i] >= dth;
    g_free += gf;
    d_free += df;
    agree += gf == df;
  }
  ck_.reports["dense_agreement_pct"] = both ? 100.0 * agree / both : 0.0;
  ck_.reports["dense_agreement_pairs"] = both;
  ck_.reports["g_pairs_per_s"] = pairs.size() / std::max(g_s, 1e-9);
  Log(Fmt("[dense] agreement with g on %d validation pairs (experts + all candidates of %zu demonstrations): %.1f%% "
          "(g free %.1f%%, dense free %.1f%%); g: %.0f pairs/s incl. encoding",
          both, subset.size(), both ? 100.0 * agree / both : 0.0, both ? 100.0 * g_free / both : 0.0,
          both ? 100.0 * d_free / both : 0.0, pairs.size() / std::max(g_s, 1e-9)));
  CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> dense_oracle,
                        model::MakeLearnedOracle(model_, "learned_dense", cfg_.grid));
  // Speed of the two dense paths on the same validation scenes: DrivableArea (11 slices) and
  // the Check of the planner's candidates (every slice, no early stop: the worst case).
  std::vector<double> area_ms, check_ms;
  std::size_t candidates = 0;
  for (int d : subset) {
    const auto di = static_cast<std::size_t>(d);
    const Scene& scene = store_.demos[di].scene;
    const RoadModel& road = store_.road(di);
    for (int rep = 0; rep < 3; ++rep) {
      t0 = Clock::now();
      auto mask = dense_oracle->DrivableArea(scene, road);
      if (!mask.ok()) return mask.status();
      area_ms.push_back(1e3 * Seconds(t0));
    }
    auto cands = planner.Candidates(scene, road);
    if (!cands.ok()) continue;
    std::vector<Trajectory> trajectories;
    for (const Candidate& c : *cands) trajectories.push_back(c.trajectory);
    candidates = trajectories.size();
    for (int rep = 0; rep < 3; ++rep) {
      t0 = Clock::now();
      auto verdicts = dense_oracle->Check(scene, road, trajectories, CheckOptions{false});
      if (!verdicts.ok()) return verdicts.status();
      check_ms.push_back(1e3 * Seconds(t0));
    }
  }
  ck_.reports["dense_drivable_area_ms_median"] = Quantile(area_ms, 0.5);
  ck_.reports["dense_drivable_area_ms_p99"] = Quantile(area_ms, 0.99);
  ck_.reports["dense_check_ms_median"] = Quantile(check_ms, 0.5);
  ck_.reports["dense_check_ms_p99"] = Quantile(check_ms, 0.99);
  Log(Fmt("[dense] DrivableArea (11 slices incl. encoding and the OOD score): median %.2f ms, p99 %.2f ms over %zu "
          "calls (%zu scenes x 3)",
          Quantile(area_ms, 0.5), Quantile(area_ms, 0.99), area_ms.size(), subset.size()));
  Log(Fmt("[dense] learned_dense Check of the planner's %zu candidates x 11 slices (no early stop, in-process): median "
          "%.2f ms, p99 %.2f ms over %zu calls",
          candidates, Quantile(check_ms, 0.5), Quantile(check_ms, 0.99), check_ms.size()));
  return Status::Ok();
}

Result<TrainSummary> Pipeline::Run() {
  model::ConfigureTorchThreads(cfg_.torch_threads);
  Log(Fmt("[data] loading %zu files", opt_.data_paths.size()));
  CURB_ASSIGN_OR_RETURN(store_, LoadDemoStore(opt_.data_paths, MakeDemonstrationConfig(cfg_), cfg_.grid));
  auto split = SplitWindows(store_.WindowNames(), cfg_.data.validation_fraction, static_cast<std::uint64_t>(cfg_.seed));
  train_windows_ = split.first;
  val_windows_ = split.second;
  train_demos_ = store_.DemosOfWindows(train_windows_);
  val_demos_ = store_.DemosOfWindows(val_windows_);
  if (train_demos_.empty() || val_demos_.empty()) {
    return InvalidArgumentError("need demonstrations in both training and validation windows (got " +
                                std::to_string(train_demos_.size()) + " and " + std::to_string(val_demos_.size()) +
                                "); give more files or change data.validation_fraction");
  }
  train_experts_ = ExpertPairs(store_, train_demos_);
  val_experts_ = ExpertPairs(store_, val_demos_);
  std::string tw, vw;
  for (const auto& w : train_windows_) tw += " " + w;
  for (const auto& w : val_windows_) vw += " " + w;
  Log(Fmt("[data] %zu demonstrations (frame stride %d, %d without a full expert left out); train windows:%s",
          store_.demos.size(), cfg_.data.frame_stride, store_.dropped, tw.c_str()));
  Log(Fmt("[data] validation windows:%s; %zu train / %zu validation demonstrations", vw.c_str(), train_demos_.size(),
          val_demos_.size()));

  CURB_ASSIGN_OR_RETURN(grid::GridEncoder encoder, grid::GridEncoder::Create(cfg_.grid));
  encoder_ = std::make_unique<grid::GridEncoder>(std::move(encoder));
  model::ModelMetadata md;
  const model::ExpectedInputs expected = model::ExpectedInputsFor(cfg_.grid);
  md.grid = expected.grid;
  md.channels = expected.channels;
  md.normalisation = expected.normalisation;
  md.horizon_s = expected.horizon_s;
  md.slice_dt_s = expected.slice_dt_s;
  md.vae = cfg_.vae.arch;
  md.classifier = cfg_.constraint.classifier;
  md.dense = cfg_.dense.arch;
  md.ood_quantile = cfg_.vae.ood_quantile;
  md.training_config = cfg_.source_text;
  md.source_revision = SourceRevision();
  CURB_ASSIGN_OR_RETURN(auto fp, model::FingerprintFiles(opt_.data_paths));
  md.data_fingerprint = fp.first;
  md.data_files = fp.second;
  torch::manual_seed(SeedFor(cfg_.seed, 0, 0));
  CURB_ASSIGN_OR_RETURN(model_, model::CreateModel(md));

  ck_.config_hash = Fmt("%016llx", static_cast<unsigned long long>(Fnv(cfg_.source_text)));
  ck_.data_fingerprint = md.data_fingerprint;
  CURB_ASSIGN_OR_RETURN(const bool resumed, LoadCheckpoint());
  if (resumed) Log(Fmt("[checkpoint] resuming from %s: phase %d, step %d", CheckpointDir().c_str(), ck_.phase, ck_.step));

  if (ck_.phase == kPhaseVae) {
    CURB_RETURN_IF_ERROR(TrainVae());
    CURB_RETURN_IF_ERROR(CalibrateDensity());
    ck_.phase = kPhaseConstraint;
    ck_.step = 0;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(nullptr));
  }
  model_->metadata.ood_threshold = ck_.ood_threshold;
  if (ck_.reports.count("g_free_logit_threshold")) model_->metadata.free_logit_threshold = ck_.reports["g_free_logit_threshold"];
  if (ck_.reports.count("dense_free_logit_threshold")) {
    model_->metadata.dense_free_logit_threshold = ck_.reports["dense_free_logit_threshold"];
  }
  model_->metadata.fallback_free_logit_threshold = ck_.reports.count("g_fallback_free_logit_threshold")
                                                       ? ck_.reports["g_fallback_free_logit_threshold"]
                                                       : model_->metadata.free_logit_threshold;
  model_->metadata.dense_fallback_free_logit_threshold = ck_.reports.count("dense_fallback_free_logit_threshold")
                                                             ? ck_.reports["dense_fallback_free_logit_threshold"]
                                                             : model_->metadata.dense_free_logit_threshold;
  if (ck_.phase == kPhaseConstraint) {
    CURB_RETURN_IF_ERROR(RunAlgorithm1());
    CURB_RETURN_IF_ERROR(CalibrateThresholds(false));
    CURB_RETURN_IF_ERROR(CalibrateOnPlanner(false));
    ck_.phase = kPhaseDense;
    ck_.step = 0;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(nullptr));
  }
  if (ck_.phase == kPhaseDense) {
    CURB_RETURN_IF_ERROR(TrainDense());
    CURB_RETURN_IF_ERROR(CalibrateThresholds(true));
    CURB_RETURN_IF_ERROR(CalibrateOnPlanner(true));
    CURB_RETURN_IF_ERROR(MeasureDense());
    ck_.phase = kPhaseDone;
    ck_.step = 0;
    CURB_RETURN_IF_ERROR(SaveCheckpoint(nullptr));
  }
  TrainSummary summary;
  summary.train_windows = train_windows_;
  summary.validation_windows = val_windows_;
  summary.train_demos = static_cast<int>(train_demos_.size());
  summary.validation_demos = static_cast<int>(val_demos_.size());
  summary.ood_threshold = ck_.ood_threshold;
  summary.wall_s = Seconds(start_);
  ck_.reports["train_wall_s_this_run"] = summary.wall_s;
  ck_.reports["train_demos"] = summary.train_demos;
  ck_.reports["validation_demos"] = summary.validation_demos;
  summary.reports = ck_.reports;
  model_->metadata.reports = ck_.reports;
  CURB_RETURN_IF_ERROR(model::SaveModelDirectory(opt_.out_dir, *model_));
  Log(Fmt("[done] model written to %s in %s (this run)", opt_.out_dir.c_str(), Hms(summary.wall_s).c_str()));
  CURB_RETURN_IF_ERROR(WriteFileAtomically((fs::path(opt_.out_dir) / "training_log.txt").string(),
                                           "# train windows:" + tw + "\n# validation windows:" + vw + "\n" + log_lines_));
  std::error_code ec;
  fs::remove_all(CheckpointDir(), ec);
  return summary;
}

}  // namespace

std::uint64_t PlannerCalibrationSeed(int seed, bool dense) { return SeedFor(seed, 9, dense ? 1 : 0); }

std::string SourceRevision() {
  FILE* p = popen("git rev-parse HEAD 2>/dev/null", "r");
  if (!p) return "unknown (cannot run git)";
  char buf[128] = {0};
  std::string rev;
  if (std::fgets(buf, sizeof(buf), p)) rev = buf;
  pclose(p);
  while (!rev.empty() && (rev.back() == '\n' || rev.back() == '\r')) rev.pop_back();
  if (rev.size() != 40) return "unknown (not a git work tree)";
  FILE* s = popen("git status --porcelain --untracked-files=no 2>/dev/null", "r");
  if (s) {
    if (std::fgets(buf, sizeof(buf), s)) rev += "-dirty";
    pclose(s);
  }
  return rev;
}

Result<TrainSummary> RunTraining(const TrainConfig& config, const TrainOptions& options) {
  if (options.data_paths.empty()) return InvalidArgumentError("no data files given");
  if (options.out_dir.empty()) return InvalidArgumentError("no output directory given");
  Pipeline pipeline(config, options);
  try {
    return pipeline.Run();
  } catch (const c10::Error& e) {
    return InternalError(std::string("training: torch error: ") + e.what_without_backtrace());
  }
}

}  // namespace curb::learning
