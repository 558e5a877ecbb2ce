// Includes curb/client/client.hpp from a target that links only curb::planner: must not compile (tests/unit/layering).
#include "curb/client/client.hpp"
