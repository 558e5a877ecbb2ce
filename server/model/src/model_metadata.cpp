#include "curb/model/model_metadata.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "curb/core/atomic_file.hpp"
#include "curb/core/hash.hpp"
#include "curb/core/load_config.hpp"
#include "curb/grid/grid_encoder.hpp"

namespace curb::model {
namespace {

std::string NowUtc() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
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

// One element of a data_files list: {name, hash, size_bytes}, all required.
void ReadDataFile(ConfigReader& r, std::vector<DataFileFingerprint>& files) {
  DataFileFingerprint f;
  for (const char* key : {"name", "hash", "size_bytes"}) r.Require(key);
  r.Get("name", f.name);
  r.Get("hash", f.hash);
  r.Get("size_bytes", f.size_bytes);
  files.push_back(std::move(f));
}

// A required list of data files.
void ReadDataFiles(ConfigReader& r, std::vector<DataFileFingerprint>& files) {
  r.Require("data_files");
  r.Sequence("data_files", [&files](ConfigReader& f) { ReadDataFile(f, files); });
}

// A mapping of names chosen by the writer to finite numbers.
void ReadNumbers(ConfigReader& r, const std::string& key, std::map<std::string, double>& out) {
  r.Section(key, [&out](ConfigReader& m) {
    for (const std::string& name : m.Keys()) {
      double v = 0.0;
      m.Get(name, v);
      out[name] = v;
    }
  });
}

// A required architecture section, read with `read` and then checked with `validate`.
template <typename Arch>
void ReadArch(ConfigReader& r, const std::string& key, Arch& arch, void (*read)(ConfigReader&, Arch&),
              Status (*validate)(const Arch&)) {
  r.Require(key);
  r.Section(key, [&](ConfigReader& a) { read(a, arch); });
  if (!r.Has(key) || !r.status().ok()) return;
  const Status valid = validate(arch);
  if (!valid.ok()) r.Fail(key, valid.message());
}

// The thresholds section; every threshold is required.
void ReadThresholds(ConfigReader& r, ModelMetadata& md) {
  r.Require("thresholds");
  r.Section("thresholds", [&md](ConfigReader& t) {
    for (const char* key : {"ood_score", "ood_quantile", "free_logit", "dense_free_logit", "fallback_free_logit",
                            "dense_fallback_free_logit"}) {
      t.Require(key);
    }
    t.Get("ood_score", md.ood_threshold);
    t.Get("ood_quantile", md.ood_quantile);
    t.Get("free_logit", md.free_logit_threshold);
    t.Get("dense_free_logit", md.dense_free_logit_threshold);
    t.Get("fallback_free_logit", md.fallback_free_logit_threshold);
    t.Get("dense_fallback_free_logit", md.dense_fallback_free_logit_threshold);
    if (md.distilled) {
      t.Require("distilled_free_logit");
      t.Require("distilled_fallback_free_logit");
      t.Get("distilled_free_logit", md.distilled_free_logit_threshold);
      t.Get("distilled_fallback_free_logit", md.distilled_fallback_free_logit_threshold);
    }
  });
  if (!r.Has("thresholds") || !r.status().ok()) return;
  if (!std::isfinite(md.ood_threshold) || md.ood_threshold <= 0.0) {
    r.Fail("thresholds.ood_score", "must be a positive finite number");
  }
  const auto check_pair = [&r](const char* strict_key, double strict, const char* fallback_key, double fallback) {
    if (!std::isfinite(strict)) r.Fail(std::string("thresholds.") + strict_key, "must be finite");
    if (!std::isfinite(fallback) || fallback > strict) {
      r.Fail(std::string("thresholds.") + fallback_key,
             std::string("must be finite and at most ") + strict_key + " (" + std::to_string(strict) + ")");
    }
  };
  check_pair("free_logit", md.free_logit_threshold, "fallback_free_logit", md.fallback_free_logit_threshold);
  check_pair("dense_free_logit", md.dense_free_logit_threshold, "dense_fallback_free_logit",
             md.dense_fallback_free_logit_threshold);
  if (md.distilled) {
    check_pair("distilled_free_logit", md.distilled_free_logit_threshold, "distilled_fallback_free_logit",
               md.distilled_fallback_free_logit_threshold);
  }
}

// The optional record of `curb calibrate`; when present, every field is required.
void ReadRecalibration(ConfigReader& r, ModelMetadata& md) {
  RecalibrationRecord rec;
  r.Section("recalibration", [&rec](ConfigReader& c) {
    for (const char* key : {"data_fingerprint", "consistent_only", "demos", "source_revision", "created_utc"}) {
      c.Require(key);
    }
    c.Get("data_fingerprint", rec.data_fingerprint);
    ReadDataFiles(c, rec.data_files);
    c.Get("consistent_only", rec.consistent_only);
    c.Get("demos", rec.demos);
    c.Get("source_revision", rec.source_revision);
    c.Get("created_utc", rec.created_utc);
  });
  if (r.Has("recalibration")) md.recalibration = rec;
}

// The checksums of the weight files. Only the three weight files may be named: any other name
// would be opened by VerifyWeightChecksums (e.g. /dev/zero, which never ends, or a path outside
// the model directory), so it is an unknown key.
void ReadWeightChecksums(ConfigReader& r, ModelMetadata& md) {
  r.Require("weight_checksums");
  r.Section("weight_checksums", [&md](ConfigReader& w) {
    for (const char* file : {kVaeWeightsFile, kConstraintWeightsFile, kDenseWeightsFile, kDistilledWeightsFile}) {
      const bool present = w.Has(file);
      std::string hash;
      w.Get(file, hash);
      if (present) md.weight_checksums[file] = hash;
    }
  });
}

// model.yaml from its text: kDataLoss when it is not YAML or not a mapping (the file is written
// by Curb, so it was damaged), kFailedPrecondition for another format_version, kInvalidArgument
// naming the key for a missing, unknown or malformed key.
Result<ModelMetadata> ParseModelMetadata(const std::string& yaml_text, const std::string& origin) {
  Result<ConfigReader> parsed = ConfigReader::FromString(yaml_text, origin);
  if (!parsed.ok()) return DataLossError("corrupt model metadata: " + parsed.status().message());
  ConfigReader& r = *parsed;
  ModelMetadata md;
  md.format_version = -1;
  r.Require("format_version");
  r.Get("format_version", md.format_version);
  // Finish() reports the missing or malformed format_version before any other key.
  if (!r.Has("format_version") || !r.status().ok()) return r.Finish();
  if (md.format_version != kModelFormatVersion) {
    return FailedPreconditionError(origin + ": format_version " + std::to_string(md.format_version) +
                                   " is not supported (this build reads version " +
                                   std::to_string(kModelFormatVersion) + ")" +
                                   (md.format_version < kModelFormatVersion
                                        ? "; it was written by an older Curb: retrain it with `curb train`"
                                        : "; it was written by a newer Curb"));
  }
  for (const char* key : {"grid", "channels", "horizon_s", "slice_dt_s", "data_fingerprint", "source_revision"}) {
    r.Require(key);
  }
  r.Section("grid", [&md](ConfigReader& g) {
    for (const char* key : {"rows", "cols", "resolution_m"}) g.Require(key);
    g.Get("rows", md.grid.rows);
    g.Get("cols", md.grid.cols);
    g.Get("resolution_m", md.grid.resolution_m);
  });
  r.Get("channels", md.channels);
  ReadNumbers(r, "normalisation", md.normalisation);
  r.Get("horizon_s", md.horizon_s);
  r.Get("slice_dt_s", md.slice_dt_s);
  ReadArch(r, "vae", md.vae, &ReadVaeArchitecture, &ValidateVaeArchitecture);
  ReadArch(r, "classifier", md.classifier, &ReadClassifierArchitecture, &ValidateClassifierArchitecture);
  ReadArch(r, "dense", md.dense, &ReadDenseArchitecture, &ValidateDenseArchitecture);
  if (r.Has("distilled")) {
    DenseArchitecture distilled;
    ReadArch(r, "distilled", distilled, &ReadDenseArchitecture, &ValidateDenseArchitecture);
    md.distilled = distilled;
  }
  ReadThresholds(r, md);
  r.Get("data_fingerprint", md.data_fingerprint);
  ReadDataFiles(r, md.data_files);
  ReadRecalibration(r, md);
  r.Get("source_revision", md.source_revision);
  r.Get("created_utc", md.created_utc);
  ReadWeightChecksums(r, md);
  ReadNumbers(r, "reports", md.reports);
  r.Get("training_config", md.training_config);
  CURB_RETURN_IF_ERROR(r.Finish());
  return md;
}

}  // namespace

Result<DataFileFingerprint> FingerprintFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError(path + ": cannot open file to fingerprint");
  std::uint64_t h = kFnv1a64Start;
  std::uint64_t size = 0;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof(buf));
    const std::streamsize n = in.gcount();
    if (n <= 0) break;
    h = Fnv1a64(std::string_view(buf, static_cast<std::size_t>(n)), h);
    size += static_cast<std::uint64_t>(n);
  }
  if (in.bad()) return DataLossError(path + ": read error while fingerprinting");
  DataFileFingerprint fp;
  fp.name = std::filesystem::path(path).filename().string();
  fp.hash = HashHex(h);
  fp.size_bytes = size;
  return fp;
}

