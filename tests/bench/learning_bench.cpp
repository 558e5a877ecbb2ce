// Training and inference speed of the learned models (prints numbers; not a timed test).
//   curb_bench_learning [MODEL_DIR]
// Uses MODEL_DIR (default models/default) when it loads, else randomly initialised networks of
// config/train.yaml's architectures. Real scenes from data/ngsim/us101_crwin_02.csv.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "curb/learning/demo_store.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"

using namespace curb;
using Clock = std::chrono::steady_clock;

namespace {
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return 0.0;
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double frac = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - frac) + v[i + 1] * frac : v[i];
}

double Mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

// Appends the wall time of `reps` calls of f (after one warm-up call), seconds.
template <typename F>
void Times(int reps, std::vector<double>& out, F&& f) {
  f();
  for (int i = 0; i < reps; ++i) {
    const auto t0 = Clock::now();
    f();
    out.push_back(Since(t0));
  }
}

template <typename F>
double MedianSeconds(int reps, F&& f) {
  std::vector<double> t;
  f();
  for (int i = 0; i < reps; ++i) {
    const auto t0 = Clock::now();
    f();
    t.push_back(Since(t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const std::string src = CURB_SOURCE_DIR;
  const std::string model_dir = argc > 1 ? argv[1] : src + "/models/default";
  auto cfg = learning::LoadTrainConfig(src + "/config/train.yaml");
  if (!cfg.ok()) {
    std::fprintf(stderr, "%s\n", cfg.status().ToString().c_str());
    return 1;
  }
  model::ConfigureTorchThreads(1);
  std::shared_ptr<model::LearnedModel> net;
  if (auto loaded = model::LoadModelDirectory(model_dir, model::ExpectedInputsFor(cfg->grid)); loaded.ok()) {
    net = *loaded;
    std::printf("model: %s\n", model_dir.c_str());
  } else {
    model::ModelMetadata md;
    const auto e = model::ExpectedInputsFor(cfg->grid);
    md.grid = e.grid;
    md.channels = e.channels;
    md.normalisation = e.normalisation;
    md.vae = cfg->vae.arch;
    md.classifier = cfg->constraint.classifier;
    md.dense = cfg->dense.arch;
    md.ood_threshold = 1.0;
    net = *model::CreateModel(md);
    std::printf("model: random networks of config/train.yaml (%s)\n", loaded.status().ToString().c_str());
  }
  long params_g = 0, params_d = 0, params_v = 0;
  for (const auto& p : net->constraint->parameters()) params_g += p.numel();
  for (const auto& p : net->dense->parameters()) params_d += p.numel();
  for (const auto& p : net->density->parameters()) params_v += p.numel();
  std::printf("parameters: vae %ld, g %ld, dense %ld; torch threads %d\n", params_v, params_g, params_d,
              at::get_num_threads());

  {
    torch::InferenceMode guard;
    for (int b : {91, 128, 256, 1001}) {
      const torch::Tensor x = torch::rand({b, 7, 32, 128});
      const double s = MedianSeconds(5, [&] { net->constraint->FreeLogit(x); });
      std::printf("g network only, batch %4d: %8.0f pairs/s\n", b, b / s);
    }
    const torch::Tensor xd = torch::rand({11, 4, 32, 128});
    const double s = MedianSeconds(20, [&] { net->dense->MapsAt(net->dense->Features(xd), 12.0, 0.3); });
    std::printf("dense network only, 11 slices of 32x128 at one velocity: %.2f ms (%d velocity bins)\n", 1e3 * s,
                net->dense->arch().num_bins());
    const torch::Tensor features = net->dense->Features(xd);
    const double trunk = MedianSeconds(20, [&] { net->dense->Features(xd); });
    std::vector<long> map, cell;
    std::vector<double> vs, vd;
    for (int q = 0; q < 1001; ++q) {
      map.push_back(q % 11);
      cell.push_back((q * 37) % 4096);
      vs.push_back(0.024 * q);
      vd.push_back(-2.0 + 0.004 * q);
    }
    const torch::Tensor tm = torch::tensor(map), tc = torch::tensor(cell);
    const double head = MedianSeconds(20, [&] {
      net->dense->LogitsAtCells(features, tm, tc, model::DenseBinTensorsAt(net->dense->arch(), vs, vd));
    });
    const double map_head = MedianSeconds(20, [&] { net->dense->MapsAt(features, 12.0, 0.3); });
    std::printf("  of which: features of 11 slices %.2f ms; head maps at one velocity %.2f ms; head at 1001 cells, "
                "interpolated over the bins %.2f ms\n",
                1e3 * trunk, 1e3 * map_head, 1e3 * head);
  }

  DemonstrationConfig dc = learning::MakeDemonstrationConfig(*cfg);
  dc.frame_stride = 10;
  auto store = learning::LoadDemoStore({src + "/data/ngsim/us101_crwin_02.csv"}, dc, cfg->grid);
  if (!store.ok()) {
    std::fprintf(stderr, "%s\n", store.status().ToString().c_str());
    return 1;
  }
  auto planner = FrenetPlanner::Create(cfg->planner);
  auto learned = model::MakeLearnedOracle(net, "learned", cfg->grid);
  auto dense = model::MakeLearnedOracle(net, "learned_dense", cfg->grid);
  if (!planner.ok() || !learned.ok() || !dense.ok()) return 1;
  const int scenes = std::min<int>(20, static_cast<int>(store->demos.size()));
  std::vector<double> check_g, check_g_stop, check_d, check_d_stop, area;
  for (int i = 0; i < scenes; ++i) {
    const Scene& scene = store->demos[static_cast<std::size_t>(i)].scene;
    const RoadModel& road = store->road(static_cast<std::size_t>(i));
    auto cands = planner->Candidates(scene, road);
    if (!cands.ok()) continue;
    std::vector<Trajectory> trs;
    for (const auto& c : *cands) trs.push_back(c.trajectory);
    Times(3, check_g, [&] { (void)(*learned)->Check(scene, road, trs, CheckOptions{false}); });
    Times(3, check_g_stop, [&] { (void)(*learned)->Check(scene, road, trs, CheckOptions{true}); });
    Times(5, check_d, [&] { (void)(*dense)->Check(scene, road, trs, CheckOptions{false}); });
    Times(5, check_d_stop, [&] { (void)(*dense)->Check(scene, road, trs, CheckOptions{true}); });
    Times(5, area, [&] { (void)(*dense)->DrivableArea(scene, road); });
  }
  const auto ms = [](const std::vector<double>& v, double q) { return 1e3 * Quantile(v, q); };
  std::printf("Check of the planner's 91 candidates x 11 slices (1001 poses) incl. encoding, %d scenes of window 02:\n",
              scenes);
  std::printf("  learned (g):        p50 %6.1f ms  p99 %6.1f ms  (%.0f pairs/s); stop at first violation p50 %.1f ms\n",
              ms(check_g, 0.5), ms(check_g, 0.99), 1001 / Quantile(check_g, 0.5), ms(check_g_stop, 0.5));
  std::printf("  learned_dense:      p50 %6.2f ms  p99 %6.2f ms; stop at first violation p50 %.2f ms p99 %.2f ms\n",
              ms(check_d, 0.5), ms(check_d, 0.99), ms(check_d_stop, 0.5), ms(check_d_stop, 0.99));
  std::printf("DrivableArea (dense, 11 slices incl. encoding and OOD score): p50 %.2f ms  p99 %.2f ms\n",
              ms(area, 0.5), ms(area, 0.99));

  // FrenetPlanner::Plan with g: the relaxed fallback (a second, relaxed check when the strict
  // one allows no candidate) against the paper's planner (one strict check), same scenes.
  PlannerConfig paper_config = cfg->planner;
  paper_config.relaxed_fallback = false;
  auto paper = FrenetPlanner::Create(paper_config);
  if (!paper.ok()) return 1;
  std::vector<double> plan_relaxed, plan_paper;
  int relaxed_checks = 0, planned = 0;
  for (std::size_t i = 0; i < store->demos.size() && planned < 60; ++i) {
    const Scene& scene = store->demos[i].scene;
    const RoadModel& road = store->road(i);
    auto first = planner->Plan(scene, road, **learned);
    if (!first.ok()) continue;
    ++planned;
    relaxed_checks += first->relaxed_check;
    Times(1, plan_relaxed, [&] { (void)planner->Plan(scene, road, **learned); });
    Times(1, plan_paper, [&] { (void)paper->Plan(scene, road, **learned); });
  }
  std::printf("Plan with g over %d scenes of window 02 (%d needed the relaxed check): relaxed fallback p50 %.1f ms "
              "p99 %.1f ms mean %.1f ms; the paper's planner (one strict check) p50 %.1f ms p99 %.1f ms mean %.1f ms; "
              "mean ratio %.2fx\n",
              planned, relaxed_checks, ms(plan_relaxed, 0.5), ms(plan_relaxed, 0.99), 1e3 * Mean(plan_relaxed),
              ms(plan_paper, 0.5), ms(plan_paper, 0.99), 1e3 * Mean(plan_paper),
              Mean(plan_paper) > 0 ? Mean(plan_relaxed) / Mean(plan_paper) : 0.0);

  std::vector<int> demos;
  for (int i = 0; i < scenes; ++i) demos.push_back(i);
  const auto pairs = learning::ExpertPairs(*store, demos);
  grid::GridEncoder encoder;
  std::vector<float> buf(64 * encoder.floats_per_grid());
  (void)learning::EncodePairs(*store, encoder, std::span(pairs).first(64), buf.data());
  const torch::Tensor x = torch::from_blob(buf.data(), {64, 7, 32, 128});
  model::ConvVae vae(cfg->vae.arch);
  torch::optim::Adam opt(vae->parameters(), torch::optim::AdamOptions(1e-3));
  const double step = MedianSeconds(5, [&] { learning::VaeStep(vae, opt, x, 1.0, 28672.0); });
  std::printf("VAE training, batch 64: %.0f pairs/s\n", 64 / step);
  const auto t0 = Clock::now();
  (void)learning::EncodePairs(*store, encoder, std::span(pairs).first(64), buf.data());
  std::printf("grid encoding: %.1f us per pair\n", 1e6 * Since(t0) / 64);
  return 0;
}
