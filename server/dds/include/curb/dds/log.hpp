// curbd's log: one line per event on stderr, "<UTC time> <LEVEL> <component>: <message>".
#pragma once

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

}  // namespace curb::dds
