// Strict YAML reading for the typed config structs of every component.
// Unknown keys, wrong types, missing required keys and out-of-range values are errors that
// name the file and the full key path (e.g. "config/train.yaml: vae.latent_dim: ...").
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "curb/core/status.hpp"

namespace YAML {
class Node;
}

namespace curb {

/// Reads one YAML mapping strictly. Typical use (files are read by LoadConfig, and ParseConfig
/// does the FromString/Finish steps; curb/core/load_config.hpp):
///   CURB_ASSIGN_OR_RETURN(auto root, ConfigReader::FromString(text, path));
///   root.Get("horizon_s", cfg.horizon_s, 0.5, 20.0);
///   CURB_RETURN_IF_ERROR(root.Finish());
/// Every Get records the first error; Finish() reports it, or an unknown key, else OK.
class ConfigReader {
 public:
  /// Parses YAML text whose root must be a mapping; `origin` (e.g. the file path) names it in
  /// messages. kInvalidArgument for a YAML syntax error (with its line) or another root.
  static Result<ConfigReader> FromString(const std::string& text, const std::string& origin);

  ConfigReader(const ConfigReader&) = delete;
  ConfigReader& operator=(const ConfigReader&) = delete;
  ConfigReader(ConfigReader&&) noexcept;
  ConfigReader& operator=(ConfigReader&&) noexcept;
  ~ConfigReader();

  /// Optional keys: leave `out` (the default) untouched when absent. Ranges are inclusive.
  void Get(const std::string& key, double& out, double min = -std::numeric_limits<double>::max(),
           double max = std::numeric_limits<double>::max());
  void Get(const std::string& key, int& out, int min = std::numeric_limits<int>::min(),
           int max = std::numeric_limits<int>::max());
  /// An unsigned 64-bit integer (e.g. a size in bytes); a negative value is a type error.
  void Get(const std::string& key, std::uint64_t& out);
  void Get(const std::string& key, bool& out);
  void Get(const std::string& key, std::string& out);
  /// A string restricted to one of `allowed`.
  void GetEnum(const std::string& key, std::string& out, const std::vector<std::string>& allowed);
  void Get(const std::string& key, std::vector<std::string>& out);
  void Get(const std::string& key, std::vector<double>& out, double min = -std::numeric_limits<double>::max(),
           double max = std::numeric_limits<double>::max());

  /// Marks `key` as required: an error when absent (checked at Finish()).
  void Require(const std::string& key);

  /// Reads a nested mapping with `read`; the child's errors are reported with the full key path.
  /// The child is finished like the root: its unknown and missing required keys are errors.
  void Section(const std::string& key, const std::function<void(ConfigReader&)>& read);

  /// Reads a list of mappings, each with `read` (called once per element, in order) and finished
  /// like a Section; errors name the element ("data_files[2].hash"). An absent key reads no
  /// element; a value that is not a list of mappings is an error.
  void Sequence(const std::string& key, const std::function<void(ConfigReader&)>& read);

  /// True when the key is present.
  bool Has(const std::string& key) const;

  /// The keys of this mapping in file order (those that are plain scalars; Finish() reports any
  /// other), for mappings whose keys are names chosen by the writer. Consumes none of them.
  std::vector<std::string> Keys() const;

  /// The first error recorded so far by a Get, Section, Sequence or Fail, else OK. Unlike
  /// Finish() it checks neither required nor unknown keys.
  Status status() const;

  /// The first error recorded, or an error for keys that no Get/Section consumed, else OK.
  Status Finish();

  /// Records an error for `key` (for cross-field checks done by the caller).
  void Fail(const std::string& key, const std::string& message);

 private:
  ConfigReader();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace curb
