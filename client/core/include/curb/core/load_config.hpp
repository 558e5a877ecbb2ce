// The one way a typed config is loaded from a file: LoadConfig reads the file and hands its text
// to the component's parse function, which reads it strictly with ConfigReader (ParseConfig
// does that for the common case). Unknown keys, wrong types, missing required keys and
// out-of-range values are errors naming the file and the key path.
#pragma once

#include <string>
#include <utility>

#include "curb/core/config_reader.hpp"
#include "curb/core/status.hpp"

namespace curb {

/// The whole text of the file at `path`. kNotFound "PATH: cannot open config file" when it
/// cannot be opened.
Result<std::string> ReadConfigFile(const std::string& path);

/// A component's parse of config text: `origin` (the file path, or a description of where the
/// text came from) names it in error messages.
template <typename T>
using ConfigParseFn = Result<T> (*)(const std::string& yaml_text, const std::string& origin);

/// Reads the file at `path` (ReadConfigFile) and returns `parse(text, path)`.
template <typename T>
Result<T> LoadConfig(const std::string& path, ConfigParseFn<T> parse) {
  CURB_ASSIGN_OR_RETURN(const std::string text, ReadConfigFile(path));
  return parse(text, path);
}

/// Parses YAML text strictly into a T: the text must be a YAML mapping; `read` reads its keys
/// into `value` (which starts as given) through a ConfigReader; then ConfigReader::Finish()
/// reports the first error `read` recorded, a missing required key, or a key `read` did not
/// consume. kInvalidArgument naming `origin` and the key path on any of those.
template <typename T>
Result<T> ParseConfig(const std::string& yaml_text, const std::string& origin, void (*read)(ConfigReader&, T&),
                      T value = T{}) {
  CURB_ASSIGN_OR_RETURN(ConfigReader reader, ConfigReader::FromString(yaml_text, origin));
  read(reader, value);
  CURB_RETURN_IF_ERROR(reader.Finish());
  return value;
}

}  // namespace curb
