// Where curbd and the curb CLI find their files when no path is given: the data root (the tree
// holding config/ and models/: a checkout, or <prefix>/share/curb of an installed package) and
// the config file, so that an installed curbd started by systemd from any working directory
// serves the installed model with the installed profiles.
#pragma once

#include <filesystem>
#include <string>

#include "curb/serving/curbd_config.hpp"

namespace curb::serving {

/// The system-wide config file a packaged curbd reads first (deploy/systemd/curbd.service).
inline constexpr char kSystemConfigPath[] = "/etc/curb/curbd.yaml";

/// The directory the relative paths of a curbd config (model_dir, rule_based_config,
/// fastdds_profile_file) are resolved against: `data_dir_env` (CURB_DATA_DIR) when set and not
/// empty; else <prefix>/share/curb when `executable` is <prefix>/bin/<name> and that directory
/// exists (an installed curbd or curb); else the working directory (a checkout, whose build/bin
/// programs run from the repository root).
std::filesystem::path DataRoot(const std::filesystem::path& executable, const char* data_dir_env);

/// DataRoot of the running process (/proc/self/exe, the environment's CURB_DATA_DIR).
std::filesystem::path DataRootOfThisProcess();

/// The config file read without --config: `system_config` (kSystemConfigPath) when it exists,
/// else <data_root>/config/curbd.yaml.
std::string DefaultCurbdConfigPath(const std::filesystem::path& data_root,
                                   const std::filesystem::path& system_config = kSystemConfigPath);

/// Makes the config's relative model_dir, rule_based_config and fastdds_profile_file absolute
/// against `data_root` (absolute paths and "" stay as they are).
void ResolveConfigPaths(const std::filesystem::path& data_root, CurbdConfig* config);

}  // namespace curb::serving
