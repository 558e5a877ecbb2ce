#include "curb/learning/eval_details_csv.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <utility>

namespace curb::learning {
namespace {

constexpr const char* kDetailsHeader =
    "window,ego_id,frame,method,solved,collision,collision_time_s,collision_object_id,off_road,off_road_time_s,"
    "min_edge_clearance_m,start_off_road,start_collision,latest_violation_time_s,ade_m,fde_m";
constexpr int kDetailsColumns = 16;

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = line.find(',', begin);
    fields.push_back(line.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
    if (comma == std::string::npos) return fields;
    begin = comma + 1;
  }
}

}  // namespace

void WriteEvalDetails(std::span<const EvalRow> rows, std::ostream& out) {
  out << kDetailsHeader << '\n';
  for (const EvalRow& r : rows) {
    out << r.window << ',' << r.ego_id << ',' << r.frame << ',' << r.method << ',' << (r.solved ? 1 : 0) << ','
        << (r.collision ? 1 : 0) << ',' << r.collision_time_s << ',' << r.collision_object_id << ','
        << (r.off_road ? 1 : 0) << ',' << r.off_road_time_s << ',' << r.min_edge_clearance_m << ','
        << (r.start_off_road ? 1 : 0) << ',' << (r.start_collision ? 1 : 0) << ',' << r.latest_violation_time_s
        << ',';
    if (r.errors) out << r.errors->ade_m << ',' << r.errors->fde_m;
    else out << ',';
    out << '\n';
  }
}

Result<std::vector<EvalRow>> ReadEvalDetails(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError(path + ": cannot open the details CSV");
  std::string line;
  if (!std::getline(in, line) || line != kDetailsHeader) {
    return InvalidArgumentError(path + ":1: not a details CSV of this curb eval (expected the header \"" +
                                std::string(kDetailsHeader) + "\")");
  }
  std::vector<EvalRow> rows;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(line_number);
    const std::vector<std::string> f = SplitCsvLine(line);
    if (static_cast<int>(f.size()) != kDetailsColumns) {
      return InvalidArgumentError(where + ": " + std::to_string(f.size()) + " fields, expected " +
                                  std::to_string(kDetailsColumns));
    }
    const auto number = [&](int column, double& out) -> Status {
      char* end = nullptr;
      out = std::strtod(f[column].c_str(), &end);
      if (f[column].empty() || end != f[column].c_str() + f[column].size() || !std::isfinite(out)) {
        return InvalidArgumentError(where + ": column " + std::to_string(column + 1) + " '" + f[column] +
                                    "' is not a finite number");
      }
      return Status::Ok();
    };
    const auto integer = [&](int column, std::int64_t& out) -> Status {
      const std::string& text = f[column];
      const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
      if (text.empty() || ec != std::errc() || ptr != text.data() + text.size()) {
        return InvalidArgumentError(where + ": column " + std::to_string(column + 1) + " '" + text +
                                    "' is not an integer");
      }
      return Status::Ok();
    };
    const auto flag = [&](int column, bool& out) -> Status {
      if (f[column] != "0" && f[column] != "1") {
        return InvalidArgumentError(where + ": column " + std::to_string(column + 1) + " '" + f[column] +
                                    "' is not 0 or 1");
      }
      out = f[column] == "1";
      return Status::Ok();
    };
    EvalRow r;
    r.window = f[0];
    r.method = f[3];
    if (r.window.empty() || r.method.empty()) return InvalidArgumentError(where + ": empty window or method");
    std::int64_t frame = 0;
    CURB_RETURN_IF_ERROR(integer(1, r.ego_id));
    CURB_RETURN_IF_ERROR(integer(2, frame));
    if (frame < 0 || frame > std::numeric_limits<int>::max()) {
      return InvalidArgumentError(where + ": column 3 frame " + f[2] + " is out of range");
    }
    r.frame = static_cast<int>(frame);
    CURB_RETURN_IF_ERROR(flag(4, r.solved));
    CURB_RETURN_IF_ERROR(flag(5, r.collision));
    CURB_RETURN_IF_ERROR(number(6, r.collision_time_s));
    CURB_RETURN_IF_ERROR(integer(7, r.collision_object_id));
    CURB_RETURN_IF_ERROR(flag(8, r.off_road));
    CURB_RETURN_IF_ERROR(number(9, r.off_road_time_s));
    CURB_RETURN_IF_ERROR(number(10, r.min_edge_clearance_m));
    CURB_RETURN_IF_ERROR(flag(11, r.start_off_road));
    CURB_RETURN_IF_ERROR(flag(12, r.start_collision));
    CURB_RETURN_IF_ERROR(number(13, r.latest_violation_time_s));
    if (!f[14].empty() || !f[15].empty()) {
      DisplacementErrors e;
      CURB_RETURN_IF_ERROR(number(14, e.ade_m));
      CURB_RETURN_IF_ERROR(number(15, e.fde_m));
      r.errors = e;
    }
    if (!r.solved && (r.collision || r.off_road)) {
      return InvalidArgumentError(where + ": a row without a solution cannot collide or leave the road");
    }
    rows.push_back(std::move(r));
  }
  if (in.bad()) return DataLossError(path + ": read error");
  return rows;
}

}  // namespace curb::learning
