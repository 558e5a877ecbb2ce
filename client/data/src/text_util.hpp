// Internal helpers of curb::data: strict number parsing, line splitting, moving averages.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "curb/core/geometry.hpp"

namespace curb::data_internal {

/// Trims spaces, tabs and carriage returns at both ends.
inline std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// Parses the whole of `s` as a double (no trailing characters); nullopt otherwise.
/// NaN and infinity are parsed (callers check finiteness to give a precise message).
inline std::optional<double> ParseDouble(std::string_view s) {
  s = Trim(s);
  if (s.empty()) return std::nullopt;
  if (s.front() == '+') s.remove_prefix(1);
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return std::nullopt;
  return v;
}

/// Parses an integer, also written as an integral decimal ("2.0"); nullopt otherwise.
inline std::optional<std::int64_t> ParseInteger(std::string_view s) {
  s = Trim(s);
  if (s.empty()) return std::nullopt;
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc() && ptr == s.data() + s.size()) return v;
  const auto d = ParseDouble(s);
  if (!d || !std::isfinite(*d) || std::floor(*d) != *d || std::abs(*d) > 9e15) return std::nullopt;
  return static_cast<std::int64_t>(*d);
}

/// Splits a line into fields: on commas (each field trimmed; empty fields kept, so that
/// callers can report them) or on runs of spaces/tabs.
inline void SplitFields(std::string_view line, bool comma, std::vector<std::string_view>& out) {
  out.clear();
  if (comma) {
    std::size_t start = 0;
    while (true) {
      const std::size_t pos = line.find(',', start);
      out.push_back(Trim(line.substr(start, pos == std::string_view::npos ? std::string_view::npos : pos - start)));
      if (pos == std::string_view::npos) break;
      start = pos + 1;
    }
  } else {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t' && line[j] != '\r') ++j;
      out.push_back(line.substr(i, j - i));
      i = j;
    }
  }
}

/// Centred moving average with a half-window that shrinks symmetrically at the ends.
template <typename T>
std::vector<T> CentredMovingAverage(const std::vector<T>& v, int half_window) {
  const int n = static_cast<int>(v.size());
  std::vector<T> out(v.size());
  if (n == 0) return out;
  std::vector<T> prefix(n + 1);
  prefix[0] = v[0] * 0.0;
  for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + v[i];
  for (int i = 0; i < n; ++i) {
    const int w = std::min({half_window, i, n - 1 - i});
    out[i] = (prefix[i + w + 1] - prefix[i - w]) / static_cast<double>(2 * w + 1);
  }
  return out;
}

/// The file name without directory and extension.
inline std::string FileStem(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  const std::size_t dot = name.find_last_of('.');
  if (dot != std::string::npos && dot > 0) name = name.substr(0, dot);
  return name;
}

/// The file name without directory.
inline std::string FileName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

/// The directory of a path ("" for a bare file name), with a trailing slash.
inline std::string DirName(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

}  // namespace curb::data_internal
