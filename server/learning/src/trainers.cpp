#include "curb/learning/trainers.hpp"

#include <cmath>
#include <limits>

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
  const torch::Tensor rec = model::ReconstructionRmse(x, recon).mean();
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
  const torch::Tensor rec = model::ReconstructionRmse(x, vae->Decode(q.mean)).mean();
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
                                const ConstraintLossWeights& w) {
  g->train();
  optimizer.zero_grad();
  ConstraintLosses out;
  torch::Tensor loss = torch::zeros({});
  torch::Tensor classification = torch::zeros({});
  int halves = 0;
  if (expert.defined() && expert.size(0) > 0) {
    const model::LatentGaussian q = g->vae()->Encode(expert);
    const torch::Tensor logit = g->ClassifyLatent(q.mean);
    // -ln(1 - y) with y = P(constrained) = sigmoid(-logit): softplus(-logit).
    classification = classification + torch::nn::functional::softplus(-logit).mean();
    ++halves;
    const torch::Tensor rec = model::ReconstructionRmse(expert, g->vae()->Decode(model::ConvVaeImpl::Sample(q))).mean();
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
                                        int batch_size) {
  torch::NoGradGuard no_grad;
  std::vector<double> logits;
  logits.reserve(pairs.size());
  std::vector<float> buffer;
  std::vector<int> cells;
  const std::size_t plane = encoder.floats_per_channel();
  for (std::size_t start = 0; start < pairs.size(); start += static_cast<std::size_t>(batch_size)) {
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(batch_size), pairs.size() - start);
    buffer.resize(n * (grid::kNumStateChannels + 2) * plane);
    CURB_RETURN_IF_ERROR(EncodeDenseSamples(store, encoder, pairs.subspan(start, n), buffer.data(), cells));
    const torch::Tensor maps = dense->forward(Grids(buffer, n, grid::kNumStateChannels + 2, encoder)).contiguous();
    const float* p = maps.data_ptr<float>();
    for (std::size_t i = 0; i < n; ++i) {
      logits.push_back(cells[i] < 0 ? std::numeric_limits<double>::quiet_NaN()
                                    : static_cast<double>(p[i * plane + static_cast<std::size_t>(cells[i])]));
    }
  }
  return logits;
}

}  // namespace curb::learning
