#include "curb/model/model_metadata.hpp"

#include "curb/core/atomic_file.hpp"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "curb/grid/grid_encoder.hpp"

namespace curb::model {
namespace {

constexpr std::uint64_t kFnvOffset = 1469598103934665603ULL;
constexpr std::uint64_t kFnvPrime = 1099511628211ULL;

std::string Hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::uint64_t FnvUpdate(std::uint64_t h, const char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= kFnvPrime;
  }
  return h;
}

std::string NowUtc() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

// Strict reading of model.yaml: every accessor records the first error with the key path.
class Reader {
 public:
  Reader(const YAML::Node& root, std::string origin) : root_(root), origin_(std::move(origin)) {}

  YAML::Node Node(const std::string& key, bool required = true) {
    const YAML::Node n = root_[key];
    if (!n && required) Fail(key, "missing required key");
    return n;
  }
  template <typename T>
  void Scalar(const std::string& key, T& out, bool required = true) {
    const YAML::Node n = Node(key, required);
    if (!n) return;
    try {
      out = n.as<T>();
    } catch (const YAML::Exception&) {
      Fail(key, "malformed value");
    }
  }
  void Fail(const std::string& key, const std::string& what) {
    if (status_.ok()) status_ = InvalidArgumentError(origin_ + ": " + key + ": " + what);
  }
  Status status() const { return status_; }
  const std::string& origin() const { return origin_; }

 private:
  YAML::Node root_;
  std::string origin_;
  Status status_;
};

template <typename Arch>
void ReadArch(Reader& r, const std::string& key, Arch& arch, void (*read)(ConfigReader&, Arch&),
              Status (*validate)(const Arch&)) {
  const YAML::Node n = r.Node(key);
  if (!n) return;
  if (!n.IsMap()) {
    r.Fail(key, "expected a mapping");
    return;
  }
  auto reader = ConfigReader::FromString(YAML::Dump(n), r.origin() + ": " + key);
  if (!reader.ok()) {
    r.Fail(key, reader.status().message());
    return;
  }
  read(*reader, arch);
  const Status st = reader->Finish();
  if (!st.ok()) {
    r.Fail(key, st.message());
    return;
  }
  const Status valid = validate(arch);
  if (!valid.ok()) r.Fail(key, valid.message());
}

void ReadDoubleMap(Reader& r, const YAML::Node& root, const std::string& key, std::map<std::string, double>& out) {
  const YAML::Node n = root[key];
  if (!n) return;
  if (!n.IsMap()) {
    r.Fail(key, "expected a mapping");
    return;
  }
  for (const auto& kv : n) {
    try {
      const double v = kv.second.as<double>();
      if (!std::isfinite(v)) r.Fail(key + "." + kv.first.as<std::string>(), "not finite");
      out[kv.first.as<std::string>()] = v;
    } catch (const YAML::Exception&) {
      r.Fail(key, "malformed entry");
    }
  }
}

// A list of data files as YAML: one flow map {name, hash, size_bytes} per file.
void EmitDataFiles(YAML::Emitter& out, const std::vector<DataFileFingerprint>& files) {
  out << YAML::BeginSeq;
  for (const auto& f : files) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << f.name << YAML::Key << "hash"
        << YAML::Value << f.hash << YAML::Key << "size_bytes" << YAML::Value << f.size_bytes << YAML::EndMap;
  }
  out << YAML::EndSeq;
}

// The inverse; throws YAML::Exception on another shape.
std::vector<DataFileFingerprint> ParseDataFiles(const YAML::Node& node) {
  if (!node.IsSequence()) throw YAML::Exception(YAML::Mark::null_mark(), "data_files: not a list");
  std::vector<DataFileFingerprint> files;
  for (const auto& f : node) {
    files.push_back({f["name"].as<std::string>(), f["hash"].as<std::string>(), f["size_bytes"].as<std::uint64_t>()});
  }
  return files;
}

}  // namespace

