#include "curb/learning/trainers.hpp"

#include <cmath>
#include <limits>
#include <map>

#include "curb/model/learned_oracle.hpp"

namespace curb::learning {
namespace {

torch::Tensor Grids(std::vector<float>& buffer, std::size_t n, int channels, const grid::GridEncoder& encoder) {
  return torch::from_blob(buffer.data(), {static_cast<long>(n), channels, encoder.config().spec.rows,
                                          encoder.config().spec.cols});
}

}  // namespace

Result<torch::Tensor> EncodeGrids(const DemoStore& store, const grid::GridEncoder& encoder,
                                  std::span<const LabelledPair> pairs, std::vector<float>& buffer) {
  buffer.resize(pairs.size() * encoder.floats_per_grid());
  CURB_RETURN_IF_ERROR(EncodePairs(store, encoder, pairs, buffer.data()));
  return Grids(buffer, pairs.size(), grid::kNumChannels, encoder).clone();
}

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

Result<DenseBatch> MakeDenseBatch(const DemoStore& store, const grid::GridEncoder& encoder,
                                  const model::DenseArchitecture& arch, std::span<const LabelledPair> pairs) {
  const std::size_t per = static_cast<std::size_t>(grid::kNumStateChannels) * encoder.floats_per_channel();
  std::vector<float> inputs(pairs.size() * per);
  std::vector<int> cells;
  CURB_RETURN_IF_ERROR(EncodeDenseSamples(store, encoder, pairs, inputs.data(), cells));
  std::vector<long> keep, cell_ids;
  std::vector<float> labels;
  std::vector<double> vs, vd;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (cells[i] < 0) continue;
    keep.push_back(static_cast<long>(i));
    cell_ids.push_back(cells[i]);
    labels.push_back(pairs[i].free ? 1.f : 0.f);
    vs.push_back(pairs[i].ego.vs_mps);
    vd.push_back(pairs[i].ego.vd_mps);
  }
  DenseBatch batch;
  if (keep.empty()) return batch;
  const torch::Tensor all = Grids(inputs, pairs.size(), grid::kNumStateChannels, encoder);
  batch.inputs = all.index_select(0, torch::tensor(keep, torch::kLong));  // a copy: `inputs` dies here
  batch.cells = torch::tensor(cell_ids, torch::kLong);
  batch.bins = model::DenseBinTensorsAt(arch, vs, vd);
  batch.labels = torch::tensor(labels);
  return batch;
}

namespace {

// Class-balanced BCE of the interpolated logits: each class contributes half of the loss
// when both are present.
torch::Tensor BalancedBce(const torch::Tensor& logit, const torch::Tensor& y) {
  const double n_free = y.sum().item<double>();
  const double n = static_cast<double>(y.size(0));
  const double n_con = n - n_free;
  const double w_free = n_free > 0 ? (n_con > 0 ? 0.5 * n / n_free : 1.0) : 0.0;
  const double w_con = n_con > 0 ? (n_free > 0 ? 0.5 * n / n_con : 1.0) : 0.0;
  const torch::Tensor weight = y * w_free + (1 - y) * w_con;
  return torch::nn::functional::binary_cross_entropy_with_logits(
      logit, y, torch::nn::functional::BinaryCrossEntropyWithLogitsFuncOptions().weight(weight));
}

torch::Tensor BatchLogits(model::DenseNet& dense, const DenseBatch& batch) {
  return dense->LogitsAtCells(dense->Features(batch.inputs), torch::arange(batch.size(), torch::kLong), batch.cells,
                              batch.bins);
}

double Accuracy(const torch::Tensor& logit, const torch::Tensor& y) {
  return ((logit.detach() >= 0).to(torch::kFloat) == y).to(torch::kFloat).mean().item<double>();
}

}  // namespace

DenseLosses DenseEvaluate(model::DenseNet& dense, const DenseBatch& batch) {
  if (batch.size() == 0) return {};
  torch::NoGradGuard no_grad;
  const torch::Tensor logit = BatchLogits(dense, batch);
  return {BalancedBce(logit, batch.labels).item<double>(), Accuracy(logit, batch.labels)};
}

