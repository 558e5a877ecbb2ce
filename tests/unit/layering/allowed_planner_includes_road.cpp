// Includes curb/road/road_model.hpp from a target that links only curb::planner: the positive control, must compile (tests/unit/layering).
#include "curb/road/road_model.hpp"
