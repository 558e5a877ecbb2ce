// Training and inference speed of the learned models (prints numbers; not a timed test).
//   curb_bench_learning [MODEL_DIR]
// Uses MODEL_DIR (default models/default) when it loads, else randomly initialised networks of
// config/train.yaml's architectures. Real scenes from data/ngsim/us101_crwin_02.csv.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>

#include "curb/grid/grid_encoder.hpp"
#include "curb/learning/demo_store.hpp"
#include "curb/learning/train_config.hpp"
#include "curb/learning/trainers.hpp"
#include "curb/model/learned_oracle.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/road/frenet_scene.hpp"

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

// As Times, with `evict` (untimed) before every call: the dense backends keep their last
// forward pass for bit-identical inputs, and a timed check must compute.
template <typename E, typename F>
void TimesComputed(int reps, std::vector<double>& out, E&& evict, F&& f) {
  evict();
  f();
  for (int i = 0; i < reps; ++i) {
    evict();
    const auto t0 = Clock::now();
    f();
    out.push_back(Since(t0));
  }
}

// Sends its checks in turn to two instances of one backend: two consecutive checks of one
// Plan (strict, then relaxed on the same candidates) reach different instances, so neither
// reuses the other's forward pass. The baseline "every check computed".
class AlternatingOracle final : public ConstraintOracle {
 public:
  AlternatingOracle(ConstraintOracle& a, ConstraintOracle& b) : a_(a), b_(b) {}
  std::string name() const override { return a_.name(); }
  Result<std::vector<TrajectoryVerdict>> Check(const Scene& scene, const RoadModel& road,
                                              const std::vector<Trajectory>& trajectories,
                                              const CheckOptions& options) override {
    return (calls_++ % 2 == 0 ? a_ : b_).Check(scene, road, trajectories, options);
  }
  Result<DrivableMask> DrivableArea(const Scene& scene, const RoadModel& road) override {
    return a_.DrivableArea(scene, road);
  }