Result<DataFileFingerprint> FingerprintFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError(path + ": cannot open file to fingerprint");
  std::uint64_t h = kFnvOffset;
  std::uint64_t size = 0;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof(buf));
    const std::streamsize n = in.gcount();
    if (n <= 0) break;
    h = FnvUpdate(h, buf, static_cast<std::size_t>(n));
    size += static_cast<std::uint64_t>(n);
  }
  if (in.bad()) return DataLossError(path + ": read error while fingerprinting");
  DataFileFingerprint fp;
  fp.name = std::filesystem::path(path).filename().string();
  fp.hash = Hex64(h);
  fp.size_bytes = size;
  return fp;
}

Result<std::pair<std::string, std::vector<DataFileFingerprint>>> FingerprintFiles(
    const std::vector<std::string>& paths) {
  std::vector<DataFileFingerprint> files;
  std::uint64_t h = kFnvOffset;
  for (const auto& p : paths) {
    CURB_ASSIGN_OR_RETURN(DataFileFingerprint fp, FingerprintFile(p));
    h = FnvUpdate(h, fp.hash.data(), fp.hash.size());
    files.push_back(std::move(fp));
  }
  return std::make_pair(Hex64(h), std::move(files));
}

Status WriteModelMetadata(const std::string& dir, const ModelMetadata& md) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "format_version" << YAML::Value << md.format_version;
  out << YAML::Key << "grid" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "rows" << YAML::Value
      << md.grid.rows << YAML::Key << "cols" << YAML::Value << md.grid.cols << YAML::Key << "resolution_m"
      << YAML::Value << md.grid.resolution_m << YAML::EndMap;
  out << YAML::Key << "channels" << YAML::Value << YAML::Flow << md.channels;
  out << YAML::Key << "normalisation" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : md.normalisation) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap;
  out << YAML::Key << "horizon_s" << YAML::Value << md.horizon_s;
  out << YAML::Key << "slice_dt_s" << YAML::Value << md.slice_dt_s;
  out << YAML::Key << "vae" << YAML::Value << YAML::Load(ToYaml(md.vae));
  out << YAML::Key << "classifier" << YAML::Value << YAML::Load(ToYaml(md.classifier));
  out << YAML::Key << "dense" << YAML::Value << YAML::Load(ToYaml(md.dense));
  out << YAML::Key << "thresholds" << YAML::Value << YAML::BeginMap << YAML::Key << "ood_score" << YAML::Value
      << md.ood_threshold << YAML::Key << "ood_quantile" << YAML::Value << md.ood_quantile << YAML::Key
      << "free_logit" << YAML::Value << md.free_logit_threshold << YAML::Key << "dense_free_logit" << YAML::Value
      << md.dense_free_logit_threshold << YAML::Key << "fallback_free_logit" << YAML::Value
      << md.fallback_free_logit_threshold << YAML::Key << "dense_fallback_free_logit" << YAML::Value
      << md.dense_fallback_free_logit_threshold << YAML::EndMap;
  out << YAML::Key << "data_fingerprint" << YAML::Value << md.data_fingerprint;
  out << YAML::Key << "data_files" << YAML::Value;
  EmitDataFiles(out, md.data_files);
  out << YAML::Key << "source_revision" << YAML::Value << md.source_revision;
  out << YAML::Key << "created_utc" << YAML::Value << (md.created_utc.empty() ? NowUtc() : md.created_utc);
  out << YAML::Key << "weight_checksums" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : md.weight_checksums) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap;
  out << YAML::Key << "reports" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : md.reports) out << YAML::Key << k << YAML::Value << v;
  out << YAML::EndMap;
  if (md.recalibration) {
    const RecalibrationRecord& c = *md.recalibration;
    out << YAML::Key << "recalibration" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "data_fingerprint" << YAML::Value << c.data_fingerprint;
    out << YAML::Key << "data_files" << YAML::Value;
    EmitDataFiles(out, c.data_files);
    out << YAML::Key << "consistent_only" << YAML::Value << c.consistent_only;
    out << YAML::Key << "demos" << YAML::Value << c.demos;
    out << YAML::Key << "source_revision" << YAML::Value << c.source_revision;
    out << YAML::Key << "created_utc" << YAML::Value << (c.created_utc.empty() ? NowUtc() : c.created_utc);
    out << YAML::EndMap;
  }
  out << YAML::Key << "training_config" << YAML::Value << YAML::Literal << md.training_config;
  out << YAML::EndMap;
  if (!out.good()) return InternalError("model.yaml: emitter error: " + out.GetLastError());

  const std::filesystem::path path = std::filesystem::path(dir) / kMetadataFile;
  return WriteFileAtomically(path.string(),
                             std::string("# Curb model directory metadata (see "
                                         "server/model/include/curb/model/model_metadata.hpp)\n") +
                                 out.c_str() + "\n");
}

