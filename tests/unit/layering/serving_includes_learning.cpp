// Includes curb/learning/trainers.hpp from a target that links only curb::serving and curb::dds: must not compile (tests/unit/layering).
#include "curb/learning/trainers.hpp"