 private:
  ConstraintOracle& a_;
  ConstraintOracle& b_;
  long calls_ = 0;
};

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
  // g on every pose, the baseline of g once per distinct pose (LearnedOracleOptions).
  model::LearnedOracleOptions every_pose;
  every_pose.deduplicate_poses = false;
  auto learned_every = model::MakeLearnedOracle(net, "learned", cfg->grid, every_pose);
  auto dense = model::MakeLearnedOracle(net, "learned_dense", cfg->grid);
  if (!planner.ok() || !learned.ok() || !learned_every.ok() || !dense.ok()) return 1;
  // g's distilled student, when the model directory has one (curb distill).
  std::optional<std::unique_ptr<ConstraintOracle>> distilled;
  if (net->distilled) {
    auto d = model::MakeLearnedOracle(net, "learned_distilled", cfg->grid);
    if (!d.ok()) return 1;
    distilled = std::move(*d);
  }
  const int scenes = std::min<int>(20, static_cast<int>(store->demos.size()));
  std::vector<double> check_g, check_g_every, check_g_stop, check_d, check_d_stop, check_s, check_s_stop, area;
  std::vector<double> repeat_d, repeat_s;  // the relaxed check right after the strict one, same inputs
  std::vector<double> check_s_2threads;     // the student's check on two intra-op threads
  for (int i = 0; i < scenes; ++i) {
    const Scene& scene = store->demos[static_cast<std::size_t>(i)].scene;
    const RoadModel& road = store->road(static_cast<std::size_t>(i));
    const auto j = static_cast<std::size_t>((i + 1) % scenes);
    const Scene& other = store->demos[j].scene;
    const RoadModel& other_road = store->road(j);
    auto cands = planner->Candidates(scene, road);
    if (!cands.ok()) continue;
    std::vector<Trajectory> trs;
    for (const auto& c : *cands) trs.push_back(c.trajectory);
    CheckOptions relaxed;
    relaxed.relaxed = true;
    const auto evict_d = [&] { (void)(*dense)->DrivableArea(other, other_road); };
    for (int r = 0; r < 3; ++r) {  // alternating, so that both see the same machine
      Times(1, check_g, [&] { (void)(*learned)->Check(scene, road, trs, CheckOptions{false}); });
      Times(1, check_g_every, [&] { (void)(*learned_every)->Check(scene, road, trs, CheckOptions{false}); });
    }
    Times(3, check_g_stop, [&] { (void)(*learned)->Check(scene, road, trs, CheckOptions{true}); });
    TimesComputed(5, check_d, evict_d, [&] { (void)(*dense)->Check(scene, road, trs, CheckOptions{false}); });
    TimesComputed(5, check_d_stop, evict_d, [&] { (void)(*dense)->Check(scene, road, trs, CheckOptions{true}); });
    TimesComputed(5, repeat_d, [&] { (void)(*dense)->Check(scene, road, trs, CheckOptions{true}); },
                  [&] { (void)(*dense)->Check(scene, road, trs, relaxed); });
    TimesComputed(5, area, evict_d, [&] { (void)(*dense)->DrivableArea(scene, road); });
    if (distilled) {
      const auto evict_s = [&] { (void)(*distilled)->DrivableArea(other, other_road); };
      TimesComputed(5, check_s, evict_s, [&] { (void)(*distilled)->Check(scene, road, trs, CheckOptions{false}); });
      TimesComputed(5, check_s_stop, evict_s,
                    [&] { (void)(*distilled)->Check(scene, road, trs, CheckOptions{true}); });
      TimesComputed(5, repeat_s, [&] { (void)(*distilled)->Check(scene, road, trs, CheckOptions{true}); },
                    [&] { (void)(*distilled)->Check(scene, road, trs, relaxed); });
      // The same check with two libtorch intra-op threads (both cores for one check).
      torch::set_num_threads(2);
      TimesComputed(5, check_s_2threads, evict_s,
                    [&] { (void)(*distilled)->Check(scene, road, trs, CheckOptions{true}); });
      torch::set_num_threads(1);
    }
  }
  const auto ms = [](const std::vector<double>& v, double q) { return 1e3 * Quantile(v, q); };
  std::printf("Check of the planner's 91 candidates x 11 slices (1001 poses) incl. encoding, %d scenes of window 02:\n",
              scenes);
  std::printf("  learned (g):        p50 %6.1f ms  p99 %6.1f ms  (%.0f pairs/s); stop at first violation p50 %.1f ms\n",
              ms(check_g, 0.5), ms(check_g, 0.99), 1001 / Quantile(check_g, 0.5), ms(check_g_stop, 0.5));
  std::printf("    g on every pose (no deduplication, the baseline): p50 %6.1f ms  p99 %6.1f ms; distinct poses / every "
              "pose p50 %.3f\n",
              ms(check_g_every, 0.5), ms(check_g_every, 0.99), Quantile(check_g, 0.5) / Quantile(check_g_every, 0.5));
  std::printf("  learned_dense:      p50 %6.2f ms  p99 %6.2f ms; stop at first violation p50 %.2f ms p99 %.2f ms; "
              "relaxed right after it (same inputs, kept forward pass) p50 %.2f ms p99 %.2f ms\n",
              ms(check_d, 0.5), ms(check_d, 0.99), ms(check_d_stop, 0.5), ms(check_d_stop, 0.99), ms(repeat_d, 0.5),
              ms(repeat_d, 0.99));
  if (distilled) {
    std::printf("  learned_distilled:  p50 %6.2f ms  p99 %6.2f ms; stop at first violation p50 %.2f ms p99 %.2f ms; "
                "relaxed right after it p50 %.2f ms p99 %.2f ms\n",
                ms(check_s, 0.5), ms(check_s, 0.99), ms(check_s_stop, 0.5), ms(check_s_stop, 0.99), ms(repeat_s, 0.5),
                ms(repeat_s, 0.99));
    std::printf("    on 2 intra-op threads (torch::set_num_threads(2)), stop at first violation: p50 %.2f ms p99 %.2f ms "
                "(%.2fx the one-thread p50)\n",
                ms(check_s_2threads, 0.5), ms(check_s_2threads, 0.99),
                Quantile(check_s_stop, 0.5) / Quantile(check_s_2threads, 0.5));
  } else {
    std::printf("  learned_distilled:  not measured (the model directory has no distilled.pt: curb distill)\n");
  }
  std::printf("DrivableArea (dense, 11 slices incl. encoding and OOD score): p50 %.2f ms  p99 %.2f ms\n",
              ms(area, 0.5), ms(area, 0.99));

  // FrenetPlanner::Plan (the relaxed fallback, as config/planner.yaml) with each learned backend
  // on scenes of the held-out windows (05 13 20 27, every 10th frame), the paper's planner (one
  // strict check) beside it; the issue-17 target is Plan p99 <= 10 ms in-process.
  PlannerConfig paper_config = cfg->planner;
  paper_config.relaxed_fallback = false;
  auto paper = FrenetPlanner::Create(paper_config);
  if (!paper.ok()) return 1;
  // The same planner checking in order of cost, 8 candidates per check (the same choices).
  PlannerConfig batched_config = cfg->planner;
  batched_config.check_batch_candidates = 8;
  auto batched = FrenetPlanner::Create(batched_config);
  if (!batched.ok()) return 1;
  auto held = learning::LoadDemoStore({src + "/data/ngsim/us101_crwin_05.csv", src + "/data/ngsim/us101_crwin_13.csv",
                                       src + "/data/ngsim/us101_crwin_20.csv", src + "/data/ngsim/us101_crwin_27.csv"},
                                      dc, cfg->grid);
  if (!held.ok()) {
    std::fprintf(stderr, "%s\n", held.status().ToString().c_str());
    return 1;
  }
  // Second instances of the dense backends (the same weights): the baseline Plan sends its
  // strict and its relaxed check to different instances, so every check is computed.
  auto dense_b = model::MakeLearnedOracle(net, "learned_dense", cfg->grid);
  if (!dense_b.ok()) return 1;
  std::optional<std::unique_ptr<ConstraintOracle>> distilled_b;
  if (distilled) {
    auto d = model::MakeLearnedOracle(net, "learned_distilled", cfg->grid);
    if (!d.ok()) return 1;
    distilled_b = std::move(*d);
  }
  struct PlanBackend {
    std::string name;
    ConstraintOracle* oracle;
    ConstraintOracle* second;  // another instance, or nullptr (g keeps no forward pass)
  };
  std::vector<PlanBackend> plan_oracles = {{"learned (g)", learned->get(), nullptr},
                                           {"learned_dense", dense->get(), dense_b->get()}};
  if (distilled) plan_oracles.push_back({"learned_distilled", distilled->get(), distilled_b->get()});
  const std::size_t plan_scenes = std::min<std::size_t>(200, held->demos.size());
  std::printf("Plan over %zu scenes of the held-out windows (relaxed fallback; the paper's planner: one strict check;\n"
              "  every check computed: strict and relaxed on two instances, no forward pass reused):\n",
              plan_scenes);
  for (const auto& backend : plan_oracles) {
    std::vector<double> plan_relaxed, plan_paper, plan_computed;
    int relaxed_checks = 0;
    const std::size_t n = backend.name == "learned (g)" ? std::min<std::size_t>(60, plan_scenes) : plan_scenes;
    const auto scene_of = [&](std::size_t i) -> const Scene& { return held->demos[i].scene; };
    // One pass per way of planning, scene after scene: consecutive calls never repeat a scene,
    // so nothing is reused across passes.
    for (std::size_t i = 0; i < n; ++i) {
      auto first = planner->Plan(scene_of(i), held->road(i), *backend.oracle);
      if (first.ok()) relaxed_checks += first->relaxed_check;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const auto t0 = Clock::now();
      (void)planner->Plan(scene_of(i), held->road(i), *backend.oracle);
      plan_relaxed.push_back(Since(t0));
    }
    for (std::size_t i = 0; i < n; ++i) {
      const auto t0 = Clock::now();
      (void)paper->Plan(scene_of(i), held->road(i), *backend.oracle);
      plan_paper.push_back(Since(t0));
    }
    std::vector<double> plan_batched;
    int batched_differs = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto t0 = Clock::now();
      auto b = batched->Plan(scene_of(i), held->road(i), *backend.oracle);
      plan_batched.push_back(Since(t0));
      auto full = planner->Plan(scene_of(i), held->road(i), *backend.oracle);
      if (!b.ok() || !full.ok() || b->chosen_index != full->chosen_index) ++batched_differs;
    }
    if (backend.second != nullptr) {
      AlternatingOracle alternating(*backend.oracle, *backend.second);
      for (std::size_t i = 0; i < n; ++i) {
        const auto t0 = Clock::now();
        (void)planner->Plan(scene_of(i), held->road(i), alternating);
        plan_computed.push_back(Since(t0));
      }
    }
    std::printf("  %-18s n %3zu (%d relaxed): p50 %6.2f ms  p99 %6.2f ms  mean %6.2f ms; paper's planner p50 %6.2f ms "
                "p99 %6.2f ms",
                backend.name.c_str(), plan_relaxed.size(), relaxed_checks, ms(plan_relaxed, 0.5), ms(plan_relaxed, 0.99),
                1e3 * Mean(plan_relaxed), ms(plan_paper, 0.5), ms(plan_paper, 0.99));
    std::printf("; in cost order, 8 per check p50 %6.2f ms p99 %6.2f ms mean %6.2f ms (%d choices differ)",
                ms(plan_batched, 0.5), ms(plan_batched, 0.99), 1e3 * Mean(plan_batched), batched_differs);
    if (!plan_computed.empty()) {
      std::printf("; every check computed p50 %6.2f ms p99 %6.2f ms mean %6.2f ms (p99 ratio %.2f)", ms(plan_computed, 0.5),
                  ms(plan_computed, 0.99), 1e3 * Mean(plan_computed),
                  Quantile(plan_relaxed, 0.99) / Quantile(plan_computed, 0.99));
    }
    std::printf("\n");
  }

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

  // Cheaper arithmetic for g (issue 17): intra-op threads, channels-last layout and bfloat16
  // weights and inputs, on the real pairs of the planner's candidates of one scene; each against
  // fp32 on one thread: pairs/s and the largest logit difference.
  {
    torch::InferenceMode guard;
    const Scene& scene = store->demos[0].scene;
    const RoadModel& road = store->road(0);
    auto cands = planner->Candidates(scene, road);
    if (cands.ok()) {
      const auto others = grid::OthersAtSlices(scene, road, cfg->grid);
      std::vector<float> grids;
      int n = 0;
      for (const auto& c : *cands) {
        auto states = grid::EgoAtSlices(scene.ego, c.trajectory, road, cfg->grid);
        if (!states.ok()) continue;
        for (std::size_t k = 1; k < states->size(); ++k) {
          grids.resize((n + 1) * encoder.floats_per_grid());
          if (encoder.Encode((*states)[k], others[k], road, grids.data() + n * encoder.floats_per_grid()).ok()) ++n;
        }
      }
      const torch::Tensor x = torch::from_blob(grids.data(), {n, 7, 32, 128}).clone();
      const torch::Tensor ref = net->constraint->FreeLogit(x);
      const auto rate = [&](const char* what, int threads, const torch::Tensor& in, model::ConstraintNet& g) {
        torch::set_num_threads(threads);
        const double s = MedianSeconds(5, [&] { g->FreeLogit(in); });
        const double diff = (g->FreeLogit(in).to(torch::kFloat) - ref).abs().max().item<double>();
        std::printf("  %-34s %d thread(s): %8.0f pairs/s (%5.1f ms for %d pairs), max |logit - fp32| %.4f\n", what,
                    threads, n / s, 1e3 * s, n, diff);
      };
      std::printf("g on the %d real pairs of one scene's candidates (t_1..t_10):\n", n);
      rate("fp32", 1, x, net->constraint);
      rate("fp32", 2, x, net->constraint);
      rate("fp32 channels-last", 1, x.contiguous(torch::MemoryFormat::ChannelsLast), net->constraint);
      model::ConstraintNet bf(net->metadata.vae, net->metadata.classifier);
      {
        auto dst = bf->named_parameters(true);
        for (const auto& p : net->constraint->named_parameters(true)) dst[p.key()].copy_(p.value());
      }
      bf->to(torch::kBFloat16);
      bf->eval();
      rate("bfloat16", 1, x.to(torch::kBFloat16), bf);
      torch::set_num_threads(1);
    }
  }

  // Cheaper arithmetic for the dense backends' network (issue 17): its trunk (the features of
  // the 11 slices, most of a check's time) in channels-last and in bfloat16 (the head in fp32 on
  // the bfloat16 features), on the real inputs of 20 scenes; against fp32: time, the largest
  // logit change of the maps at the ego's velocity and the share of cells whose decision at the
  // backend's strict threshold flips.
  {
    torch::InferenceMode guard;
    const bool student = net->distilled.get() != nullptr;
    model::DenseNet& dn = student ? net->distilled : net->dense;
    const double threshold = student ? net->metadata.distilled_free_logit_threshold
                                     : net->metadata.dense_free_logit_threshold;
    model::DenseNet bf(dn->arch());
    {
      auto dst = bf->named_parameters(true);
      for (const auto& p : dn->named_parameters(true)) dst[p.key()].copy_(p.value());
      auto dst_b = bf->named_buffers(true);
      for (const auto& b : dn->named_buffers(true)) dst_b[b.key()].copy_(b.value());
    }
    bf->to(torch::kBFloat16);
    bf->eval();
    const std::size_t per_input = static_cast<std::size_t>(grid::kNumStateChannels) * encoder.floats_per_channel();
    std::vector<double> t_fp32, t_cl, t_bf16;
    double max_diff = 0.0;
    long flipped = 0, cells = 0;
    std::string cl_error, bf_error;
    for (int i = 0; i < scenes; ++i) {
      const Scene& scene = store->demos[static_cast<std::size_t>(i)].scene;
      const RoadModel& road = store->road(static_cast<std::size_t>(i));
      const FrenetAgentState ego_now = ToFrenet(scene.ego, road);
      const auto others = grid::OthersAtSlices(scene, road, cfg->grid);
      const int k_slices = cfg->grid.num_slices;
      std::vector<float> buffer(static_cast<std::size_t>(k_slices) * per_input);
      bool ok = true;
      for (int k = 0; k < k_slices && ok; ++k) {
        ok = model::EncodeDenseInput(encoder, model::MaskCentreAt(ego_now, k * cfg->grid.slice_dt_s),
                                     others[static_cast<std::size_t>(k)], road,
                                     buffer.data() + static_cast<std::size_t>(k) * per_input)
                 .ok();
      }
      if (!ok) continue;
      const torch::Tensor x = torch::from_blob(buffer.data(), {k_slices, grid::kNumStateChannels, 32, 128}).clone();
      const torch::Tensor x_cl = x.contiguous(torch::MemoryFormat::ChannelsLast);
      const torch::Tensor x_bf = x.to(torch::kBFloat16);
      t_fp32.push_back(MedianSeconds(3, [&] { dn->Features(x); }));
      try {
        t_cl.push_back(MedianSeconds(3, [&] { dn->Features(x_cl); }));
      } catch (const c10::Error& e) {
        if (cl_error.empty()) cl_error = e.what_without_backtrace();
      }
      try {
        t_bf16.push_back(MedianSeconds(3, [&] { bf->Features(x_bf); }));
        const torch::Tensor ref = dn->MapsAt(dn->Features(x), ego_now.vs_mps, ego_now.vd_mps);
        const torch::Tensor low = dn->MapsAt(bf->Features(x_bf).to(torch::kFloat), ego_now.vs_mps, ego_now.vd_mps);
        max_diff = std::max(max_diff, (low - ref).abs().max().item<double>());
        flipped += ((ref >= threshold) != (low >= threshold)).sum().item<long>();
        cells += ref.numel();
      } catch (const c10::Error& e) {
        if (bf_error.empty()) bf_error = e.what_without_backtrace();
      }
    }
    if (!cl_error.empty()) std::printf("  channels-last trunk failed: %s\n", cl_error.c_str());
    if (!bf_error.empty()) std::printf("  bfloat16 trunk failed: %s\n", bf_error.c_str());
    std::printf("%s network's trunk, 11 slices of %d scenes: fp32 p50 %.2f ms", student ? "learned_distilled" : "learned_dense",
                static_cast<int>(t_fp32.size()), 1e3 * Quantile(t_fp32, 0.5));
    if (!t_cl.empty()) {
      std::printf("; channels-last %.2f ms (%.2fx)", 1e3 * Quantile(t_cl, 0.5), Quantile(t_fp32, 0.5) / Quantile(t_cl, 0.5));
    }
    if (!t_bf16.empty() && cells > 0) {
      std::printf("; bfloat16 %.2f ms (%.2fx), max |logit - fp32| %.3f, decisions flipped at the strict threshold %.3f %% "
                  "of %ld cells",
                  1e3 * Quantile(t_bf16, 0.5), Quantile(t_fp32, 0.5) / Quantile(t_bf16, 0.5), max_diff,
                  100.0 * static_cast<double>(flipped) / static_cast<double>(cells), cells);
    }
    std::printf("\n");
  }
  return 0;
}
