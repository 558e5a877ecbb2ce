// Includes curb/planner/constraint_oracle.hpp from a target that links only curb::core: must not compile (tests/unit/layering).
#include "curb/planner/constraint_oracle.hpp"
