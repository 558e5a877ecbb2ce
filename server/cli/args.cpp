#include "args.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>

namespace curb::cli {

Result<Args> Args::Parse(const std::vector<std::string>& argv, const std::vector<std::string>& allowed,
                         const std::vector<std::string>& switches) {
  Args args;
  std::string current;
  auto known = [&](const std::string& n) {
    return std::find(allowed.begin(), allowed.end(), n) != allowed.end() ||
           std::find(switches.begin(), switches.end(), n) != switches.end();
  };
  for (const std::string& a : argv) {
    if (a.rfind("--", 0) == 0) {
      std::string name = a.substr(2);
      std::optional<std::string> inline_value;
      if (const auto eq = name.find('='); eq != std::string::npos) {
        inline_value = name.substr(eq + 1);
        name = name.substr(0, eq);
      }
      if (!known(name)) {
        std::string list;
        for (const auto& n : allowed) list += " --" + n;
        for (const auto& n : switches) list += " --" + n;
        return InvalidArgumentError("unknown flag --" + name + " (allowed:" + list + ")");
      }
      const bool is_switch = std::find(switches.begin(), switches.end(), name) != switches.end();
      auto& slot = args.values_[name];
      if (is_switch) {
        if (inline_value) return InvalidArgumentError("flag --" + name + " takes no value");
        current.clear();
        continue;
      }
      if (inline_value) {
        slot.push_back(*inline_value);
        current.clear();
      } else {
        current = name;
      }
      continue;
    }
    if (current.empty()) return InvalidArgumentError("unexpected argument '" + a + "'");
    args.values_[current].push_back(a);
  }
  for (const auto& [name, values] : args.values_) {
    const bool is_switch = std::find(switches.begin(), switches.end(), name) != switches.end();
    if (!is_switch && values.empty()) return InvalidArgumentError("flag --" + name + " needs a value");
  }
  return args;
}

std::vector<std::string> Args::List(const std::string& name) const {
  const auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

Result<std::string> Args::Required(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return InvalidArgumentError("missing required flag --" + name);
  if (it->second.size() != 1) return InvalidArgumentError("flag --" + name + " takes exactly one value");
  return it->second.front();
}

Result<std::string> Args::Optional(const std::string& name, const std::string& fallback) const {
  if (!Has(name)) return fallback;
  return Required(name);
}

Result<double> Args::Number(const std::string& name, double fallback, double min, double max) const {
  if (!Has(name)) return fallback;
  CURB_ASSIGN_OR_RETURN(const std::string text, Required(name));
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) {
    return InvalidArgumentError("flag --" + name + ": '" + text + "' is not a finite number");
  }
  if (v < min || v > max) {
    return OutOfRangeError("flag --" + name + ": " + text + " is outside [" + std::to_string(min) + ", " +
                           std::to_string(max) + "]");
  }
  return v;
}

Result<long long> Args::Integer(const std::string& name, long long fallback, long long min, long long max) const {
  if (!Has(name)) return fallback;
  return RequiredInteger(name, min, max);
}

Result<long long> Args::RequiredInteger(const std::string& name, long long min, long long max) const {
  CURB_ASSIGN_OR_RETURN(const std::string text, Required(name));
  long long v = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size()) {
    return InvalidArgumentError("flag --" + name + ": '" + text + "' is not an integer");
  }
  if (v < min || v > max) {
    return OutOfRangeError("flag --" + name + ": " + text + " is outside [" + std::to_string(min) + ", " +
                           std::to_string(max) + "]");
  }
  return v;
}

}  // namespace curb::cli
