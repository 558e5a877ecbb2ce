// curbd's typed configuration (config/curbd.yaml), read strictly: unknown keys, wrong types and
// out-of-range values are errors naming the file and key.
#pragma once

#include <optional>
#include <string>

#include "curb/core/config_reader.hpp"
#include "curb/core/status.hpp"
#include "curb/msgs/wire_limits.hpp"

namespace curb::serving {

struct CurbdConfig {
  /// Constraint backend: "rule_based", "learned", "learned_dense" or "learned_distilled" (the
  /// last needs a model directory with a distilled student, `curb distill`).
  std::string backend = "rule_based";
  /// Model directory of the learned backends (a relative path in a config file is resolved
  /// against the data root: curb/serving/install_paths.hpp).
  std::string model_dir = "models/default";
  /// Config of the rule_based backend.
  std::string rule_based_config = "config/rule_based.yaml";
  int domain_id = 0;  ///< DDS domain, 0..232.
  /// Fast DDS XML profile file ("" for Fast DDS's defaults).
  std::string fastdds_profile_file = "config/fastdds_production.xml";
  std::string participant_profile = "curb_participant";  ///< Profile name within the file.
  /// DDS partition of all of curbd's endpoints ("" = the default partition): replicas in
  /// different partitions serve different planners (msgs::ParticipantOptions::partition).
  std::string partition;
  int worker_threads = 2;           ///< Request workers, 1..64.
  int queue_capacity = 64;          ///< Waiting requests, 1..100000.
  /// Admission by expected wait (dds::ServerOptions::shed_wait_factor), in recent compute times
  /// of the request's service, 0..1000; 0 = shed only when the queue is full.
  double shed_wait_factor = 1.0;
  double default_deadline_s = 1.0;  ///< For requests without a deadline, 0.001..3600.
  double health_period_s = 1.0;     ///< Health publication period, 0.01..3600.
  double reply_match_timeout_s = 1.0;  ///< How long a reply is kept for a requester's reply reader to match, 0..60.
  /// Requests of a service whose recent compute time is at most this are answered on the
  /// receiving DDS thread when no other request waits (dds::ServerOptions::inline_max_compute_s),
  /// 0..1 s; 0 = never.
  double inline_max_compute_s = 0.015;
  std::string log_level = "info";   ///< debug, info, warning, error.
  /// ROS 2 distribution of the graph curbd announces itself in ("humble", "iron", "jazzy": the
  /// GID layout of ros_discovery_info differs), and curbd's node namespace ("/" or "/a/b").
  std::string ros_distribution = "humble";
  /// Cell size of the Nav2 grids curbd publishes (axis-aligned), m, 0.01..10.
  double grid_resolution_m = 0.5;
  /// Slices published as grids (0 on rt/curb/drivable_area/grid, k on .../grid/t<k>), 1..64.
  int grid_slices = 11;
  std::string ros_namespace = "/";
  msgs::WireLimits limits;          ///< Section `limits`.
};

/// Reads the config from YAML text; `origin` names it in messages.
Result<CurbdConfig> ParseCurbdConfig(const std::string& yaml_text, const std::string& origin);
/// Reads the config file (kNotFound when it cannot be read).
Result<CurbdConfig> LoadCurbdConfig(const std::string& path);
/// Checks a config assembled or overridden in code (the same ranges as the reader).
Status ValidateCurbdConfig(const CurbdConfig& config);

/// The DDS domain a ROS 2 process on this machine would use: the environment variable
/// ROS_DOMAIN_ID when it is set and not empty (as rcl reads it), nullopt otherwise. curbd and
/// the `curb` commands use it over the config's domain_id, and a --domain flag over both.
/// kInvalidArgument naming ROS_DOMAIN_ID when it is not an integer in 0..232.
/// `value` is the variable's value (nullptr: unset); the overload reads the environment.
Result<std::optional<int>> RosDomainId(const char* value);
Result<std::optional<int>> RosDomainIdFromEnvironment();

}  // namespace curb::serving
