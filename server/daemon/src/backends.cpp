#include "curb/daemon/backends.hpp"

#include <malloc.h>

#include "curb/model/learned_oracle.hpp"
#include "curb/model/networks.hpp"
#include "curb/planner/rule_based_oracle.hpp"

namespace curb::daemon {

Result<std::unique_ptr<ConstraintOracle>> MakeBackend(const CurbdConfig& config) {
  if (config.backend == "rule_based") {
    CURB_ASSIGN_OR_RETURN(RuleBasedConfig rb, LoadRuleBasedConfig(config.rule_based_config));
    CURB_ASSIGN_OR_RETURN(RuleBasedOracle oracle, RuleBasedOracle::Create(rb));
    return std::unique_ptr<ConstraintOracle>(std::make_unique<RuleBasedOracle>(std::move(oracle)));
  }
  if (config.backend == "learned" || config.backend == "learned_dense") {
    return model::LoadLearnedOracle(config.model_dir, config.backend);
  }
  return InvalidArgumentError("backend: unknown backend '" + config.backend + "'");
}

void ConfigureServingProcess() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

void PrepareBackendThread(const CurbdConfig& config) {
  if (config.backend == "learned" || config.backend == "learned_dense") model::ConfigureTorchThreads(1);
}

}  // namespace curb::daemon
