// The details CSV of `curb eval --details`: one line per demonstration and method (EvalRow),
// read back by `curb pool`. Columns, after the header line:
//   window,ego_id,frame,method,solved,collision,collision_time_s,collision_object_id,off_road,
//   off_road_time_s,min_edge_clearance_m,start_off_road,start_collision,
//   latest_violation_time_s,ade_m,fde_m
// flags as 0 / 1, numbers in the stream's default format, ade_m and fde_m empty without
// displacement errors.
#pragma once

#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "curb/core/status.hpp"
#include "curb/learning/evaluation.hpp"

namespace curb::learning {

/// Writes `rows` as the details CSV (header line, then one line per row; ade_m and fde_m empty
/// without errors).
void WriteEvalDetails(std::span<const EvalRow> rows, std::ostream& out);

/// Reads a details CSV written by WriteEvalDetails. kNotFound when it cannot be opened;
/// kInvalidArgument naming file, line and column for another header, a wrong field count, a
/// field that is not a finite number or not 0/1, or an unsolved row with a collision;
/// kDataLoss on a read error. Empty lines are skipped.
Result<std::vector<EvalRow>> ReadEvalDetails(const std::string& path);

}  // namespace curb::learning
