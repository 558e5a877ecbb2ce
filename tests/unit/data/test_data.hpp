// Shared helpers of the data unit tests: the bundled data directory, windows.csv, temp files.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "curb/data/recording.hpp"

namespace curb::test {

/// data/ngsim/ of the source tree, with a trailing slash.
inline std::string DataDir() { return std::string(CURB_SOURCE_DIR) + "/data/ngsim/"; }

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The rows of the bundled windows.csv (loaded once).
inline const std::vector<WindowInfo>& Windows() {
  static const std::vector<WindowInfo> windows = [] {
    auto w = LoadWindowsIndex(DataDir() + "windows.csv");
    if (!w.ok()) ADD_FAILURE() << w.status().ToString();
    return w.ok() ? *w : std::vector<WindowInfo>{};
  }();
  return windows;
}

/// A fresh temporary directory, removed with its content on destruction.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() / ("curb_data_test_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string path() const { return path_.string(); }
  /// Writes `content` to `name` inside the directory and returns the full path.
  std::string Write(const std::string& name, const std::string& content) const {
    const std::string p = (path_ / name).string();
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << content;
    return p;
  }

 private:
  std::filesystem::path path_;
};

}  // namespace curb::test
