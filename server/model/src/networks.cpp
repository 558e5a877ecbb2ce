#include "curb/model/networks.hpp"

#include "curb/core/atomic_file.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace curb::model {

namespace nn = torch::nn;

ConvVaeImpl::ConvVaeImpl(const VaeArchitecture& arch) : arch_(arch) {
  const auto& ch = arch.channels;
  nn::Sequential enc;
  enc->push_back(nn::Conv2d(nn::Conv2dOptions(arch.in_channels, ch[0], arch.patch).stride(arch.patch)));
  enc->push_back(nn::ReLU());
  for (std::size_t i = 1; i < ch.size(); ++i) {
    enc->push_back(nn::Conv2d(nn::Conv2dOptions(ch[i - 1], ch[i], 3).stride(2).padding(1)));
    enc->push_back(nn::ReLU());
  }
  const int factor = arch.patch << (ch.size() - 1);
  coarse_rows_ = arch.rows / factor;
  coarse_cols_ = arch.cols / factor;
  const int flat = ch.back() * coarse_rows_ * coarse_cols_;
  encoder_ = register_module("encoder", enc);
  to_latent_ = register_module("to_latent", nn::Linear(flat, 2 * arch.latent_dim));
  from_latent_ = register_module("from_latent", nn::Linear(arch.latent_dim, flat));
  nn::Sequential dec;
  for (std::size_t i = ch.size() - 1; i >= 1; --i) {
    dec->push_back(nn::ConvTranspose2d(nn::ConvTranspose2dOptions(ch[i], ch[i - 1], 4).stride(2).padding(1)));
    dec->push_back(nn::ReLU());
  }
  dec->push_back(nn::ConvTranspose2d(nn::ConvTranspose2dOptions(ch[0], arch.in_channels, arch.patch).stride(arch.patch)));
  decoder_ = register_module("decoder", dec);
  if (arch.score_centre_weight > 0.0) {
    const torch::Tensor r = torch::arange(arch.rows, torch::kFloat).sub(arch.rows / 2.0 - 0.5).view({-1, 1});
    const torch::Tensor c = torch::arange(arch.cols, torch::kFloat).sub(arch.cols / 2.0 - 0.5).view({1, -1});
    const torch::Tensor bump = torch::exp(-(r.pow(2) / (2 * arch.score_sigma_rows * arch.score_sigma_rows) +
                                            c.pow(2) / (2 * arch.score_sigma_cols * arch.score_sigma_cols)));
    const torch::Tensor w = 1.0 + arch.score_centre_weight * bump;
    score_weight_ = (w / w.mean()).view({1, 1, arch.rows, arch.cols});
  }
}

torch::Tensor ConvVaeImpl::Rmse(const torch::Tensor& x, const torch::Tensor& reconstruction) const {
  if (!score_weight_.defined()) return ReconstructionRmse(x, reconstruction);
  return ((x - reconstruction).pow(2) * score_weight_).flatten(1).mean(1).sqrt();
}

LatentGaussian ConvVaeImpl::Encode(const torch::Tensor& x) {
  const torch::Tensor h = to_latent_->forward(encoder_->forward(x).flatten(1));
  return {h.narrow(1, 0, arch_.latent_dim), h.narrow(1, arch_.latent_dim, arch_.latent_dim)};
}

torch::Tensor ConvVaeImpl::Decode(const torch::Tensor& z) {
  const torch::Tensor h = torch::relu(from_latent_->forward(z))
                              .view({z.size(0), arch_.channels.back(), coarse_rows_, coarse_cols_});
  return decoder_->forward(h);
}

torch::Tensor ConvVaeImpl::Sample(const LatentGaussian& q) {
  return q.mean + torch::exp(0.5 * q.log_var) * torch::randn_like(q.mean);
}

torch::Tensor KlToStandardNormal(const LatentGaussian& q) {
  return 0.5 * (q.mean.pow(2) + q.log_var.exp() - 1.0 - q.log_var).sum(1);
}