Result<ModelMetadata> ReadModelMetadata(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / kMetadataFile).string();
  if (!std::filesystem::exists(path)) return NotFoundError(path + ": model metadata not found");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return DataLossError(path + ": corrupt model metadata (YAML error at line " + std::to_string(e.mark.line + 1) +
                         ": " + e.msg + ")");
  }
  if (!root.IsMap()) return DataLossError(path + ": corrupt model metadata (not a YAML mapping)");
  Reader r(root, path);
  ModelMetadata md;
  md.format_version = -1;
  r.Scalar("format_version", md.format_version);
  if (!r.status().ok()) return r.status();
  if (md.format_version != kModelFormatVersion) {
    return FailedPreconditionError(path + ": format_version " + std::to_string(md.format_version) +
                                   " is not supported (this build reads version " +
                                   std::to_string(kModelFormatVersion) + ")" +
                                   (md.format_version < kModelFormatVersion
                                        ? "; it was written by an older Curb: retrain it with `curb train`"
                                        : "; it was written by a newer Curb"));
  }
  static const std::vector<std::string> kKnown = {
      "format_version", "grid",      "channels",        "normalisation", "horizon_s",        "slice_dt_s",
      "vae",            "classifier", "dense",          "thresholds",    "data_fingerprint", "data_files",
      "source_revision", "created_utc", "weight_checksums", "reports",   "training_config",
      "recalibration"};
  for (const auto& kv : root) {
    // A mapping or list as a key has no string: as<std::string>() would throw.
    if (!kv.first.IsScalar()) {
      r.Fail("(line " + std::to_string(kv.first.Mark().line + 1) + ")", "a key must be a plain scalar");
      continue;
    }
    const std::string key = kv.first.Scalar();
    if (std::find(kKnown.begin(), kKnown.end(), key) == kKnown.end()) r.Fail(key, "unknown key");
  }
  if (const YAML::Node g = r.Node("grid")) {
    try {
      md.grid.rows = g["rows"].as<int>();
      md.grid.cols = g["cols"].as<int>();
      md.grid.resolution_m = g["resolution_m"].as<double>();
    } catch (const YAML::Exception&) {
      r.Fail("grid", "expected {rows, cols, resolution_m}");
    }
  }
  r.Scalar("channels", md.channels);
  ReadDoubleMap(r, root, "normalisation", md.normalisation);
  r.Scalar("horizon_s", md.horizon_s);
  r.Scalar("slice_dt_s", md.slice_dt_s);
  ReadArch(r, "vae", md.vae, &ReadVaeArchitecture, &ValidateVaeArchitecture);
  ReadArch(r, "classifier", md.classifier, &ReadClassifierArchitecture, &ValidateClassifierArchitecture);
  ReadArch(r, "dense", md.dense, &ReadDenseArchitecture, &ValidateDenseArchitecture);
  if (const YAML::Node t = r.Node("thresholds")) {
    try {
      md.ood_threshold = t["ood_score"].as<double>();
      md.ood_quantile = t["ood_quantile"].as<double>();
      md.free_logit_threshold = t["free_logit"].as<double>();
      md.dense_free_logit_threshold = t["dense_free_logit"].as<double>();
      md.fallback_free_logit_threshold = t["fallback_free_logit"].as<double>();
      md.dense_fallback_free_logit_threshold = t["dense_fallback_free_logit"].as<double>();
    } catch (const YAML::Exception&) {
      r.Fail("thresholds",
             "expected {ood_score, ood_quantile, free_logit, dense_free_logit, fallback_free_logit, "
             "dense_fallback_free_logit}");
    }
    if (!std::isfinite(md.ood_threshold) || md.ood_threshold <= 0.0) {
      r.Fail("thresholds.ood_score", "must be a positive finite number");
    }
    const auto check_pair = [&](const char* strict_key, double strict, const char* fallback_key, double fallback) {
      if (!std::isfinite(strict)) r.Fail(std::string("thresholds.") + strict_key, "must be finite");
      if (!std::isfinite(fallback) || fallback > strict) {
        r.Fail(std::string("thresholds.") + fallback_key,
               std::string("must be finite and at most ") + strict_key + " (" + std::to_string(strict) + ")");
      }
    };
    check_pair("free_logit", md.free_logit_threshold, "fallback_free_logit", md.fallback_free_logit_threshold);
    check_pair("dense_free_logit", md.dense_free_logit_threshold, "dense_fallback_free_logit",
               md.dense_fallback_free_logit_threshold);
  }
  r.Scalar("data_fingerprint", md.data_fingerprint);
  if (const YAML::Node files = r.Node("data_files")) {
    try {
      md.data_files = ParseDataFiles(files);
    } catch (const YAML::Exception&) {
      r.Fail("data_files", "expected a list of {name, hash, size_bytes}");
    }
  }
  if (root["recalibration"]) {
    const YAML::Node c = root["recalibration"];
    RecalibrationRecord rec;
    try {
      if (!c.IsMap() || c.size() != 6) throw YAML::Exception(YAML::Mark::null_mark(), "shape");
      rec.data_fingerprint = c["data_fingerprint"].as<std::string>();
      rec.data_files = ParseDataFiles(c["data_files"]);
      rec.consistent_only = c["consistent_only"].as<bool>();
      rec.demos = c["demos"].as<int>();
      rec.source_revision = c["source_revision"].as<std::string>();
      rec.created_utc = c["created_utc"].as<std::string>();
      md.recalibration = rec;
    } catch (const YAML::Exception&) {
      r.Fail("recalibration", "expected {data_fingerprint, data_files, consistent_only, demos, source_revision, "
                              "created_utc}");
    }
  }
  r.Scalar("source_revision", md.source_revision);
  r.Scalar("created_utc", md.created_utc, false);
  if (const YAML::Node w = r.Node("weight_checksums")) {
    try {
      for (const auto& kv : w) {
        // Only the three weight files: any other name would be opened by VerifyWeightChecksums
        // (e.g. /dev/zero, which never ends, or a path outside the model directory).
        const std::string file = kv.first.as<std::string>();
        if (file != kVaeWeightsFile && file != kConstraintWeightsFile && file != kDenseWeightsFile) {
          r.Fail("weight_checksums", "unknown weight file '" + file.substr(0, 64) + "' (expected vae.pt, g.pt, dense.pt)");
        }
        md.weight_checksums[file] = kv.second.as<std::string>();
      }
    } catch (const YAML::Exception&) {
      r.Fail("weight_checksums", "expected a mapping of file name to hash");
    }
  }
  ReadDoubleMap(r, root, "reports", md.reports);
  r.Scalar("training_config", md.training_config, false);
  if (!r.status().ok()) return r.status();
  return md;
}

