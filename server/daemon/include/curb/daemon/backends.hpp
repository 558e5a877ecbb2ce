// curbd's constraint backends: one ConstraintOracle instance per thread that uses it.
#pragma once

#include <memory>
#include <string>

#include "curb/core/status.hpp"
#include "curb/daemon/curbd_config.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb::daemon {

/// Creates one oracle of the configured backend: RuleBasedOracle from config.rule_based_config,
/// or the learned model of config.model_dir ("learned" / "learned_dense"). Errors name the file
/// (kNotFound for a missing model or config, kFailedPrecondition / kDataLoss for an incompatible
/// or corrupt model, kInvalidArgument for a bad config).
Result<std::unique_ptr<ConstraintOracle>> MakeBackend(const CurbdConfig& config);

}  // namespace curb::daemon
