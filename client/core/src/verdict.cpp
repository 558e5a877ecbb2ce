#include "curb/core/verdict.hpp"

namespace curb {

const char* ViolationReasonName(ViolationReason reason) {
  switch (reason) {
    case ViolationReason::kNone: return "none";
    case ViolationReason::kOffRoad: return "off_road";
    case ViolationReason::kCollision: return "collision";
    case ViolationReason::kTimeGap: return "time_gap";
    case ViolationReason::kLearnedConstraint: return "learned_constraint";
    case ViolationReason::kOutsideGrid: return "outside_grid";
    case ViolationReason::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

}  // namespace curb
