#include "curb/model/network_config.hpp"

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
  for (int c : arch.channels) {
    if (c < 1) return InvalidArgumentError("dense.channels: every entry must be positive");
  }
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
     << ", channels: " << IntList(a.channels) << ", context_layers: " << a.context_layers << "}";
  return os.str();
}

}  // namespace curb::model
