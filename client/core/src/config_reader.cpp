#include "curb/core/config_reader.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>

namespace curb {

struct ConfigReader::Impl {
  YAML::Node node;
  std::string origin;       // file name or description
  std::string prefix;       // key path of this mapping, "" at the root, else "a.b."
  std::set<std::string> consumed;
  std::vector<std::string> required;
  std::shared_ptr<Status> first_error = std::make_shared<Status>();

  std::string Where(const std::string& key) const {
    std::ostringstream os;
    os << origin << ": " << prefix << key;
    const YAML::Node child = node[key];
    if (child && child.Mark().line >= 0) os << " (line " << child.Mark().line + 1 << ")";
    return os.str();
  }
  void Record(const std::string& key, const std::string& message) {
    if (first_error->ok()) *first_error = InvalidArgumentError(Where(key) + ": " + message);
  }
  // Returns the child node, marks it consumed, and records type errors via `parse`.
  template <typename T>
  bool Scalar(const std::string& key, T& value, const char* type_name) {
    consumed.insert(key);
    const YAML::Node child = node[key];
    if (!child) return false;
    if (!child.IsScalar()) {
      Record(key, std::string("expected ") + type_name);
      return false;
    }
    try {
      value = child.as<T>();
    } catch (const YAML::Exception&) {
      Record(key, std::string("expected ") + type_name + ", got '" + child.Scalar() + "'");
      return false;
    }
    return true;
  }
  // Reads the mapping `child` with `read` through a reader whose key path is `child_prefix`,
  // sharing this reader's first error, and finishes it.
  void Nested(const YAML::Node& child, const std::string& child_prefix,
              const std::function<void(ConfigReader&)>& read) {
    ConfigReader sub;
    sub.impl_->node = child;
    sub.impl_->origin = origin;
    sub.impl_->prefix = child_prefix;
    sub.impl_->first_error = first_error;
    read(sub);
    const Status status = sub.Finish();
    if (!status.ok() && first_error->ok()) *first_error = status;
  }
};

ConfigReader::ConfigReader() : impl_(std::make_unique<Impl>()) {}
ConfigReader::ConfigReader(ConfigReader&&) noexcept = default;
ConfigReader& ConfigReader::operator=(ConfigReader&&) noexcept = default;
ConfigReader::~ConfigReader() = default;

Result<ConfigReader> ConfigReader::FromString(const std::string& text, const std::string& origin) {
  ConfigReader reader;
  try {
    reader.impl_->node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return InvalidArgumentError(origin + ": YAML parse error at line " + std::to_string(e.mark.line + 1) +
                                ": " + e.msg);
  }
  if (!reader.impl_->node.IsMap()) {
    return InvalidArgumentError(origin + ": expected a YAML mapping at the top level");
  }
  reader.impl_->origin = origin;
  return reader;
}

void ConfigReader::Get(const std::string& key, double& out, double min, double max) {
  double v = 0;
  if (!impl_->Scalar(key, v, "a number")) return;
  if (!std::isfinite(v)) return impl_->Record(key, "must be finite");
  if (v < min || v > max) {
    std::ostringstream os;
    os << "value " << v << " out of range [" << min << ", " << max << "]";
    return impl_->Record(key, os.str());
  }
  out = v;
}

void ConfigReader::Get(const std::string& key, int& out, int min, int max) {
  long long v = 0;
  if (!impl_->Scalar(key, v, "an integer")) return;
  if (v < min || v > max) {
    std::ostringstream os;
    os << "value " << v << " out of range [" << min << ", " << max << "]";
    return impl_->Record(key, os.str());
  }
  out = static_cast<int>(v);
}

void ConfigReader::Get(const std::string& key, std::uint64_t& out) {
  std::uint64_t v = 0;
  if (impl_->Scalar(key, v, "a non-negative integer")) out = v;
}

void ConfigReader::Get(const std::string& key, bool& out) {
  bool v = false;
  if (impl_->Scalar(key, v, "true or false")) out = v;
}

void ConfigReader::Get(const std::string& key, std::string& out) {
  std::string v;
  if (impl_->Scalar(key, v, "a string")) out = v;
}

void ConfigReader::GetEnum(const std::string& key, std::string& out, const std::vector<std::string>& allowed) {
  std::string v;
  if (!impl_->Scalar(key, v, "a string")) return;
  for (const auto& a : allowed) {
    if (a == v) {
      out = v;
      return;
    }
  }
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  impl_->Record(key, "'" + v + "' is not one of: " + list);
}

void ConfigReader::Get(const std::string& key, std::vector<std::string>& out) {
  impl_->consumed.insert(key);
  const YAML::Node child = impl_->node[key];
  if (!child) return;
  if (!child.IsSequence()) return impl_->Record(key, "expected a list of strings");
  std::vector<std::string> values;
  for (const auto& item : child) {
    if (!item.IsScalar()) return impl_->Record(key, "expected a list of strings");
    values.push_back(item.Scalar());
  }
  out = std::move(values);
}

void ConfigReader::Get(const std::string& key, std::vector<double>& out, double min, double max) {
  impl_->consumed.insert(key);
  const YAML::Node child = impl_->node[key];
  if (!child) return;
  if (!child.IsSequence()) return impl_->Record(key, "expected a list of numbers");
  std::vector<double> values;
  for (std::size_t i = 0; i < child.size(); ++i) {
    double v = 0;
    try {
      v = child[i].as<double>();
    } catch (const YAML::Exception&) {
      return impl_->Record(key, "element " + std::to_string(i) + " is not a number");
    }
    if (!std::isfinite(v) || v < min || v > max) {
      std::ostringstream os;
      os << "element " << i << " = " << v << " out of range [" << min << ", " << max << "]";
      return impl_->Record(key, os.str());
    }
    values.push_back(v);
  }
  out = std::move(values);
}

void ConfigReader::Require(const std::string& key) { impl_->required.push_back(key); }

bool ConfigReader::Has(const std::string& key) const { return static_cast<bool>(impl_->node[key]); }

std::vector<std::string> ConfigReader::Keys() const {
  std::vector<std::string> keys;
  for (const auto& entry : impl_->node) {
    if (entry.first.IsScalar()) keys.push_back(entry.first.Scalar());
  }
  return keys;
}

Status ConfigReader::status() const { return *impl_->first_error; }

void ConfigReader::Section(const std::string& key, const std::function<void(ConfigReader&)>& read) {
  impl_->consumed.insert(key);
  const YAML::Node child = impl_->node[key];
  if (!child) return;
  if (!child.IsMap()) return impl_->Record(key, "expected a mapping");
  impl_->Nested(child, impl_->prefix + key + ".", read);
}

void ConfigReader::Sequence(const std::string& key, const std::function<void(ConfigReader&)>& read) {
  impl_->consumed.insert(key);
  const YAML::Node child = impl_->node[key];
  if (!child) return;
  if (!child.IsSequence()) return impl_->Record(key, "expected a list of mappings");
  for (std::size_t i = 0; i < child.size(); ++i) {
    const YAML::Node item = child[i];
    if (!item.IsMap()) return impl_->Record(key, "element " + std::to_string(i) + " is not a mapping");
    impl_->Nested(item, impl_->prefix + key + "[" + std::to_string(i) + "].", read);
  }
}

void ConfigReader::Fail(const std::string& key, const std::string& message) { impl_->Record(key, message); }

Status ConfigReader::Finish() {
  if (!impl_->first_error->ok()) return *impl_->first_error;
  for (const auto& key : impl_->required) {
    if (!impl_->node[key]) {
      return InvalidArgumentError(impl_->origin + ": " + impl_->prefix + key + ": required key is missing");
    }
  }
  for (const auto& entry : impl_->node) {
    // A mapping or list as a key (`{a: 1}: 2`) has no string: as<std::string>() would throw.
    if (!entry.first.IsScalar()) {
      return InvalidArgumentError(impl_->origin + ": " + impl_->prefix + "(line " +
                                  std::to_string(entry.first.Mark().line + 1) + "): a key must be a plain scalar");
    }
    const std::string key = entry.first.Scalar();
    if (impl_->consumed.count(key) == 0) {
      std::string known;
      for (const auto& k : impl_->consumed) known += (known.empty() ? "" : ", ") + k;
      return InvalidArgumentError(impl_->origin + ": " + impl_->prefix + key + " (line " +
                                  std::to_string(entry.first.Mark().line + 1) + "): unknown key (known: " +
                                  known + ")");
    }
  }
  return Status::Ok();
}

}  // namespace curb