Status CheckCompatible(const ModelMetadata& md, const ExpectedInputs& expected) {
  auto spec_text = [](const GridSpec& g) {
    std::ostringstream os;
    os << g.rows << "x" << g.cols << " at " << g.resolution_m << " m";
    return os.str();
  };
  if (md.grid.rows != expected.grid.rows || md.grid.cols != expected.grid.cols ||
      std::abs(md.grid.resolution_m - expected.grid.resolution_m) > 1e-9) {
    return FailedPreconditionError("model grid spec " + spec_text(md.grid) + " does not match the encoder's " +
                                   spec_text(expected.grid));
  }
  if (md.channels != expected.channels) {
    std::string a, b;
    for (const auto& c : md.channels) a += (a.empty() ? "" : ",") + c;
    for (const auto& c : expected.channels) b += (b.empty() ? "" : ",") + c;
    return FailedPreconditionError("model channel order [" + a + "] does not match the encoder's [" + b + "]");
  }
  for (const auto& [name, value] : expected.normalisation) {
    const auto it = md.normalisation.find(name);
    if (it == md.normalisation.end()) {
      return FailedPreconditionError("model normalisation lacks '" + name + "' (the encoder uses " +
                                     std::to_string(value) + ")");
    }
    if (std::abs(it->second - value) > 1e-9 * std::max(1.0, std::abs(value))) {
      return FailedPreconditionError("model normalisation '" + name + "' = " + std::to_string(it->second) +
                                     " does not match the encoder's " + std::to_string(value));
    }
  }
  if (md.normalisation.size() != expected.normalisation.size()) {
    return FailedPreconditionError("model normalisation has " + std::to_string(md.normalisation.size()) +
                                   " constants, the encoder " + std::to_string(expected.normalisation.size()));
  }
  if (std::abs(md.horizon_s - expected.horizon_s) > 1e-9 || std::abs(md.slice_dt_s - expected.slice_dt_s) > 1e-9) {
    return FailedPreconditionError("model horizon " + std::to_string(md.horizon_s) + " s / slice step " +
                                   std::to_string(md.slice_dt_s) + " s does not match the expected " +
                                   std::to_string(expected.horizon_s) + " s / " + std::to_string(expected.slice_dt_s) +
                                   " s");
  }
  const int channels = static_cast<int>(md.channels.size());
  if (md.vae.in_channels != channels || md.vae.rows != md.grid.rows || md.vae.cols != md.grid.cols) {
    return FailedPreconditionError("model vae architecture (" + ToYaml(md.vae) + ") does not fit its grid (" +
                                   std::to_string(channels) + " channels, " + spec_text(md.grid) + ")");
  }
  if (md.dense.rows != md.grid.rows || md.dense.cols != md.grid.cols ||
      md.dense.in_channels != grid::kNumStateChannels) {
    return FailedPreconditionError("model dense architecture (" + ToYaml(md.dense) + ") does not fit its grid (" +
                                   std::to_string(grid::kNumStateChannels) + " state channels, " +
                                   spec_text(md.grid) + ")");
  }
  CURB_RETURN_IF_ERROR(ValidateVaeArchitecture(md.vae));
  CURB_RETURN_IF_ERROR(ValidateClassifierArchitecture(md.classifier));
  CURB_RETURN_IF_ERROR(ValidateDenseArchitecture(md.dense));
  return Status::Ok();
}

Status VerifyWeightChecksums(const std::string& dir, const ModelMetadata& md) {
  for (const auto& [file, hash] : md.weight_checksums) {
    const std::string path = (std::filesystem::path(dir) / file).string();
    if (!std::filesystem::exists(path)) return DataLossError(path + ": weight file missing");
    CURB_ASSIGN_OR_RETURN(DataFileFingerprint fp, FingerprintFile(path));
    if (fp.hash != hash) {
      return DataLossError(path + ": weight file corrupt (checksum " + fp.hash + ", model.yaml says " + hash + ")");
    }
  }
  return Status::Ok();
}

}  // namespace curb::model
