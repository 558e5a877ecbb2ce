#include "curb/learning/trainers.hpp"

#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include "curb/model/learned_oracle.hpp"

namespace curb::learning {
namespace {

torch::Tensor Grids(std::vector<float>& buffer, std::size_t n, int channels, const grid::GridEncoder& encoder) {
  return torch::from_blob(buffer.data(), {static_cast<long>(n), channels, encoder.config().spec.rows,
                                          encoder.config().spec.cols});
}

}  // namespace

VaeLosses VaeStep(model::ConvVae& vae, torch::optim::Optimizer& optimizer, const torch::Tensor& x, double beta,
                  double kl_normaliser) {
  vae->train();
  optimizer.zero_grad();
  const model::LatentGaussian q = vae->Encode(x);
  const torch::Tensor recon = vae->Decode(model::ConvVaeImpl::Sample(q));
  const torch::Tensor rec = vae->Rmse(x, recon).mean();
  const torch::Tensor kl = model::KlToStandardNormal(q).mean() / kl_normaliser;
  const torch::Tensor loss = rec + beta * kl;
  loss.backward();
  optimizer.step();
  vae->eval();
  return {loss.item<double>(), rec.item<double>(), kl.item<double>(), beta};
}

VaeLosses VaeEvaluate(model::ConvVae& vae, const torch::Tensor& x, double beta, double kl_normaliser) {
  torch::NoGradGuard no_grad;
  const model::LatentGaussian q = vae->Encode(x);
  const torch::Tensor rec = vae->Rmse(x, vae->Decode(q.mean)).mean();
  const torch::Tensor kl = model::KlToStandardNormal(q).mean() / kl_normaliser;
  return {(rec + beta * kl).item<double>(), rec.item<double>(), kl.item<double>(), beta};
}

Result<std::vector<double>> ScorePairs(model::ConvVae& vae, const DemoStore& store, const grid::GridEncoder& encoder,
                                       std::span<const LabelledPair> pairs, int batch_size) {
  torch::NoGradGuard no_grad;
  std::vector<double> scores;
  scores.reserve(pairs.size());
  std::vector<float> buffer;
  for (std::size_t start = 0; start < pairs.size(); start += static_cast<std::size_t>(batch_size)) {
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(batch_size), pairs.size() - start);
    buffer.resize(n * encoder.floats_per_grid());
    CURB_RETURN_IF_ERROR(EncodePairs(store, encoder, pairs.subspan(start, n), buffer.data()));
    const torch::Tensor s = model::OodScore(vae, Grids(buffer, n, grid::kNumChannels, encoder)).contiguous();
    const float* p = s.data_ptr<float>();
    scores.insert(scores.end(), p, p + n);
  }
  return scores;
}

ConstraintLosses ConstraintStep(model::ConstraintNet& g, torch::optim::Optimizer& optimizer,
                                const torch::Tensor& expert, const torch::Tensor& constrained,
                                const ConstraintLossWeights& w, const torch::Tensor& planner_free) {
  g->train();
  optimizer.zero_grad();
  ConstraintLosses out;
  torch::Tensor loss = torch::zeros({});
  torch::Tensor classification = torch::zeros({});
  int halves = 0;
  if (expert.defined() && expert.size(0) > 0) {
    const model::LatentGaussian q = g->vae()->Encode(expert);
    const torch::Tensor logit = g->ClassifyLatent(q.mean);
    torch::Tensor free_logits = logit;
    if (planner_free.defined() && planner_free.size(0) > 0) free_logits = torch::cat({logit, g->FreeLogit(planner_free)});
    // -ln(1 - y) with y = P(constrained) = sigmoid(-logit): softplus(-logit).
    classification = classification + torch::nn::functional::softplus(-free_logits).mean();
    ++halves;
    const torch::Tensor rec = g->vae()->Rmse(expert, g->vae()->Decode(model::ConvVaeImpl::Sample(q))).mean();
    const torch::Tensor kl = model::KlToStandardNormal(q).mean() / w.kl_normaliser;
    loss = loss + w.reconstruction * rec + w.kl * kl;
    out.reconstruction = rec.item<double>();
    out.kl = kl.item<double>();
    out.expert_free_rate = (logit.detach() >= w.free_logit_threshold).to(torch::kFloat).mean().item<double>();
  }
  if (constrained.defined() && constrained.size(0) > 0) {
    const torch::Tensor logit = g->FreeLogit(constrained);
    // -ln(y_hat) with y_hat = P(constrained) = sigmoid(-logit): softplus(logit).
    classification = classification + torch::nn::functional::softplus(logit).mean();
    ++halves;
    out.constrained_caught_rate = (logit.detach() < w.free_logit_threshold).to(torch::kFloat).mean().item<double>();
  }
  if (halves == 0) {
    g->eval();
    return out;
  }
  loss = loss + classification;
  loss.backward();
  optimizer.step();
  g->eval();
  out.classification = classification.item<double>();
  out.total = loss.item<double>();
  return out;
}

