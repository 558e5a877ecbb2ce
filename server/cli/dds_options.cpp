#include "dds_options.hpp"

#include <cstdio>

#include "curb/serving/curbd_config.hpp"
#include "curb/serving/install_paths.hpp"
#include "curb/data/demonstrations.hpp"

namespace curb::cli {

std::vector<std::string> DdsFlags() { return {"config", "domain", "profile", "partition", "wait"}; }

const char* const kDdsUsage =
    "  --config   curbd config whose domain_id and fastdds_profile_file are the defaults\n"
    "             (default: /etc/curb/curbd.yaml when it exists, else <data root>/config/curbd.yaml)\n"
    "  --domain   DDS domain id, 0..232 (default: ROS_DOMAIN_ID when set, else the config's)\n"
    "  --profile  Fast DDS XML profile file (tests use config/fastdds_loopback.xml)\n"
    "  --partition  DDS partition of the curbd replicas to talk to (default: the config's)\n"
    "  --wait     seconds to wait for curbd (default 10)\n";

std::vector<std::string> WithDdsFlags(std::vector<std::string> flags) {
  for (auto& f : DdsFlags()) flags.push_back(std::move(f));
  return flags;
}

int CommandErrors::Usage(const Status& status) const {
  std::fprintf(stderr, "%s: %s\n%s%s", command, status.message().c_str(), usage, kDdsUsage);
  return 2;
}

int CommandErrors::Fail(const Status& status) const {
  std::fprintf(stderr, "%s: %s\n", command, status.ToString().c_str());
  return 1;
}

Result<client::ClientOptions> DdsOptionsFromArgs(const Args& args, const std::string& client_name) {
  const std::filesystem::path data_root = serving::DataRootOfThisProcess();
  CURB_ASSIGN_OR_RETURN(std::string config_path, args.Optional("config", serving::DefaultCurbdConfigPath(data_root)));
  CURB_ASSIGN_OR_RETURN(serving::CurbdConfig config, serving::LoadCurbdConfig(config_path));
  serving::ResolveConfigPaths(data_root, &config);
  client::ClientOptions o;
  CURB_ASSIGN_OR_RETURN(std::optional<int> ros_domain, serving::RosDomainIdFromEnvironment());
  CURB_ASSIGN_OR_RETURN(long long domain, args.Integer("domain", ros_domain.value_or(config.domain_id), 0, 232));
  o.domain_id = static_cast<int>(domain);
  CURB_ASSIGN_OR_RETURN(o.profile_file, args.Optional("profile", config.fastdds_profile_file));
  o.participant_profile = config.participant_profile;
  CURB_ASSIGN_OR_RETURN(o.partition, args.Optional("partition", config.partition));
  o.name = client_name;
  return o;
}

Result<std::unique_ptr<client::Client>> ConnectFromArgs(const Args& args, const std::string& client_name) {
  CURB_ASSIGN_OR_RETURN(client::ClientOptions options, DdsOptionsFromArgs(args, client_name));
  CURB_ASSIGN_OR_RETURN(double wait_s, args.Number("wait", 10.0, 0.0, 3600.0));
  CURB_ASSIGN_OR_RETURN(std::unique_ptr<client::Client> c, client::Client::Create(options));
  CURB_RETURN_IF_ERROR(c->WaitForServer(std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::duration<double>(wait_s))));
  return c;
}

Result<Scene> SceneOf(const Recording& recording, long long vehicle_id, int frame) {
  return SceneAt(recording, static_cast<std::int64_t>(vehicle_id), frame, DemonstrationConfig{});
}

}  // namespace curb::cli
