// Strict command-line flags for the curb subcommands: "--name value" or "--name=value",
// repeated flags collect lists ("--data a.csv b.csv" also collects until the next flag).
// Unknown flags, missing values and unparsable numbers are errors naming the flag.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "curb/core/status.hpp"

namespace curb::cli {

/// Parsed flags of one subcommand.
class Args {
 public:
  /// Parses `argv` against the allowed flag names (without "--"); flags in `switches` take no value.
  static Result<Args> Parse(const std::vector<std::string>& argv, const std::vector<std::string>& allowed,
                            const std::vector<std::string>& switches = {});

  bool Has(const std::string& name) const { return values_.count(name) > 0; }
  /// All values of a flag (empty when absent).
  std::vector<std::string> List(const std::string& name) const;
  /// The single value of a required flag; error when missing or given twice.
  Result<std::string> Required(const std::string& name) const;
  /// The single value or `fallback`.
  Result<std::string> Optional(const std::string& name, const std::string& fallback) const;
  /// Numeric forms, checked for range (inclusive) and full parse.
  Result<double> Number(const std::string& name, double fallback, double min, double max) const;
  Result<long long> Integer(const std::string& name, long long fallback, long long min, long long max) const;
  Result<long long> RequiredInteger(const std::string& name, long long min, long long max) const;

 private:
  std::map<std::string, std::vector<std::string>> values_;
};

}  // namespace curb::cli
