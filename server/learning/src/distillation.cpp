#include "curb/learning/distillation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <random>
#include <sstream>

#include "curb/core/load_config.hpp"
#include "curb/learning/calibration.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/learning/training_pipeline.hpp"
#include "curb/model/learned_oracle.hpp"
#include "eval_common.hpp"
#include "training_common.hpp"

namespace curb::learning {
namespace {

void ReadAll(ConfigReader& r, DistillConfig& c) {
  r.Get("epochs", c.epochs, 0, 1000);
  r.Get("batch_slices", c.batch_slices, 1, 1024);
  r.Get("learning_rate", c.learning_rate, 1e-7, 1.0);
  r.Get("logit_clip_abs", c.logit_clip_abs, 0.5, 100.0);
  r.Get("huber_delta", c.huber_delta, 1e-3, 100.0);
  r.Get("teacher_batch_size", c.teacher_batch_size, 1, 4096);
  r.Get("initialise_from_dense", c.initialise_from_dense);
  r.Get("torch_threads", c.torch_threads, 1, 64);
  r.Get("bilinear_position", c.bilinear_position);
  r.Get("agreement_demos", c.agreement_demos, 1, 1000000);
  r.Get("boundary_weight", c.boundary_weight, 0.0, 1000.0);
  r.Get("boundary_width_logit", c.boundary_width_logit, 1e-3, 100.0);
  r.Get("false_free_weight", c.false_free_weight, 1.0, 1000.0);
}

// The state inputs [maps, 4, rows, cols] of maps first .. first + n - 1 of `set`.
Result<torch::Tensor> MapInputs(const DemoStore& store, const grid::GridEncoder& encoder, const TeacherSet& set,
                                std::span<const std::size_t> maps, std::vector<float>& buffer) {
  const std::size_t per = static_cast<std::size_t>(grid::kNumStateChannels) * encoder.floats_per_channel();
  buffer.resize(maps.size() * per);
  const double dt = encoder.config().slice_dt_s;
  for (std::size_t j = 0; j < maps.size(); ++j) {
    const auto [demo, slice] = set.maps[maps[j]];
    const auto d = static_cast<std::size_t>(demo);
    const FrenetAgentState centre = model::MaskCentreAt(store.ego_now[d], slice * dt);
    CURB_RETURN_IF_ERROR(model::EncodeDenseInput(encoder, centre, store.others[d][static_cast<std::size_t>(slice)],
                                                 store.road(d), buffer.data() + j * per));
  }
  const GridSpec& spec = encoder.config().spec;
  return torch::from_blob(buffer.data(),
                          {static_cast<long>(maps.size()), grid::kNumStateChannels, spec.rows, spec.cols});
}

// The queries of `maps`: map index within the batch, cell, bins, and their range in the set.
struct BatchQueries {
  torch::Tensor map, cell, row_f, col_f;
  model::DenseBinTensors bins;
  std::vector<std::size_t> query;  // index into the set of each row
};

BatchQueries QueriesOf(const TeacherSet& set, std::span<const std::size_t> maps, const model::DenseArchitecture& arch) {
  BatchQueries b;
  std::vector<long> map, cell;
  std::vector<float> row_f, col_f;
  std::vector<double> vs, vd;
  for (std::size_t j = 0; j < maps.size(); ++j) {
    const std::size_t m = maps[j];
    for (int q = set.begin[m]; q < set.begin[m + 1]; ++q) {
      const auto qi = static_cast<std::size_t>(q);
      map.push_back(static_cast<long>(j));
      cell.push_back(set.cell[qi]);
      row_f.push_back(set.row_f[qi]);
      col_f.push_back(set.col_f[qi]);
      vs.push_back(set.vs_mps[qi]);
      vd.push_back(set.vd_mps[qi]);
      b.query.push_back(qi);
    }
  }
  b.map = torch::tensor(map, torch::kLong);
  b.cell = torch::tensor(cell, torch::kLong);
  b.row_f = torch::tensor(row_f);
  b.col_f = torch::tensor(col_f);
  b.bins = model::DenseBinTensorsAt(arch, vs, vd);
  return b;
}

// The student's logit of every query of a batch, as the oracle reads it (cell or bilinear).
torch::Tensor QueryLogits(model::DenseNet& student, const torch::Tensor& features, const BatchQueries& q) {
  return student->arch().bilinear_position ? student->LogitsAtPoints(features, q.map, q.row_f, q.col_f, q.bins)
                                           : student->LogitsAtCells(features, q.map, q.cell, q.bins);
}

}  // namespace

Result<DistillConfig> ParseDistillConfig(const std::string& yaml_text, const std::string& origin) {
  return ParseConfig(yaml_text, origin, &ReadAll);
}

Result<DistillConfig> LoadDistillConfig(const std::string& path) { return LoadConfig(path, &ParseDistillConfig); }

Result<TeacherSet> TeacherPairs(model::ConstraintNet& g, const DemoStore& store, const grid::GridEncoder& encoder,
                                const FrenetPlanner& planner, std::span<const int> demos, int batch_size,
                                int* skipped) {
  const grid::GridConfig& gc = encoder.config();
  const GridSpec& spec = gc.spec;
  TeacherSet set;
  set.begin.push_back(0);
  int skip = 0;
  std::vector<LabelledPair> pairs;
  for (int d : demos) {
    const auto di = static_cast<std::size_t>(d);
    const Scene& scene = store.demos[di].scene;
    const RoadModel& road = store.road(di);
    auto candidates = planner.Candidates(scene, road);
    if (!candidates.ok()) {
      ++skip;
      continue;
    }
    // Poses per slice: the expert's, then every candidate's.
    std::vector<std::vector<FrenetAgentState>> at(static_cast<std::size_t>(gc.num_slices));
    for (std::size_t k = 1; k < store.expert[di].size() && k < at.size(); ++k) at[k].push_back(store.expert[di][k]);
    for (const Candidate& c : *candidates) {
      auto states = grid::EgoAtSlices(scene.ego, c.trajectory, road, gc);
      if (!states.ok()) continue;
      for (std::size_t k = 1; k < states->size() && k < at.size(); ++k) at[k].push_back((*states)[k]);
    }
    for (std::size_t k = 1; k < at.size(); ++k) {
      const FrenetAgentState centre = model::MaskCentreAt(store.ego_now[di], static_cast<double>(k) * gc.slice_dt_s);
      const std::size_t before = set.cell.size();
      for (const FrenetAgentState& ego : at[k]) {
        const auto point = model::MaskPointOf(spec, centre, ego.s_m, ego.d_m);
        if (!point) {
          ++set.outside;
          continue;
        }
        set.cell.push_back(static_cast<long>(std::floor(point->first)) * spec.cols +
                           static_cast<long>(std::floor(point->second)));
        set.row_f.push_back(static_cast<float>(point->first));
        set.col_f.push_back(static_cast<float>(point->second));
        set.vs_mps.push_back(ego.vs_mps);
        set.vd_mps.push_back(ego.vd_mps);
        LabelledPair p;
        p.demo = d;
        p.slice = static_cast<int>(k);
        p.ego = ego;
        pairs.push_back(p);
      }
      if (set.cell.size() == before) continue;
      set.maps.emplace_back(d, static_cast<int>(k));
      set.begin.push_back(static_cast<int>(set.cell.size()));
    }
  }
  if (skipped) *skipped = skip;
  CURB_ASSIGN_OR_RETURN(std::vector<double> logits, FreeLogits(g, store, encoder, pairs, batch_size));
  set.logit.assign(logits.begin(), logits.end());
  return set;
}

Result<std::vector<float>> StudentLogits(model::DenseNet& student, const DemoStore& store,
                                         const grid::GridEncoder& encoder, const TeacherSet& set, int maps_per_pass) {
  torch::NoGradGuard no_grad;
  std::vector<float> out(set.queries(), std::numeric_limits<float>::quiet_NaN());
  std::vector<float> buffer;
  std::vector<std::size_t> maps;
  for (std::size_t m0 = 0; m0 < set.maps.size(); m0 += static_cast<std::size_t>(maps_per_pass)) {
    maps.clear();
    for (std::size_t m = m0; m < std::min(set.maps.size(), m0 + static_cast<std::size_t>(maps_per_pass)); ++m) {
      maps.push_back(m);
    }
    CURB_ASSIGN_OR_RETURN(const torch::Tensor x, MapInputs(store, encoder, set, maps, buffer));
    const BatchQueries b = QueriesOf(set, maps, student->arch());
    const torch::Tensor logit = QueryLogits(student, student->Features(x), b).contiguous();
    const float* l = logit.data_ptr<float>();
    for (std::size_t i = 0; i < b.query.size(); ++i) out[b.query[i]] = l[i];
  }
  return out;
}

DistillationAgreement MeasureAgreement(const TeacherSet& set, std::span<const float> student, double threshold,
                                       double logit_clip_abs) {
  DistillationAgreement a;
  std::size_t agree = 0, g_free = 0, s_free = 0;
  double abs_error = 0.0;
  for (std::size_t q = 0; q < set.queries() && q < student.size(); ++q) {
    if (!std::isfinite(student[q])) continue;
    const bool gf = set.logit[q] >= threshold;
    const bool sf = student[q] >= threshold;
    agree += gf == sf;
    g_free += gf;
    s_free += sf;
    const double clipped = std::clamp<double>(set.logit[q], -logit_clip_abs, logit_clip_abs);
    abs_error += std::abs(student[q] - clipped);
    ++a.queries;
  }
  if (a.queries > 0) {
    const double n = static_cast<double>(a.queries);
    a.agreement_pct = 100.0 * static_cast<double>(agree) / n;
    a.mean_abs_error = abs_error / n;
    a.g_free_pct = 100.0 * static_cast<double>(g_free) / n;
    a.student_free_pct = 100.0 * static_cast<double>(s_free) / n;
  }
  return a;
}

Status TrainDistilled(model::DenseNet& student, const DemoStore& store, const grid::GridEncoder& encoder,
                      const TeacherSet& set, const DistillConfig& config, double threshold, std::uint64_t seed,
                      const std::function<void(const std::string&)>& log) {
  torch::optim::Adam optimizer(student->parameters(), torch::optim::AdamOptions(config.learning_rate));
  const torch::Tensor target_all =
      torch::tensor(std::vector<float>(set.logit.begin(), set.logit.end())).clamp(-config.logit_clip_abs,
                                                                                  config.logit_clip_abs);
  std::vector<std::size_t> order(set.maps.size());
  std::iota(order.begin(), order.end(), 0);
  std::vector<float> buffer;
  const auto batch = static_cast<std::size_t>(config.batch_slices);
  for (int epoch = 0; epoch < config.epochs; ++epoch) {
    const auto start = TrainingClock::now();
    std::mt19937_64 rng(seed + static_cast<std::uint64_t>(epoch));
    torch::manual_seed(seed + static_cast<std::uint64_t>(epoch));
    std::shuffle(order.begin(), order.end(), rng);
    double loss_sum = 0.0;
    int steps = 0;
    for (std::size_t b0 = 0; b0 < order.size(); b0 += batch) {
      const std::span<const std::size_t> maps(order.data() + b0, std::min(batch, order.size() - b0));
      CURB_ASSIGN_OR_RETURN(const torch::Tensor x, MapInputs(store, encoder, set, maps, buffer));
      const BatchQueries q = QueriesOf(set, maps, student->arch());
      const torch::Tensor target =
          target_all.index_select(0, torch::tensor(std::vector<long>(q.query.begin(), q.query.end()), torch::kLong));
      student->train();
      optimizer.zero_grad();
      const torch::Tensor pred = QueryLogits(student, student->Features(x), q);
      torch::Tensor weight =
          1.0 + config.boundary_weight *
                    torch::exp(-(target - threshold).pow(2) / (2.0 * config.boundary_width_logit * config.boundary_width_logit));
      weight = torch::where((target < threshold).logical_and(pred.detach() > target), weight * config.false_free_weight,
                            weight);
      const torch::Tensor per = torch::nn::functional::huber_loss(
          pred, target,
          torch::nn::functional::HuberLossFuncOptions().delta(config.huber_delta).reduction(torch::kNone));
      const torch::Tensor loss = (per * weight).sum() / weight.sum();
      loss.backward();
      optimizer.step();
      student->eval();
      loss_sum += loss.item<double>();
      ++steps;
    }
    if (log) {
      log(Fmt("[distill] epoch %d/%d: %d steps of %d maps, mean Huber loss %.4f, %s", epoch + 1, config.epochs, steps,
              config.batch_slices, steps ? loss_sum / steps : 0.0, Hms(SecondsSince(start)).c_str()));
    }
  }
  return Status::Ok();
}

Status DistillModel(const DistillOptions& options) {
  const auto log = ProgressLog(options.log);
  const auto started = TrainingClock::now();
  if (options.data_paths.empty()) return InvalidArgumentError("distill: no data files given");
  CURB_ASSIGN_OR_RETURN(DistillConfig dc, LoadDistillConfig(options.config_path));
  CURB_ASSIGN_OR_RETURN(EvalSetup setup, LoadEvalSetup(options.model_dir));
  const TrainConfig& train = setup.train;
  model::ConfigureTorchThreads(dc.torch_threads);
  CURB_ASSIGN_OR_RETURN(std::shared_ptr<model::LearnedModel> model,
                        model::LoadModelDirectory(options.model_dir, model::ExpectedInputsFor(train.grid)));
  CURB_ASSIGN_OR_RETURN(DemoStore store, LoadDemoStore(options.data_paths, MakeDemonstrationConfig(train), train.grid));
  const auto split = SplitWindows(store.WindowNames(), train.data.validation_fraction,
                                  static_cast<std::uint64_t>(train.seed));
  const std::vector<int> train_demos = store.DemosOfWindows(split.first);
  const std::vector<int> val_demos = store.DemosOfWindows(split.second);
  if (train_demos.empty() || val_demos.empty()) {
    return InvalidArgumentError("distill: need demonstrations in both the training and the validation windows of the "
                                "model's split (got " + std::to_string(train_demos.size()) + " and " +
                                std::to_string(val_demos.size()) + ")");
  }
  std::string tw, vw;
  for (const auto& w : split.first) tw += " " + w;
  for (const auto& w : split.second) vw += " " + w;
  log(Fmt("[distill] %zu training demonstrations (windows%s), %zu validation (windows%s)", train_demos.size(),
          tw.c_str(), val_demos.size(), vw.c_str()));
  CURB_ASSIGN_OR_RETURN(grid::GridEncoder encoder, grid::GridEncoder::Create(train.grid));

  auto t = TrainingClock::now();
  int skipped = 0;
  CURB_ASSIGN_OR_RETURN(TeacherSet teach, TeacherPairs(model->constraint, store, encoder, setup.planner, train_demos,
                                                       dc.teacher_batch_size, &skipped));
  log(Fmt("[distill] teacher: g's logits of %zu poses (the expert's and every candidate's at t_1..t_%d) on %zu maps, "
          "%d outside their mask, %d demonstrations without candidates, in %s",
          teach.queries(), train.grid.num_slices - 1, teach.maps.size(), teach.outside, skipped,
          Hms(SecondsSince(t)).c_str()));
  std::vector<int> agreement_demos;
  const std::size_t every = (val_demos.size() + static_cast<std::size_t>(dc.agreement_demos) - 1) /
                            static_cast<std::size_t>(dc.agreement_demos);
  for (std::size_t i = 0; i < val_demos.size(); i += every) agreement_demos.push_back(val_demos[i]);
  CURB_ASSIGN_OR_RETURN(TeacherSet held, TeacherPairs(model->constraint, store, encoder, setup.planner,
                                                      agreement_demos, dc.teacher_batch_size));

  model::DenseArchitecture arch = model->metadata.dense;
  arch.bilinear_position = dc.bilinear_position;
  model::DenseNet student(arch);
  if (dc.initialise_from_dense) {
    torch::NoGradGuard no_grad;
    auto dst = student->named_parameters(true);
    for (const auto& p : model->dense->named_parameters(true)) dst[p.key()].copy_(p.value());
  }
  student->eval();
  const double g_threshold = model->metadata.free_logit_threshold;
  const auto report = [&](const char* when, model::DenseNet& net) -> Result<DistillationAgreement> {
    CURB_ASSIGN_OR_RETURN(std::vector<float> s, StudentLogits(net, store, encoder, held, 32));
    const DistillationAgreement a = MeasureAgreement(held, s, g_threshold, dc.logit_clip_abs);
    log(Fmt("[distill] %s: agreement with g at g's threshold %.2f on %zu validation poses %.2f %% (g free %.1f %%, "
            "student %.1f %%), mean |logit error| %.3f (%zu of the validation demonstrations)",
            when, g_threshold, a.queries, a.agreement_pct, a.g_free_pct, a.student_free_pct, a.mean_abs_error,
            agreement_demos.size()));
    return a;
  };
  CURB_RETURN_IF_ERROR(report("before training", student).status());
  t = TrainingClock::now();
  CURB_RETURN_IF_ERROR(TrainDistilled(student, store, encoder, teach, dc, g_threshold,
                                      SeedFor(train.seed, 11, model::SeedStep(model::LearnedVariant::kDistilled)), log));
  log(Fmt("[distill] student trained in %s", Hms(SecondsSince(t)).c_str()));
  CURB_ASSIGN_OR_RETURN(const DistillationAgreement after, report("after training", student));

  model->distilled = student;
  model->metadata.distilled = arch;
  model->metadata.distilled_free_logit_threshold = g_threshold;
  model->metadata.distilled_fallback_free_logit_threshold = model->metadata.fallback_free_logit_threshold;
  auto& reports = model->metadata.reports;
  reports["distilled_agreement_pct"] = after.agreement_pct;
  reports["distilled_mean_abs_logit_error"] = after.mean_abs_error;
  reports["distilled_agreement_poses"] = static_cast<double>(after.queries);
  reports["distilled_teacher_poses"] = static_cast<double>(teach.queries());

  const CalibrationConfig& cc = train.constraint.planner_calibration;
  if (cc.max_demos > 0) {
    t = TrainingClock::now();
    CURB_ASSIGN_OR_RETURN(std::unique_ptr<ConstraintOracle> oracle,
                          model::MakeLearnedOracle(model, "learned_distilled", train.grid));
    const std::vector<CalibrationDemo> demos = CalibrationDemosOf(store, val_demos);
    CalibrationProgress progress;
    progress.strict = [&](const VariantCalibration& vc) {
      std::istringstream table(ThresholdSweepMarkdown("distilled", vc.result.rates));
      for (std::string line; std::getline(table, line);) log("[calibration] " + line);
      log(Fmt("[calibration] distilled: free-logit threshold %.3f -> %.3f", vc.threshold_before, vc.result.threshold));
    };
    progress.fallback = [&](const VariantCalibration& vc) {
      std::istringstream table(ThresholdSweepMarkdown("distilled fallback", vc.fallback->rates));
      for (std::string line; std::getline(table, line);) log("[calibration] " + line);
      log(Fmt("[calibration] distilled: fallback free-logit threshold %.3f", vc.fallback->threshold));
    };
    CURB_RETURN_IF_ERROR(CalibratePlannerThresholds(setup.planner, *oracle, model::LearnedVariant::kDistilled, demos,
                                                    cc, train.seed, train.planner.metrics,
                                                    OracleThreshold::kSharesMetadata, model->metadata, reports,
                                                    progress)
                             .status());
    log(Fmt("[calibration] distilled calibrated in %s", Hms(SecondsSince(t)).c_str()));
  }
  reports["distill_seconds"] = SecondsSince(started);
  CURB_RETURN_IF_ERROR(model::SaveModelDirectory(options.model_dir, *model));
  log(Fmt("[distill] wrote %s/distilled.pt and model.yaml in %s", options.model_dir.c_str(),
          Hms(SecondsSince(started)).c_str()));
  return Status::Ok();
}

}  // namespace curb::learning
