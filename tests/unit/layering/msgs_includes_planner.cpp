// Includes curb/planner/constraint_oracle.hpp from a target that links only curb::msgs: must not compile (tests/unit/layering).
#include "curb/planner/constraint_oracle.hpp"
