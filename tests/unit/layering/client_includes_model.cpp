// Includes curb/model/learned_oracle.hpp from a target that links only curb::client: must not compile (tests/unit/layering).
#include "curb/model/learned_oracle.hpp"
