#include "curb/model/network_config.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace curb::model {
namespace {

// Reads a list of positive integers stored as a YAML sequence of numbers.
void GetIntList(ConfigReader& reader, const std::string& key, std::vector<int>& out, int min, int max) {
  if (!reader.Has(key)) return;
  std::vector<double> values;
  reader.Get(key, values, min, max);
  std::vector<int> ints;
  for (double v : values) {
    if (std::floor(v) != v) {
      reader.Fail(key, "expected integers, got " + std::to_string(v));
      return;
    }
    ints.push_back(static_cast<int>(v));
  }
  if (!values.empty()) out = ints;
}

// The segment of `bins` containing v: lower index and the fraction towards the next centre,
// clamped to the ends.
std::pair<int, double> Segment(const std::vector<double>& bins, double v) {
  const int n = static_cast<int>(bins.size());
  if (n <= 1 || !(v > bins.front())) return {0, 0.0};
  if (v >= bins.back()) return {n - 1, 0.0};
  const int i = static_cast<int>(std::upper_bound(bins.begin(), bins.end(), v) - bins.begin()) - 1;
  return {i, (v - bins[static_cast<std::size_t>(i)]) / (bins[static_cast<std::size_t>(i) + 1] - bins[static_cast<std::size_t>(i)])};
}

Status ValidateBins(const std::vector<double>& bins, const std::string& name) {
  if (bins.empty()) return InvalidArgumentError("dense." + name + ": needs at least one bin");
  for (std::size_t i = 0; i < bins.size(); ++i) {
    if (!std::isfinite(bins[i])) return InvalidArgumentError("dense." + name + ": bins must be finite");
    if (i > 0 && !(bins[i] > bins[i - 1])) {
      return InvalidArgumentError("dense." + name + ": bins must be strictly increasing");
    }
  }
  return Status::Ok();
}

std::string DoubleList(const std::vector<double>& values) {
  std::ostringstream os;
  os.precision(17);
  os << "[";
  for (std::size_t i = 0; i < values.size(); ++i) os << (i ? ", " : "") << values[i];
  os << "]";
  return os.str();
}

std::string IntList(const std::vector<int>& values) {
  std::ostringstream os;
  os << "[";
  for (std::size_t i = 0; i < values.size(); ++i) os << (i ? ", " : "") << values[i];
  os << "]";
  return os.str();
}

}  // namespace

void ReadVaeArchitecture(ConfigReader& reader, VaeArchitecture& arch) {
  reader.Get("in_channels", arch.in_channels, 1, 64);
  reader.Get("rows", arch.rows, 1, 4096);
  reader.Get("cols", arch.cols, 1, 4096);
  reader.Get("patch", arch.patch, 1, 64);
  GetIntList(reader, "channels", arch.channels, 1, 4096);
  reader.Get("latent_dim", arch.latent_dim, 1, 4096);
  reader.Get("score_centre_weight", arch.score_centre_weight, 0.0, 1000.0);
  reader.Get("score_sigma_rows", arch.score_sigma_rows, 0.1, 4096.0);
  reader.Get("score_sigma_cols", arch.score_sigma_cols, 0.1, 4096.0);
}

void ReadClassifierArchitecture(ConfigReader& reader, ClassifierArchitecture& arch) {
  if (reader.Has("hidden")) {
    std::vector<double> values;
    reader.Get("hidden", values, 1, 4096);
    std::vector<int> ints;
    for (double v : values) ints.push_back(static_cast<int>(v));
    arch.hidden = ints;  // an empty list means a linear classifier
  }
}

void ReadDenseArchitecture(ConfigReader& reader, DenseArchitecture& arch) {
  reader.Get("in_channels", arch.in_channels, 1, 64);
  reader.Get("rows", arch.rows, 1, 4096);
  reader.Get("cols", arch.cols, 1, 4096);
  GetIntList(reader, "channels", arch.channels, 1, 4096);
  reader.Get("context_layers", arch.context_layers, 0, 16);
  reader.Get("full_channels", arch.full_channels, 1, 4096);
  reader.Get("vs_bins_mps", arch.vs_bins_mps, -100.0, 100.0);
  reader.Get("vd_bins_mps", arch.vd_bins_mps, -100.0, 100.0);
  reader.Get("bilinear_position", arch.bilinear_position);
}