torch::Tensor ReconstructionRmse(const torch::Tensor& x, const torch::Tensor& reconstruction) {
  return (x - reconstruction).pow(2).flatten(1).mean(1).sqrt();
}

torch::Tensor OodScore(ConvVae& vae, const torch::Tensor& x) {
  return vae->Rmse(x, vae->Decode(vae->Encode(x).mean));
}

ConstraintNetImpl::ConstraintNetImpl(const VaeArchitecture& vae, const ClassifierArchitecture& classifier) {
  vae_ = register_module("vae", ConvVae(vae));
  nn::Sequential head;
  int width = vae.latent_dim;
  for (int h : classifier.hidden) {
    head->push_back(nn::Linear(width, h));
    head->push_back(nn::ReLU());
    width = h;
  }
  head->push_back(nn::Linear(width, 1));
  classifier_ = register_module("classifier", head);
}

torch::Tensor ConstraintNetImpl::ClassifyLatent(const torch::Tensor& latent_mean) {
  return classifier_->forward(latent_mean).squeeze(1);
}

torch::Tensor ConstraintNetImpl::FreeLogit(const torch::Tensor& x) { return ClassifyLatent(vae_->Encode(x).mean); }

void ConstraintNetImpl::InitialiseFrom(ConvVae& trained) {
  torch::NoGradGuard no_grad;
  auto dst = vae_->named_parameters(true);
  for (const auto& p : trained->named_parameters(true)) dst[p.key()].copy_(p.value());
}

DenseBinTensors DenseBinTensorsAt(const DenseArchitecture& arch, const std::vector<double>& vs_mps,
                                  const std::vector<double>& vd_mps) {
  const auto n = static_cast<long>(vs_mps.size());
  torch::Tensor channels = torch::empty({n, 4}, torch::kLong);
  torch::Tensor weights = torch::empty({n, 4}, torch::kFloat);
  auto* c = channels.data_ptr<std::int64_t>();
  auto* w = weights.data_ptr<float>();
  for (long i = 0; i < n; ++i) {
    const DenseBinWeights b = DenseBinsAt(arch, vs_mps[static_cast<std::size_t>(i)], vd_mps[static_cast<std::size_t>(i)]);
    for (int j = 0; j < 4; ++j) {
      c[i * 4 + j] = b.channel[j];
      w[i * 4 + j] = static_cast<float>(b.weight[j]);
    }
  }
  return {channels, weights};
}

DenseNetImpl::DenseNetImpl(const DenseArchitecture& arch) : arch_(arch) {
  const auto& ch = arch.channels;
  down_ = register_module("down", nn::ModuleList());
  int prev = arch.in_channels;
  for (int c : ch) {
    down_->push_back(nn::Conv2d(nn::Conv2dOptions(prev, c, 4).stride(2).padding(1)));
    prev = c;
  }
  context_ = register_module("context", nn::ModuleList());
  for (int j = 0; j < arch.context_layers; ++j) {
    const int dil = 1 << (j + 1);
    context_->push_back(nn::Conv2d(
        nn::Conv2dOptions(ch.back(), ch.back(), 3).padding({1, dil}).dilation({1, dil})));
  }
  up_ = register_module("up", nn::ModuleList());
  for (std::size_t i = ch.size() - 1; i >= 1; --i) {
    up_->push_back(nn::ConvTranspose2d(nn::ConvTranspose2dOptions(ch[i], ch[i - 1], 4).stride(2).padding(1)));
  }
  to_full_ = register_module(
      "to_full", nn::ConvTranspose2d(nn::ConvTranspose2dOptions(ch[0], arch.full_channels, 4).stride(2).padding(1)));
  head_ = register_module(
      "head", nn::Conv2d(nn::Conv2dOptions(arch.full_channels + arch.in_channels, arch.num_bins(), 3).padding(1)));
}

