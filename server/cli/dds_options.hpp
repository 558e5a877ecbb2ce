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

/// Client options from --config (default config/curbd.yaml: its domain_id and
/// fastdds_profile_file), overridden by --domain and --profile.
Result<client::ClientOptions> DdsOptionsFromArgs(const Args& args, const std::string& client_name);
/// Creates a client and waits --wait seconds (default 10) for curbd.
Result<std::unique_ptr<client::Client>> ConnectFromArgs(const Args& args, const std::string& client_name);

/// The scene of vehicle `vehicle_id` at `frame` of a loaded recording (as in training).
Result<Scene> SceneOf(const Recording& recording, long long vehicle_id, int frame);

}  // namespace curb::cli
