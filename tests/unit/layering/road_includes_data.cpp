// Includes curb/data/recording.hpp from a target that links only curb::road: must not compile (tests/unit/layering).
#include "curb/data/recording.hpp"