Result<std::pair<std::string, std::vector<DataFileFingerprint>>> FingerprintFiles(
    const std::vector<std::string>& paths) {
  std::vector<DataFileFingerprint> files;
  std::uint64_t h = kFnv1a64Start;
  for (const auto& p : paths) {
    CURB_ASSIGN_OR_RETURN(DataFileFingerprint fp, FingerprintFile(p));
    h = Fnv1a64(fp.hash, h);
    files.push_back(std::move(fp));
  }
  return std::make_pair(HashHex(h), std::move(files));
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
  if (md.distilled) out << YAML::Key << "distilled" << YAML::Value << YAML::Load(ToYaml(*md.distilled));
  out << YAML::Key << "thresholds" << YAML::Value << YAML::BeginMap << YAML::Key << "ood_score" << YAML::Value
      << md.ood_threshold << YAML::Key << "ood_quantile" << YAML::Value << md.ood_quantile << YAML::Key
      << "free_logit" << YAML::Value << md.free_logit_threshold << YAML::Key << "dense_free_logit" << YAML::Value
      << md.dense_free_logit_threshold << YAML::Key << "fallback_free_logit" << YAML::Value
      << md.fallback_free_logit_threshold << YAML::Key << "dense_fallback_free_logit" << YAML::Value
      << md.dense_fallback_free_logit_threshold;
  if (md.distilled) {
    out << YAML::Key << "distilled_free_logit" << YAML::Value << md.distilled_free_logit_threshold << YAML::Key
        << "distilled_fallback_free_logit" << YAML::Value << md.distilled_fallback_free_logit_threshold;
  }
  out << YAML::EndMap;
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
  return LoadConfig((std::filesystem::path(dir) / kMetadataFile).string(), &ParseModelMetadata);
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
  if (md.distilled) {
    if (md.distilled->rows != md.grid.rows || md.distilled->cols != md.grid.cols ||
        md.distilled->in_channels != grid::kNumStateChannels) {
      return FailedPreconditionError("model distilled architecture (" + ToYaml(*md.distilled) +
                                     ") does not fit its grid (" + std::to_string(grid::kNumStateChannels) +
                                     " state channels, " + spec_text(md.grid) + ")");
    }
    CURB_RETURN_IF_ERROR(ValidateDenseArchitecture(*md.distilled));
  }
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