DenseLosses DenseStep(model::DenseNet& dense, torch::optim::Optimizer& optimizer, const DenseBatch& batch) {
  if (batch.size() == 0) return {};
  dense->train();
  optimizer.zero_grad();
  const torch::Tensor logit = BatchLogits(dense, batch);
  const torch::Tensor loss = BalancedBce(logit, batch.labels);
  loss.backward();
  optimizer.step();
  dense->eval();
  return {loss.item<double>(), Accuracy(logit, batch.labels)};
}

Result<std::vector<double>> DenseLogits(model::DenseNet& dense, const DemoStore& store,
                                        const grid::GridEncoder& encoder, std::span<const LabelledPair> pairs,
                                        int batch_size) {
  torch::NoGradGuard no_grad;
  const GridSpec& spec = encoder.config().spec;
  const double dt = encoder.config().slice_dt_s;
  std::vector<double> logits(pairs.size(), std::numeric_limits<double>::quiet_NaN());
  // One map per (demo, slice), in order of first appearance.
  std::map<std::pair<int, int>, std::size_t> map_of;
  std::vector<std::pair<int, int>> maps;
  std::vector<std::size_t> map_index(pairs.size());
  std::vector<long> cell(pairs.size(), -1);
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const LabelledPair& p = pairs[i];
    const FrenetAgentState centre = model::MaskCentreAt(store.ego_now[static_cast<std::size_t>(p.demo)], p.slice * dt);
    const auto c = model::MaskCellOf(spec, centre, p.ego.s_m, p.ego.d_m);
    if (!c) continue;
    cell[i] = c->first * spec.cols + c->second;
    const auto [it, inserted] = map_of.emplace(std::make_pair(p.demo, p.slice), maps.size());
    if (inserted) maps.emplace_back(p.demo, p.slice);
    map_index[i] = it->second;
  }
  std::vector<std::vector<std::size_t>> pairs_of_map(maps.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    if (cell[i] >= 0) pairs_of_map[map_index[i]].push_back(i);
  }
  const std::size_t per = static_cast<std::size_t>(grid::kNumStateChannels) * encoder.floats_per_channel();
  std::vector<float> buffer;
  for (std::size_t start = 0; start < maps.size(); start += static_cast<std::size_t>(batch_size)) {
    const std::size_t n = std::min<std::size_t>(static_cast<std::size_t>(batch_size), maps.size() - start);
    buffer.resize(n * per);
    std::vector<std::size_t> query;
    std::vector<long> query_map, query_cell;
    std::vector<double> vs, vd;
    for (std::size_t m = 0; m < n; ++m) {
      const auto [demo, slice] = maps[start + m];
      const auto d = static_cast<std::size_t>(demo);
      const FrenetAgentState centre = model::MaskCentreAt(store.ego_now[d], slice * dt);
      CURB_RETURN_IF_ERROR(model::EncodeDenseInput(encoder, centre, store.others[d][static_cast<std::size_t>(slice)],
                                                   store.road(d), buffer.data() + m * per));
      for (std::size_t i : pairs_of_map[start + m]) {
        query.push_back(i);
        query_map.push_back(static_cast<long>(m));
        query_cell.push_back(cell[i]);
        vs.push_back(pairs[i].ego.vs_mps);
        vd.push_back(pairs[i].ego.vd_mps);
      }
    }
    const torch::Tensor features = dense->Features(Grids(buffer, n, grid::kNumStateChannels, encoder));
    const torch::Tensor out =
        dense
            ->LogitsAtCells(features, torch::tensor(query_map, torch::kLong), torch::tensor(query_cell, torch::kLong),
                            model::DenseBinTensorsAt(dense->arch(), vs, vd))
            .contiguous();
    const float* o = out.data_ptr<float>();
    for (std::size_t q = 0; q < query.size(); ++q) logits[query[q]] = o[q];
  }
  return logits;
}

}  // namespace curb::learning
