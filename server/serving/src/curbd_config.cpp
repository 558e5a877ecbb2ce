#include "curb/serving/curbd_config.hpp"

#include <cerrno>
#include <cstdlib>

#include "curb/core/load_config.hpp"
#include "curb/msgs/participant.hpp"

namespace curb::serving {

namespace {

const std::vector<std::string> kBackends = {"rule_based", "learned", "learned_dense", "learned_distilled"};
const std::vector<std::string> kLogLevels = {"debug", "info", "warning", "error"};
const std::vector<std::string> kRosDistributions = {"humble", "iron", "jazzy"};

// A ROS 2 namespace: "/" or "/" followed by names of letters, digits and '_' separated by '/'
// (no empty name, no trailing '/'), as rmw_validate_namespace accepts them.
bool IsRosNamespace(const std::string& ns) {
  if (ns == "/") return true;
  if (ns.size() < 2 || ns.size() > 256 || ns[0] != '/' || ns.back() == '/') return false;
  char previous = '/';
  for (std::size_t i = 1; i < ns.size(); ++i) {
    const char c = ns[i];
    const bool word = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (c == '/') {
      if (previous == '/') return false;
    } else if (!word || (previous == '/' && c >= '0' && c <= '9')) {
      return false;
    }
    previous = c;
  }
  return true;
}

void Read(ConfigReader& r, CurbdConfig& c) {
  for (const char* key : {"backend", "model_dir", "rule_based_config", "domain_id", "fastdds_profile_file",
                          "worker_threads", "queue_capacity", "default_deadline_s", "health_period_s",
                          "log_level"}) {
    r.Require(key);
  }
  r.GetEnum("backend", c.backend, kBackends);
  r.Get("model_dir", c.model_dir);
  r.Get("rule_based_config", c.rule_based_config);
  r.Get("domain_id", c.domain_id, 0, 232);
  r.Get("fastdds_profile_file", c.fastdds_profile_file);
  r.Get("participant_profile", c.participant_profile);
  r.Get("partition", c.partition);
  r.Get("worker_threads", c.worker_threads, 1, 64);
  r.Get("queue_capacity", c.queue_capacity, 1, 100000);
  r.Get("shed_wait_factor", c.shed_wait_factor, 0.0, 1000.0);
  r.Get("default_deadline_s", c.default_deadline_s, 0.001, 3600.0);
  r.Get("health_period_s", c.health_period_s, 0.01, 3600.0);
  r.Get("reply_match_timeout_s", c.reply_match_timeout_s, 0.0, 60.0);
  r.Get("inline_max_compute_s", c.inline_max_compute_s, 0.0, 1.0);
  r.GetEnum("log_level", c.log_level, kLogLevels);
  r.GetEnum("ros_distribution", c.ros_distribution, kRosDistributions);
  r.Get("ros_namespace", c.ros_namespace);
  r.Get("grid_resolution_m", c.grid_resolution_m, 0.01, 10.0);
  r.Get("grid_slices", c.grid_slices, 1, 64);
  r.Section("limits", [&c](ConfigReader& l) {
    auto& m = c.limits;
    l.Get("max_objects", m.max_objects, 0, 100000);
    l.Get("max_trajectory_points", m.max_trajectory_points, 1, 100000);
    l.Get("max_candidates", m.max_candidates, 1, 100000);
    l.Get("max_polyline_points", m.max_polyline_points, 2, 1000000);
    l.Get("max_markings", m.max_markings, 0, 10000);
    l.Get("max_string_length", m.max_string_length, 1, 65536);
    l.Get("max_grid_cells", m.max_grid_cells, 1, 1 << 26);
    l.Get("max_slices", m.max_slices, 1, 1000);
    int max_sample_bytes = static_cast<int>(m.max_sample_bytes);
    l.Get("max_sample_bytes", max_sample_bytes, 4096, 1 << 30);
    m.max_sample_bytes = max_sample_bytes;
  });
}

}  // namespace

Result<CurbdConfig> ParseCurbdConfig(const std::string& yaml_text, const std::string& origin) {
  CURB_ASSIGN_OR_RETURN(CurbdConfig config, ParseConfig(yaml_text, origin, &Read));
  CURB_RETURN_IF_ERROR_CTX(ValidateCurbdConfig(config), origin);
  return config;
}

Result<CurbdConfig> LoadCurbdConfig(const std::string& path) { return LoadConfig(path, &ParseCurbdConfig); }

Status ValidateCurbdConfig(const CurbdConfig& c) {
  bool known = false;
  for (const auto& b : kBackends) known |= b == c.backend;
  if (!known) return InvalidArgumentError("backend: '" + c.backend + "' is not rule_based, learned, learned_dense or learned_distilled");
  if (c.domain_id < 0 || c.domain_id > 232) {
    return InvalidArgumentError("domain_id: " + std::to_string(c.domain_id) + " is outside 0..232");
  }
  if (c.backend != "rule_based" && c.model_dir.empty()) {
    return InvalidArgumentError("model_dir: required by backend " + c.backend);
  }
  if (c.backend == "rule_based" && c.rule_based_config.empty()) {
    return InvalidArgumentError("rule_based_config: required by backend rule_based");
  }
  if (!c.partition.empty() && !msgs::IsPartitionName(c.partition)) {
    return InvalidArgumentError("partition: '" + c.partition + "' is not 1..64 letters, digits, '_', '-', '.' or '/'");
  }
  bool distribution = false;
  for (const auto& d : kRosDistributions) distribution |= d == c.ros_distribution;
  if (!distribution) {
    return InvalidArgumentError("ros_distribution: '" + c.ros_distribution + "' is not humble, iron or jazzy");
  }
  if (!IsRosNamespace(c.ros_namespace)) {
    return InvalidArgumentError("ros_namespace: '" + c.ros_namespace +
                                "' is not a ROS 2 namespace (\"/\" or \"/name/name\": letters, digits, '_')");
  }
  if (!(c.grid_resolution_m >= 0.01 && c.grid_resolution_m <= 10.0)) {
    return InvalidArgumentError("grid_resolution_m: " + std::to_string(c.grid_resolution_m) + " is outside 0.01..10 m");
  }
  if (c.grid_slices < 1 || c.grid_slices > 64) {
    return InvalidArgumentError("grid_slices: " + std::to_string(c.grid_slices) + " is outside 1..64");
  }
  if (!(c.shed_wait_factor >= 0.0 && c.shed_wait_factor <= 1000.0)) {
    return InvalidArgumentError("shed_wait_factor: " + std::to_string(c.shed_wait_factor) + " is outside 0..1000");
  }
  if (!(c.inline_max_compute_s >= 0.0 && c.inline_max_compute_s <= 1.0)) {
    return InvalidArgumentError("inline_max_compute_s: " + std::to_string(c.inline_max_compute_s) +
                                " is outside 0..1 s");
  }
  return Status::Ok();
}

Result<std::optional<int>> RosDomainId(const char* value) {
  if (value == nullptr || *value == '\0') return std::optional<int>();
  bool digits = true;
  for (const char* c = value; *c != '\0'; ++c) digits = digits && *c >= '0' && *c <= '9';
  char* end = nullptr;
  errno = 0;
  const long d = digits ? std::strtol(value, &end, 10) : -1;
  if (!digits || errno != 0 || d < 0 || d > 232) {
    return InvalidArgumentError(std::string("ROS_DOMAIN_ID: '") + value + "' is not an integer in 0..232");
  }
  return std::optional<int>(static_cast<int>(d));
}

Result<std::optional<int>> RosDomainIdFromEnvironment() { return RosDomainId(std::getenv("ROS_DOMAIN_ID")); }

}  // namespace curb::serving
