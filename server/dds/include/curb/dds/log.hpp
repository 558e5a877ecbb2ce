// curbd's log: one line per event on stderr, "<UTC time> <LEVEL> <component>: <message>".
#pragma once

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace curb::dds {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

/// Parses "debug", "info", "warning", "error"; false for anything else.
bool ParseLogLevel(const std::string& text, LogLevel* level);
/// Sets the lowest level that is printed (default kInfo). Thread-safe.
void SetLogLevel(LogLevel level);
/// True when a line of `level` would be printed (to skip building messages that would not be).
bool LogEnabled(LogLevel level);
/// Prints one line (thread-safe; lines never interleave).
void Log(LogLevel level, const std::string& component, const std::string& message);

inline void LogDebug(const std::string& c, const std::string& m) { Log(LogLevel::kDebug, c, m); }
inline void LogInfo(const std::string& c, const std::string& m) { Log(LogLevel::kInfo, c, m); }
inline void LogWarning(const std::string& c, const std::string& m) { Log(LogLevel::kWarning, c, m); }
inline void LogError(const std::string& c, const std::string& m) { Log(LogLevel::kError, c, m); }

/// A log line that may repeat at a high rate (one per shed request under overload): printed at
/// most once per `period`; the lines suppressed in between are counted and their number is
/// appended to the next printed one. Thread-safe.
class ThrottledLog {
 public:
  explicit ThrottledLog(std::string component, std::chrono::steady_clock::duration period = std::chrono::seconds(1))
      : component_(std::move(component)), period_(period) {}
  /// Prints `message` at kInfo / kWarning unless a line was printed less than a period ago.
  void Info(const std::string& message) { Emit(LogLevel::kInfo, message); }
  void Warn(const std::string& message) { Emit(LogLevel::kWarning, message); }

 private:
  void Emit(LogLevel level, const std::string& message);
  const std::string component_;
  const std::chrono::steady_clock::duration period_;
  std::mutex mu_;
  std::chrono::steady_clock::time_point last_{};
  bool printed_ = false;
  std::uint64_t suppressed_ = 0;
};

}  // namespace curb::dds