DenseBinWeights DenseBinsAt(const DenseArchitecture& arch, double vs_mps, double vd_mps) {
  const auto [i, a] = Segment(arch.vs_bins_mps, vs_mps);
  const auto [j, b] = Segment(arch.vd_bins_mps, vd_mps);
  const int nvs = static_cast<int>(arch.vs_bins_mps.size());
  const int nvd = static_cast<int>(arch.vd_bins_mps.size());
  const int i1 = std::min(i + 1, nvs - 1);
  const int j1 = std::min(j + 1, nvd - 1);
  DenseBinWeights w;
  w.channel[0] = i * nvd + j;
  w.channel[1] = i1 * nvd + j;
  w.channel[2] = i * nvd + j1;
  w.channel[3] = i1 * nvd + j1;
  w.weight[0] = (1 - a) * (1 - b);
  w.weight[1] = a * (1 - b);
  w.weight[2] = (1 - a) * b;
  w.weight[3] = a * b;
  return w;
}

Status ValidateVaeArchitecture(const VaeArchitecture& arch) {
  if (arch.in_channels < 1 || arch.rows < 1 || arch.cols < 1 || arch.patch < 1 || arch.latent_dim < 1) {
    return InvalidArgumentError("vae: in_channels, rows, cols, patch and latent_dim must be positive");
  }
  if (arch.channels.empty()) return InvalidArgumentError("vae.channels: needs at least one layer");
  for (int c : arch.channels) {
    if (c < 1) return InvalidArgumentError("vae.channels: every entry must be positive");
  }
  const int factor = arch.patch << (arch.channels.size() - 1);
  if (arch.rows % factor != 0 || arch.cols % factor != 0) {
    return InvalidArgumentError("vae: rows " + std::to_string(arch.rows) + " and cols " + std::to_string(arch.cols) +
                                " must be divisible by patch * 2^(layers-1) = " + std::to_string(factor));
  }
  return Status::Ok();
}

Status ValidateClassifierArchitecture(const ClassifierArchitecture& arch) {
  for (int h : arch.hidden) {
    if (h < 1) return InvalidArgumentError("classifier.hidden: every entry must be positive");
  }
  return Status::Ok();
}

Status ValidateDenseArchitecture(const DenseArchitecture& arch) {
  if (arch.in_channels < 1 || arch.rows < 1 || arch.cols < 1 || arch.context_layers < 0) {
    return InvalidArgumentError("dense: in_channels, rows and cols must be positive");
  }
  if (arch.channels.empty()) return InvalidArgumentError("dense.channels: needs at least one layer");
  // Each layer halves the grid: beyond 16 layers no grid of Curb's limits is left, and 2^layers
  // must fit an int (a model.yaml with 39 layers made `1 << layers` undefined; found by fuzzing).
  if (arch.channels.size() > 16) {
    return InvalidArgumentError("dense.channels: " + std::to_string(arch.channels.size()) + " layers, at most 16");
  }
  if (arch.context_layers > 16) {
    return InvalidArgumentError("dense.context_layers: " + std::to_string(arch.context_layers) + ", at most 16");
  }
  for (int c : arch.channels) {
    if (c < 1) return InvalidArgumentError("dense.channels: every entry must be positive");
  }
  if (arch.full_channels < 1) return InvalidArgumentError("dense.full_channels: must be positive");
  CURB_RETURN_IF_ERROR(ValidateBins(arch.vs_bins_mps, "vs_bins_mps"));
  CURB_RETURN_IF_ERROR(ValidateBins(arch.vd_bins_mps, "vd_bins_mps"));
  const int factor = 1 << arch.channels.size();
  if (arch.rows % factor != 0 || arch.cols % factor != 0) {
    return InvalidArgumentError("dense: rows and cols must be divisible by 2^layers = " + std::to_string(factor));
  }
  return Status::Ok();
}

std::string ToYaml(const VaeArchitecture& a) {
  std::ostringstream os;
  os << "{in_channels: " << a.in_channels << ", rows: " << a.rows << ", cols: " << a.cols << ", patch: " << a.patch
     << ", channels: " << IntList(a.channels) << ", latent_dim: " << a.latent_dim
     << ", score_centre_weight: " << a.score_centre_weight << ", score_sigma_rows: " << a.score_sigma_rows
     << ", score_sigma_cols: " << a.score_sigma_cols << "}";
  return os.str();
}

std::string ToYaml(const ClassifierArchitecture& a) { return "{hidden: " + IntList(a.hidden) + "}"; }

std::string ToYaml(const DenseArchitecture& a) {
  std::ostringstream os;
  os << "{in_channels: " << a.in_channels << ", rows: " << a.rows << ", cols: " << a.cols
     << ", channels: " << IntList(a.channels) << ", context_layers: " << a.context_layers
     << ", full_channels: " << a.full_channels << ", vs_bins_mps: " << DoubleList(a.vs_bins_mps)
     << ", vd_bins_mps: " << DoubleList(a.vd_bins_mps) << (a.bilinear_position ? ", bilinear_position: true" : "")
     << "}";
  return os.str();
}

}  // namespace curb::model