torch::Tensor DenseNetImpl::Features(const torch::Tensor& x) {
  std::vector<torch::Tensor> skips;
  torch::Tensor h = x;
  for (const auto& m : *down_) {
    h = torch::relu(m->as<nn::Conv2d>()->forward(h));
    skips.push_back(h);
  }
  for (const auto& m : *context_) h = torch::relu(h + m->as<nn::Conv2d>()->forward(h));
  std::size_t level = skips.size() - 1;
  for (const auto& m : *up_) {
    --level;
    h = torch::relu(m->as<nn::ConvTranspose2d>()->forward(h)) + skips[level];
  }
  h = torch::relu(to_full_->forward(h));
  return torch::cat({h, x}, 1);
}

namespace {

// The features with the convolution's zero padding, one row per padded cell: [N * (H + 2) * (W + 2), F].
torch::Tensor PaddedCellRows(const torch::Tensor& features) {
  return torch::constant_pad_nd(features, {1, 1, 1, 1}, 0.0).permute({0, 2, 3, 1}).reshape({-1, features.size(1)});
}

// The 3x3 neighbourhood of every query cell, gathered from PaddedCellRows of features of
// `rows` x `cols` maps and laid out as the head's weights [bins, F, 3, 3] flattened: [P, F * 9].
torch::Tensor PatchesOfPadded(const torch::Tensor& padded, long rows, long cols, const torch::Tensor& map,
                              const torch::Tensor& cells) {
  const long f = padded.size(1);
  const long prow = rows + 2, pcol = cols + 2;
  const torch::Tensor r = torch::div(cells, cols, "floor");
  const torch::Tensor c = cells - r * cols;
  const torch::Tensor base = map * (prow * pcol) + r * pcol + c;  // top-left of the 3x3 window
  const torch::Tensor offsets =
      torch::tensor({0L, 1L, 2L, pcol, pcol + 1, pcol + 2, 2 * pcol, 2 * pcol + 1, 2 * pcol + 2}, torch::kLong);
  const torch::Tensor index = (base.view({-1, 1}) + offsets.view({1, -1})).flatten();
  return padded.index_select(0, index).view({-1, 9, f}).permute({0, 2, 1}).reshape({-1, f * 9});
}

}  // namespace

torch::Tensor DenseNetImpl::Patches(const torch::Tensor& features, const torch::Tensor& map,
                                    const torch::Tensor& cells) const {
  return PatchesOfPadded(PaddedCellRows(features), features.size(2), features.size(3), map, cells);
}

torch::Tensor DenseNetImpl::HeadAtCells(const torch::Tensor& features, const torch::Tensor& map,
                                        const torch::Tensor& cells) {
  return torch::addmm(head_->bias, Patches(features, map, cells),
                      head_->weight.view({head_->weight.size(0), -1}).t());
}

torch::Tensor DenseNetImpl::LogitsAtCells(const torch::Tensor& features, const torch::Tensor& map,
                                          const torch::Tensor& cells, const DenseBinTensors& bins) {
  return HeadOfPatches(Patches(features, map, cells), bins);
}

torch::Tensor DenseNetImpl::HeadOfPatches(const torch::Tensor& patches, const DenseBinTensors& bins) const {
  // Only the (up to) four bins of each query: their head weights blended by the interpolation
  // weights, then one dot product per query (the same sum as interpolating the four logits).
  const long p = patches.size(0), k = patches.size(1);
  const torch::Tensor ch = bins.channels.flatten();
  const torch::Tensor w = head_->weight.view({head_->weight.size(0), -1}).index_select(0, ch).view({p, 4, k});
  const torch::Tensor mixed = (w * bins.weights.unsqueeze(2)).sum(1);
  const torch::Tensor bias = (head_->bias.index_select(0, ch).view({p, 4}) * bins.weights).sum(1);
  return (mixed * patches).sum(1) + bias;
}

