// The subcommands of the `curb` tool. Each takes the arguments after its name and returns
// the process exit code (0 success, 1 runtime failure, 2 usage error). Errors go to stderr.
#pragma once

#include <string>
#include <vector>

namespace curb::cli {

/// A subcommand: name, one-line summary, usage text and entry point.
struct Command {
  const char* name;
  const char* summary;
  const char* usage;
  int (*run)(const std::vector<std::string>& args);
};

/// The table of subcommands (defined in main.cpp).
const std::vector<Command>& Commands();

int RunStats(const std::vector<std::string>& args);
int RunRender(const std::vector<std::string>& args);
int RunTrain(const std::vector<std::string>& args);
int RunEval(const std::vector<std::string>& args);
int RunPool(const std::vector<std::string>& args);
int RunCalibrate(const std::vector<std::string>& args);
int RunDistill(const std::vector<std::string>& args);
int RunFigures(const std::vector<std::string>& args);
int RunReplay(const std::vector<std::string>& args);
int RunQuery(const std::vector<std::string>& args);
int RunCheck(const std::vector<std::string>& args);
int RunHealth(const std::vector<std::string>& args);

}  // namespace curb::cli