Result<std::vector<double>> FreeLogits(model::ConstraintNet& g, const DemoStore& store,
                                       const grid::GridEncoder& encoder, std::span<const LabelledPair> pairs,
                                       int batch_size) {
  torch::NoGradGuard no_grad;
  std::vector<double> logits;
  logits.reserve(pairs.size());
  std::vector<float> buffer;
  for (std::size_t start = 0; start < pairs.size(); start += static_cast<std::size_t>(batch_size)) {
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(batch_size), pairs.size() - start);
    buffer.resize(n * encoder.floats_per_grid());
    CURB_RETURN_IF_ERROR(EncodePairs(store, encoder, pairs.subspan(start, n), buffer.data()));
    const torch::Tensor l = g->FreeLogit(Grids(buffer, n, grid::kNumChannels, encoder)).contiguous();
    const float* p = l.data_ptr<float>();
    logits.insert(logits.end(), p, p + n);
  }
  return logits;
}

DenseLosses DenseStep(model::DenseNet& dense, torch::optim::Optimizer& optimizer, const torch::Tensor& inputs,
                      const torch::Tensor& cells, const torch::Tensor& labels) {
  dense->train();
  optimizer.zero_grad();
  const torch::Tensor maps = dense->forward(inputs).flatten(1);
  const torch::Tensor logit = maps.gather(1, cells.view({-1, 1})).squeeze(1);
  const torch::Tensor y = labels.to(torch::kFloat);
  const double n_free = y.sum().item<double>();
  const double n = static_cast<double>(y.size(0));
  const double n_con = n - n_free;
  // Class-balanced weights: each class contributes half of the loss when both are present.
  const double w_free = n_free > 0 ? (n_con > 0 ? 0.5 * n / n_free : 1.0) : 0.0;
  const double w_con = n_con > 0 ? (n_free > 0 ? 0.5 * n / n_con : 1.0) : 0.0;
  const torch::Tensor weight = y * w_free + (1 - y) * w_con;
  const torch::Tensor loss = torch::nn::functional::binary_cross_entropy_with_logits(
      logit, y, torch::nn::functional::BinaryCrossEntropyWithLogitsFuncOptions().weight(weight));
  loss.backward();
  optimizer.step();
  dense->eval();
  const double acc = ((logit.detach() >= 0).to(torch::kFloat) == y).to(torch::kFloat).mean().item<double>();
  return {loss.item<double>(), acc};
}

Result<std::vector<double>> DenseLogits(model::DenseNet& dense, const DemoStore& store,
                                        const grid::GridEncoder& encoder, std::span<const LabelledPair> pairs,
                                        int batch_size, double vs_bin_mps, double vd_bin_mps) {
  torch::NoGradGuard no_grad;
  // One representative pair (at the bin centres) per (demo, slice, vs bin, vd bin).
  std::map<std::tuple<int, int, long, long>, std::size_t> groups;
  std::vector<LabelledPair> reps;
  std::vector<std::size_t> group_of(pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const LabelledPair& p = pairs[i];
    const long vs = std::lround(p.ego.vs_mps / vs_bin_mps);
    const long vd = vd_bin_mps > 0 ? std::lround(p.ego.vd_mps / vd_bin_mps) : 0L;
    const auto [it, inserted] = groups.emplace(std::make_tuple(p.demo, p.slice, vs, vd), reps.size());
    if (inserted) {
      LabelledPair r = p;
      r.ego.vs_mps = vs * vs_bin_mps;
      r.ego.vd_mps = vd * vd_bin_mps;
      reps.push_back(r);
    }
    group_of[i] = it->second;
  }
  const std::size_t plane = encoder.floats_per_channel();
  std::vector<float> maps(reps.size() * plane);
  std::vector<float> buffer;
  std::vector<int> cells;
  for (std::size_t start = 0; start < reps.size(); start += static_cast<std::size_t>(batch_size)) {
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(batch_size), reps.size() - start);
    buffer.resize(n * (grid::kNumStateChannels + 2) * plane);
    CURB_RETURN_IF_ERROR(
        EncodeDenseSamples(store, encoder, std::span(reps).subspan(start, n), buffer.data(), cells));
    const torch::Tensor out = dense->forward(Grids(buffer, n, grid::kNumStateChannels + 2, encoder)).contiguous();
    std::copy_n(out.data_ptr<float>(), n * plane, maps.begin() + static_cast<long>(start * plane));
  }
  std::vector<double> logits;
  logits.reserve(pairs.size());
  const GridSpec& spec = encoder.config().spec;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const LabelledPair& p = pairs[i];
    const auto d = static_cast<std::size_t>(p.demo);
    const FrenetAgentState centre = model::MaskCentreAt(store.ego_now[d], p.slice * encoder.config().slice_dt_s);
    const auto cell = model::MaskCellOf(spec, centre, p.ego.s_m, p.ego.d_m);
    logits.push_back(cell ? static_cast<double>(maps[group_of[i] * plane +
                                                     static_cast<std::size_t>(cell->first * spec.cols + cell->second)])
                          : std::numeric_limits<double>::quiet_NaN());
  }
  return logits;
}

}  // namespace curb::learning