torch::Tensor DenseNetImpl::LogitsAtPoints(const torch::Tensor& features, const torch::Tensor& map,
                                           const torch::Tensor& rows_f, const torch::Tensor& cols_f,
                                           const DenseBinTensors& bins) {
  // The head is linear: interpolating the four cells' logits equals the head of the blended
  // 3x3 neighbourhoods.
  const long rows = features.size(2), cols = features.size(3);
  const torch::Tensor r = rows_f.to(torch::kFloat) - 0.5;
  const torch::Tensor c = cols_f.to(torch::kFloat) - 0.5;
  const torch::Tensor r0 = r.floor(), c0 = c.floor();
  const torch::Tensor fr = (r - r0).unsqueeze(1), fc = (c - c0).unsqueeze(1);
  const torch::Tensor r0i = r0.to(torch::kLong).clamp(0, rows - 1), r1i = (r0 + 1).to(torch::kLong).clamp(0, rows - 1);
  const torch::Tensor c0i = c0.to(torch::kLong).clamp(0, cols - 1), c1i = (c0 + 1).to(torch::kLong).clamp(0, cols - 1);
  // One padded copy of the features for the four corners (not one each).
  const torch::Tensor padded = PaddedCellRows(features);
  const auto corner = [&](const torch::Tensor& cells) { return PatchesOfPadded(padded, rows, cols, map, cells); };
  const torch::Tensor patches = corner(r0i * cols + c0i) * ((1 - fr) * (1 - fc)) +
                                corner(r0i * cols + c1i) * ((1 - fr) * fc) +
                                corner(r1i * cols + c0i) * (fr * (1 - fc)) + corner(r1i * cols + c1i) * (fr * fc);
  return HeadOfPatches(patches, bins);
}

torch::Tensor DenseNetImpl::HeadMaps(const torch::Tensor& features) { return head_->forward(features); }

torch::Tensor DenseNetImpl::MapsAt(const torch::Tensor& features, double vs_mps, double vd_mps) {
  const DenseBinWeights b = DenseBinsAt(arch_, vs_mps, vd_mps);
  torch::Tensor weight = torch::zeros_like(head_->weight[0]);  // [F, 3, 3]
  torch::Tensor bias = torch::zeros_like(head_->bias[0]);
  for (int j = 0; j < 4; ++j) {
    if (b.weight[j] == 0.0) continue;
    weight = weight + b.weight[j] * head_->weight[b.channel[j]];
    bias = bias + b.weight[j] * head_->bias[b.channel[j]];
  }
  // The one-output 3x3 convolution as a 1x1 convolution to the 9 taps and a shifted sum
  // (oneDNN's 3x3 convolution with a single output channel is several times slower).
  const long n = features.size(0), rows = features.size(2), cols = features.size(3);
  const torch::Tensor taps = weight.permute({1, 2, 0}).reshape({9, -1, 1, 1});
  const torch::Tensor projected = torch::constant_pad_nd(torch::conv2d(features, taps), {1, 1, 1, 1}, 0.0);
  torch::Tensor out = bias.expand({n, rows, cols}).clone();
  for (int ky = 0; ky < 3; ++ky) {
    for (int kx = 0; kx < 3; ++kx) out.add_(projected.select(1, ky * 3 + kx).narrow(1, ky, rows).narrow(2, kx, cols));
  }
  return out;
}

torch::Tensor DenseNetImpl::forward(const torch::Tensor& x) { return HeadMaps(Features(x)); }

