// Shared by the curb subcommands that talk to curbd (replay, query, check): the DDS flags
// (--config, --domain, --profile, --wait) and loading the scene of --data/--vehicle/--frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "args.hpp"
#include "curb/client/client.hpp"
#include "curb/core/scene.hpp"
#include "curb/data/recording.hpp"

namespace curb::cli {

/// Flag names of the DDS options, to add to a command's allowed flags.
std::vector<std::string> DdsFlags();
/// Help text of the DDS options.
extern const char* const kDdsUsage;
/// `flags` followed by the DDS flag names: the allowed flags of a command that talks to curbd.
std::vector<std::string> WithDdsFlags(std::vector<std::string> flags);

/// Error reporting of a command that talks to curbd, on stderr.
struct CommandErrors {
  const char* command;  ///< e.g. "curb query"
  const char* usage;    ///< the command's own usage text; the DDS flags' text follows it
  /// A usage error: the message, the usage text; returns exit code 2.
  int Usage(const Status& status) const;
  /// A runtime failure: "CODE: message"; returns exit code 1.
  int Fail(const Status& status) const;
};

/// Client options from --config (default config/curbd.yaml: its domain_id and
/// fastdds_profile_file), overridden by --domain and --profile.
Result<client::ClientOptions> DdsOptionsFromArgs(const Args& args, const std::string& client_name);
/// Creates a client and waits --wait seconds (default 10) for curbd.
Result<std::unique_ptr<client::Client>> ConnectFromArgs(const Args& args, const std::string& client_name);

/// The scene of vehicle `vehicle_id` at `frame` of a loaded recording (as in training).
Result<Scene> SceneOf(const Recording& recording, long long vehicle_id, int frame);

}  // namespace curb::cli
