// Helpers shared by the fuzz targets: a private temporary directory per process and file writes.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace curb::fuzz {

/// A fresh directory under $TMPDIR (or /tmp), removed at exit. Aborts when it cannot be made:
/// that is the machine's fault, not an input's.
inline const std::string& PrivateTempDir() {
  static const std::string dir = [] {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base != nullptr && *base != '\0' ? base : "/tmp") + "/curb_fuzz_XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) {
      std::perror("mkdtemp");
      std::abort();
    }
    static const std::string removed_at_exit = pattern;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(removed_at_exit, ec);
    });
    return pattern;
  }();
  return dir;
}

/// Writes `size` bytes to `path` (truncating). Aborts on an I/O error (the machine's fault).
inline void WriteFileOrDie(const std::string& path, const void* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    std::abort();
  }
}

/// CURB_FUZZ_VERBOSE=1: the targets print how far each input got (to check that the seeds reach
/// the deep stages: `CURB_FUZZ_VERBOSE=1 build-fuzz/bin/curb_fuzz_dds -runs=0 tests/fuzz/corpus/dds`).
inline bool Verbose() {
  static const bool verbose = [] {
    const char* v = std::getenv("CURB_FUZZ_VERBOSE");
    return v != nullptr && *v != '\0' && *v != '0';
  }();
  return verbose;
}

/// Prints "<stage>: <status>" when Verbose(); returns status.ok().
template <typename StatusLike>
bool Stage(const char* stage, const StatusLike& status) {
  if (Verbose()) std::fprintf(stderr, "  %s: %s\n", stage, status.ToString().c_str());
  return status.ok();
}

}  // namespace curb::fuzz