Result<std::shared_ptr<LearnedModel>> CreateModel(const ModelMetadata& metadata) {
  CURB_RETURN_IF_ERROR(ValidateVaeArchitecture(metadata.vae));
  CURB_RETURN_IF_ERROR(ValidateClassifierArchitecture(metadata.classifier));
  CURB_RETURN_IF_ERROR(ValidateDenseArchitecture(metadata.dense));
  if (metadata.distilled) CURB_RETURN_IF_ERROR(ValidateDenseArchitecture(*metadata.distilled));
  auto model = std::make_shared<LearnedModel>();
  model->metadata = metadata;
  try {
    model->density = ConvVae(metadata.vae);
    model->constraint = ConstraintNet(metadata.vae, metadata.classifier);
    model->dense = DenseNet(metadata.dense);
    if (metadata.distilled) model->distilled = DenseNet(*metadata.distilled);
  } catch (const c10::Error& e) {
    return InternalError(std::string("cannot build the networks: ") + e.what_without_backtrace());
  }
  model->density->eval();
  model->constraint->eval();
  model->dense->eval();
  if (model->distilled) model->distilled->eval();
  return model;
}

// Written to a temporary file and renamed into place (curb/core/atomic_file.hpp).
Status SaveModule(torch::nn::Module& module, const std::string& path) {
  return ReplaceFileAtomically(path, [&](const std::string& tmp) -> Status {
    try {
      torch::serialize::OutputArchive archive;
      module.save(archive);
      archive.save_to(tmp);
    } catch (const c10::Error& e) {
      return DataLossError(path + ": cannot save weights: " + e.what_without_backtrace());
    }
    return Status::Ok();
  });
}

Status LoadModule(torch::nn::Module& module, const std::string& path) {
  if (!std::filesystem::exists(path)) return DataLossError(path + ": weight file missing");
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    module.load(archive);
  } catch (const c10::Error& e) {
    std::string what = e.what_without_backtrace();
    if (const auto nl = what.find('\n'); nl != std::string::npos) what = what.substr(0, nl);
    return DataLossError(path + ": corrupt or mismatched weight file: " + what);
  } catch (const std::exception& e) {
    return DataLossError(path + ": corrupt weight file: " + e.what());
  }
  return Status::Ok();
}

namespace {

bool IsModelFile(const std::filesystem::path& name) {
  return name == kVaeWeightsFile || name == kConstraintWeightsFile || name == kDenseWeightsFile ||
         name == kDistilledWeightsFile || name == kMetadataFile;
}

// Mirrors everything of `from` except its model files into `to` (an empty directory) with hard
// links (a copy where the file system refuses one).
Status LinkOtherEntries(const std::filesystem::path& from, const std::filesystem::path& to) {
  namespace fs = std::filesystem;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(from, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    const fs::path rel = fs::relative(it->path(), from, ec);
    if (ec) break;
    if (it.depth() == 0 && IsModelFile(rel)) continue;
    const fs::path dest = to / rel;
    if (it->is_directory(ec)) {
      fs::create_directories(dest, ec);
    } else if (it->is_regular_file(ec)) {
      fs::create_hard_link(it->path(), dest, ec);
      if (ec) fs::copy_file(it->path(), dest, ec);
    }
    if (ec) return DataLossError(dest.string() + ": cannot stage the model directory: " + ec.message());
  }
  if (ec) return DataLossError(from.string() + ": cannot read the model directory: " + ec.message());
  return Status::Ok();
}

}  // namespace

Status SaveModelDirectory(const std::string& dir, LearnedModel& model) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path target = fs::absolute(fs::path(dir), ec).lexically_normal();
  if (target.has_filename() == false) target = target.parent_path();
  const fs::path parent = target.parent_path();
  fs::create_directories(parent, ec);
  if (ec) return DataLossError(parent.string() + ": cannot create the model directory's parent: " + ec.message());
  // Leftovers of writers that were killed before their swap.
  const std::string prefix = "." + target.filename().string() + ".staging-";
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    if (entry.path().filename().string().rfind(prefix, 0) == 0) fs::remove_all(entry.path(), ec);
  }
  const fs::path staging = parent / (prefix + std::to_string(getpid()));
  fs::remove_all(staging, ec);
  fs::create_directory(staging, ec);
  if (ec) return DataLossError(staging.string() + ": cannot create the staging directory: " + ec.message());
  const bool replacing = fs::is_directory(target, ec);
  if (replacing) CURB_RETURN_IF_ERROR(LinkOtherEntries(target, staging));
  if (model.distilled.is_empty() != !model.metadata.distilled) {
    return InternalError(target.string() + ": the distilled network and its architecture in the metadata disagree");
  }
  std::vector<std::pair<const char*, nn::Module*>> files = {{kVaeWeightsFile, model.density.get()},
                                                            {kConstraintWeightsFile, model.constraint.get()},
                                                            {kDenseWeightsFile, model.dense.get()}};
  if (model.distilled) files.emplace_back(kDistilledWeightsFile, model.distilled.get());
  model.metadata.weight_checksums.clear();
  for (const auto& [name, module] : files) {
    const std::string path = (staging / name).string();
    CURB_RETURN_IF_ERROR(SaveModule(*module, path));
    CURB_ASSIGN_OR_RETURN(DataFileFingerprint fp, FingerprintFile(path));
    model.metadata.weight_checksums[name] = fp.hash;
  }
  CURB_RETURN_IF_ERROR(WriteModelMetadata(staging.string(), model.metadata));
  if (replacing) {
    if (renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) != 0) {
      return DataLossError(target.string() + ": cannot swap in the new model (renameat2): " + std::strerror(errno));
    }
    fs::remove_all(staging, ec);  // now the old model
  } else if (std::rename(staging.c_str(), target.c_str()) != 0) {
    return DataLossError(target.string() + ": cannot move the new model into place: " + std::strerror(errno));
  }
  if (const int fd = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
  return Status::Ok();
}

Result<std::shared_ptr<LearnedModel>> LoadModelDirectory(const std::string& dir, const ExpectedInputs& expected) {
  CURB_ASSIGN_OR_RETURN(ModelMetadata md, ReadModelMetadata(dir));
  CURB_RETURN_IF_ERROR(CheckCompatible(md, expected).WithContext(dir));
  for (const char* f : {kVaeWeightsFile, kConstraintWeightsFile, kDenseWeightsFile}) {
    if (md.weight_checksums.count(f) == 0) {
      return DataLossError(dir + ": model.yaml lists no checksum for " + std::string(f));
    }
  }
  if (md.distilled.has_value() != (md.weight_checksums.count(kDistilledWeightsFile) == 1)) {
    return DataLossError(dir + ": model.yaml " +
                         (md.distilled ? std::string("has a distilled architecture but no checksum for ")
                                       : std::string("has no distilled architecture but a checksum for ")) +
                         kDistilledWeightsFile);
  }
  CURB_RETURN_IF_ERROR(VerifyWeightChecksums(dir, md));
  CURB_ASSIGN_OR_RETURN(std::shared_ptr<LearnedModel> model, CreateModel(md));
  const std::filesystem::path d(dir);
  CURB_RETURN_IF_ERROR(LoadModule(*model->density, (d / kVaeWeightsFile).string()));
  CURB_RETURN_IF_ERROR(LoadModule(*model->constraint, (d / kConstraintWeightsFile).string()));
  CURB_RETURN_IF_ERROR(LoadModule(*model->dense, (d / kDenseWeightsFile).string()));
  if (model->distilled) CURB_RETURN_IF_ERROR(LoadModule(*model->distilled, (d / kDistilledWeightsFile).string()));
  model->density->eval();
  model->constraint->eval();
  model->dense->eval();
  if (model->distilled) model->distilled->eval();
  return model;
}

void ConfigureTorchThreads(int threads) {
  if (at::get_num_threads() != threads) torch::set_num_threads(threads);
}

bool SetBlasThreads(int threads) {
  using SetThreads = void (*)(int);
  auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (set == nullptr) return false;
  set(threads);
  return true;
}

}  // namespace curb::model
