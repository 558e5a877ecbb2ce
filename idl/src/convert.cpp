#include "curb/msgs/convert.hpp"

#include <algorithm>
#include <cmath>

#include "curb/msgs/wire.hpp"

namespace curb::msgs {

namespace {

std::string Idx(const std::string& field, size_t i) { return field + "[" + std::to_string(i) + "]"; }

Status NotFinite(const std::string& field, double v) {
  return InvalidArgumentError(field + ": not a finite number (" + std::to_string(v) + ")");
}

#define CURB_CHECK_FINITE(field, value)                                       \
  do {                                                                        \
    if (!std::isfinite(value)) return NotFinite(field, value);                \
  } while (false)

Status CheckCount(const std::string& field, size_t n, int limit) {
  if (n > static_cast<size_t>(limit)) {
    return ResourceExhaustedError(field + ": " + std::to_string(n) + " elements exceed the limit of " +
                                  std::to_string(limit));
  }
  return Status::Ok();
}

Status CheckString(const std::string& field, const std::string& s, int limit) {
  if (s.size() > static_cast<size_t>(limit)) {
    return ResourceExhaustedError(field + ": " + std::to_string(s.size()) + " characters exceed the limit of " +
                                  std::to_string(limit));
  }
  return Status::Ok();
}

void PointsToWire(const std::vector<TrajectoryPoint>& in, std::vector<wire::TrajectoryPoint>* out) {
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    auto& w = (*out)[i];
    w.t_s(in[i].t_s);
    w.x_m(in[i].x_m);
    w.y_m(in[i].y_m);
    w.yaw_rad(in[i].yaw_rad);
    w.speed_mps(in[i].speed_mps);
  }
}

Status PointsFromWire(const std::vector<wire::TrajectoryPoint>& in, const WireLimits& limits,
                      const std::string& field, std::vector<TrajectoryPoint>* out) {
  CURB_RETURN_IF_ERROR(CheckCount(field, in.size(), limits.max_trajectory_points));
  static constexpr const char* kNames[5] = {".t_s", ".x_m", ".y_m", ".yaw_rad", ".speed_mps"};
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    const auto& w = in[i];
    const double v[5] = {w.t_s(), w.x_m(), w.y_m(), w.yaw_rad(), w.speed_mps()};
    for (int k = 0; k < 5; ++k) {
      // The field's name is built only for the error (this loop runs for every pose).
      if (!std::isfinite(v[k])) return NotFinite(Idx(field, i) + kNames[k], v[k]);
    }
    (*out)[i] = {v[0], v[1], v[2], v[3], v[4]};
  }
  return Status::Ok();
}

void PolylineToWire(const Polyline& in, std::vector<wire::Point2>* out) {
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    (*out)[i].x_m(in[i].x());
    (*out)[i].y_m(in[i].y());
  }
}

Status PolylineFromWire(const std::vector<wire::Point2>& in, const WireLimits& limits, const std::string& field,
                        Polyline* out) {
  CURB_RETURN_IF_ERROR(CheckCount(field, in.size(), limits.max_polyline_points));
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    CURB_CHECK_FINITE(Idx(field, i) + ".x_m", in[i].x_m());
    CURB_CHECK_FINITE(Idx(field, i) + ".y_m", in[i].y_m());
    (*out)[i] = Vec2(in[i].x_m(), in[i].y_m());
  }
  return Status::Ok();
}

void AgentToWire(const AgentState& a, wire::ObjectState* w) {
  w->id(a.id);
  w->x_m(a.center_m.x());
  w->y_m(a.center_m.y());
  w->yaw_rad(a.yaw_rad);
  w->vx_mps(a.velocity_mps.x());
  w->vy_mps(a.velocity_mps.y());
  w->length_m(a.length_m);
  w->width_m(a.width_m);
  w->object_class(static_cast<uint8_t>(a.object_class));
  PointsToWire(a.future.points, &w->predicted_path());
}

Status AgentFromWire(const wire::ObjectState& w, const WireLimits& limits, const std::string& field,
                     bool read_path, AgentState* a) {
  CURB_CHECK_FINITE(field + ".x_m", w.x_m());
  CURB_CHECK_FINITE(field + ".y_m", w.y_m());
  CURB_CHECK_FINITE(field + ".yaw_rad", w.yaw_rad());
  CURB_CHECK_FINITE(field + ".vx_mps", w.vx_mps());
  CURB_CHECK_FINITE(field + ".vy_mps", w.vy_mps());
  CURB_CHECK_FINITE(field + ".length_m", w.length_m());
  CURB_CHECK_FINITE(field + ".width_m", w.width_m());
  if (!(w.length_m() > 0.0)) return InvalidArgumentError(field + ".length_m: must be > 0");
  if (!(w.width_m() > 0.0)) return InvalidArgumentError(field + ".width_m: must be > 0");
  if (w.object_class() > static_cast<uint8_t>(ObjectClass::kMotorcycle)) {
    return InvalidArgumentError(field + ".object_class: unknown class " + std::to_string(w.object_class()));
  }
  a->id = w.id();
  a->center_m = Vec2(w.x_m(), w.y_m());
  a->yaw_rad = w.yaw_rad();
  a->velocity_mps = Vec2(w.vx_mps(), w.vy_mps());
  a->length_m = w.length_m();
  a->width_m = w.width_m();
  a->object_class = static_cast<ObjectClass>(w.object_class());
  a->future.points.clear();
  if (read_path) {
    CURB_RETURN_IF_ERROR(PointsFromWire(w.predicted_path(), limits, field + ".predicted_path", &a->future.points));
  }
  return Status::Ok();
}

}  // namespace

wire::Time TimeToWire(double t_s) {
  wire::Time t;
  double sec = std::floor(t_s);
  long long nanos = std::llround((t_s - sec) * 1e9);
  if (nanos >= 1000000000LL) {
    sec += 1.0;
    nanos -= 1000000000LL;
  }
  t.sec(static_cast<int32_t>(sec));
  t.nanosec(static_cast<uint32_t>(nanos));
  return t;
}

double TimeFromWire(const wire::Time& t) { return static_cast<double>(t.sec()) + 1e-9 * t.nanosec(); }

void ToWire(const Scene& scene, wire::Scene* out) {
  out->header().stamp(TimeToWire(scene.stamp_s));
  out->header().frame_id(scene.frame_id);
  AgentToWire(scene.ego, &out->ego());
  out->objects().resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) AgentToWire(scene.objects[i], &out->objects()[i]);
  auto& road = out->road();
  PolylineToWire(scene.road.reference_line_m, &road.reference_line());
  road.markings().resize(scene.road.markings.size());
  for (size_t i = 0; i < scene.road.markings.size(); ++i) {
    road.markings()[i].type(static_cast<uint8_t>(scene.road.markings[i].type));
    PolylineToWire(scene.road.markings[i].points_m, &road.markings()[i].points());
  }
  PolylineToWire(scene.road.left_edge_m, &road.left_edge());
  PolylineToWire(scene.road.right_edge_m, &road.right_edge());
  road.speed_limit_mps(scene.road.speed_limit_mps);
}

Status FromWire(const wire::Scene& in, const WireLimits& limits, const std::string& field, Scene* out) {
  if (in.header().stamp().nanosec() >= 1000000000u) {
    return InvalidArgumentError(field + ".header.stamp.nanosec: " + std::to_string(in.header().stamp().nanosec()) +
                                " is not below 1e9");
  }
  CURB_RETURN_IF_ERROR(CheckString(field + ".header.frame_id", in.header().frame_id(), limits.max_string_length));
  out->stamp_s = TimeFromWire(in.header().stamp());
  out->frame_id = in.header().frame_id();
  CURB_RETURN_IF_ERROR(AgentFromWire(in.ego(), limits, field + ".ego", false, &out->ego));
  CURB_RETURN_IF_ERROR(CheckCount(field + ".objects", in.objects().size(), limits.max_objects));
  out->objects.resize(in.objects().size());
  for (size_t i = 0; i < in.objects().size(); ++i) {
    CURB_RETURN_IF_ERROR(AgentFromWire(in.objects()[i], limits, Idx(field + ".objects", i), true, &out->objects[i]));
  }
  const auto& road = in.road();
  const std::string rf = field + ".road";
  CURB_RETURN_IF_ERROR(PolylineFromWire(road.reference_line(), limits, rf + ".reference_line",
                                        &out->road.reference_line_m));
  if (road.reference_line().size() < 2) {
    return InvalidArgumentError(rf + ".reference_line: needs at least 2 points, has " +
                                std::to_string(road.reference_line().size()));
  }
  CURB_RETURN_IF_ERROR(CheckCount(rf + ".markings", road.markings().size(), limits.max_markings));
  out->road.markings.resize(road.markings().size());
  for (size_t i = 0; i < road.markings().size(); ++i) {
    const auto& m = road.markings()[i];
    if (m.type() > static_cast<uint8_t>(MarkingType::kRoadEdge)) {
      return InvalidArgumentError(Idx(rf + ".markings", i) + ".type: unknown marking type " + std::to_string(m.type()));
    }
    out->road.markings[i].type = static_cast<MarkingType>(m.type());
    CURB_RETURN_IF_ERROR(
        PolylineFromWire(m.points(), limits, Idx(rf + ".markings", i) + ".points", &out->road.markings[i].points_m));
  }
  CURB_RETURN_IF_ERROR(PolylineFromWire(road.left_edge(), limits, rf + ".left_edge", &out->road.left_edge_m));
  CURB_RETURN_IF_ERROR(PolylineFromWire(road.right_edge(), limits, rf + ".right_edge", &out->road.right_edge_m));
  CURB_CHECK_FINITE(rf + ".speed_limit_mps", road.speed_limit_mps());
  if (road.speed_limit_mps() < 0.0) return InvalidArgumentError(rf + ".speed_limit_mps: must be >= 0");
  out->road.speed_limit_mps = road.speed_limit_mps();
  return Status::Ok();
}

void ToWire(const std::vector<Trajectory>& candidates, std::vector<wire::Trajectory>* out) {
  out->resize(candidates.size());
  for (size_t i = 0; i < candidates.size(); ++i) PointsToWire(candidates[i].points, &(*out)[i].points());
}

Status FromWire(const std::vector<wire::Trajectory>& in, const WireLimits& limits, const std::string& field,
                std::vector<Trajectory>* out) {
  CURB_RETURN_IF_ERROR(CheckCount(field, in.size(), limits.max_candidates));
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    CURB_RETURN_IF_ERROR(PointsFromWire(in[i].points(), limits, Idx(field, i) + ".points", &(*out)[i].points));
  }
  return Status::Ok();
}

void ToWire(const DrivableMask& mask, wire::DrivableArea* out) {
  out->header().stamp(TimeToWire(mask.stamp_s));
  out->header().frame_id(mask.frame_id);
  out->rows(static_cast<uint32_t>(mask.spec.rows));
  out->cols(static_cast<uint32_t>(mask.spec.cols));
  out->resolution_m(mask.spec.resolution_m);
  out->slices().resize(mask.slices.size());
  for (size_t i = 0; i < mask.slices.size(); ++i) {
    const auto& s = mask.slices[i];
    auto& w = out->slices()[i];
    w.t_s(s.t_s);
    w.origin_x_m(s.origin.x_m);
    w.origin_y_m(s.origin.y_m);
    w.origin_yaw_rad(s.origin.yaw_rad);
    w.free_probability(s.free_probability);
  }
  out->ood_score(mask.ood_score);
  out->out_of_distribution(mask.out_of_distribution);
}

Status FromWire(const wire::DrivableArea& in, const WireLimits& limits, const std::string& field, DrivableMask* out) {
  if (in.header().stamp().nanosec() >= 1000000000u) {
    return InvalidArgumentError(field + ".header.stamp.nanosec: not below 1e9");
  }
  CURB_RETURN_IF_ERROR(CheckString(field + ".header.frame_id", in.header().frame_id(), limits.max_string_length));
  if (in.rows() == 0 || in.cols() == 0) {
    return InvalidArgumentError(field + ".rows/cols: " + std::to_string(in.rows()) + " x " +
                                std::to_string(in.cols()) + " is empty");
  }
  const uint64_t cells = static_cast<uint64_t>(in.rows()) * in.cols();
  if (cells > static_cast<uint64_t>(limits.max_grid_cells)) {
    return ResourceExhaustedError(field + ".rows*cols: " + std::to_string(cells) + " cells exceed the limit of " +
                                  std::to_string(limits.max_grid_cells));
  }
  CURB_CHECK_FINITE(field + ".resolution_m", in.resolution_m());
  if (!(in.resolution_m() > 0.0)) return InvalidArgumentError(field + ".resolution_m: must be > 0");
  CURB_RETURN_IF_ERROR(CheckCount(field + ".slices", in.slices().size(), limits.max_slices));
  CURB_CHECK_FINITE(field + ".ood_score", in.ood_score());
  out->stamp_s = TimeFromWire(in.header().stamp());
  out->frame_id = in.header().frame_id();
  out->spec.rows = static_cast<int>(in.rows());
  out->spec.cols = static_cast<int>(in.cols());
  out->spec.resolution_m = in.resolution_m();
  out->slices.resize(in.slices().size());
  for (size_t i = 0; i < in.slices().size(); ++i) {
    const auto& w = in.slices()[i];
    const std::string f = Idx(field + ".slices", i);
    CURB_CHECK_FINITE(f + ".t_s", w.t_s());
    CURB_CHECK_FINITE(f + ".origin_x_m", w.origin_x_m());
    CURB_CHECK_FINITE(f + ".origin_y_m", w.origin_y_m());
    CURB_CHECK_FINITE(f + ".origin_yaw_rad", w.origin_yaw_rad());
    if (w.free_probability().size() != cells) {
      return InvalidArgumentError(f + ".free_probability: " + std::to_string(w.free_probability().size()) +
                                  " values, expected rows * cols = " + std::to_string(cells));
    }
    auto& s = out->slices[i];
    s.t_s = w.t_s();
    s.origin = {w.origin_x_m(), w.origin_y_m(), w.origin_yaw_rad()};
    s.free_probability = w.free_probability();
  }
  out->ood_score = in.ood_score();
  out->out_of_distribution = in.out_of_distribution();
  return Status::Ok();
}

void ToWire(const std::vector<TrajectoryVerdict>& verdicts, std::vector<wire::Verdict>* out) {
  out->resize(verdicts.size());
  for (size_t i = 0; i < verdicts.size(); ++i) {
    const auto& v = verdicts[i];
    auto& w = (*out)[i];
    w.is_valid(v.is_valid);
    w.first_violation_index(v.first_violation_index);
    w.first_violation_time_s(v.first_violation_time_s);
    w.reason(static_cast<uint8_t>(v.reason));
    w.margin(v.margin);
  }
}

Status FromWire(const std::vector<wire::Verdict>& in, const std::string& field, std::vector<TrajectoryVerdict>* out) {
  out->resize(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    const auto& w = in[i];
    const std::string f = Idx(field, i);
    if (w.reason() > static_cast<uint8_t>(ViolationReason::kInvalidInput)) {
      return InvalidArgumentError(f + ".reason: unknown reason " + std::to_string(w.reason()));
    }
    CURB_CHECK_FINITE(f + ".first_violation_time_s", w.first_violation_time_s());
    // A margin may legitimately be +/-infinity (no obstacle in range); NaN is not.
    if (std::isnan(w.margin())) return NotFinite(f + ".margin", w.margin());
    auto& v = (*out)[i];
    v.is_valid = w.is_valid();
    v.first_violation_index = w.first_violation_index();
    v.first_violation_time_s = w.first_violation_time_s();
    v.reason = static_cast<ViolationReason>(w.reason());
    v.margin = w.margin();
  }
  return Status::Ok();
}

void ToWire(const ServiceHealth& health, wire::Health* out) {
  out->header().stamp(TimeToWire(health.stamp_s));
  out->header().frame_id("");
  out->state(static_cast<uint8_t>(health.state));
  out->backend(health.backend);
  out->model(health.model);
  out->scenes_received(health.scenes_received);
  out->scenes_dropped(health.scenes_dropped);
  out->areas_published(health.areas_published);
  out->requests_ok(health.requests_ok);
  out->requests_failed(health.requests_failed);
  out->requests_rejected(health.requests_rejected);
  out->requests_inline(health.requests_inline);
  out->samples_rejected(health.samples_rejected);
  out->replies_dropped(health.replies_dropped);
  out->queue_depth(health.queue_depth);
  out->queue_capacity(health.queue_capacity);
  out->uptime_s(health.uptime_s);
}

Status FromWire(const wire::Health& in, const WireLimits& limits, const std::string& field, ServiceHealth* out) {
  if (in.header().stamp().nanosec() >= 1000000000u) {
    return InvalidArgumentError(field + ".header.stamp.nanosec: " + std::to_string(in.header().stamp().nanosec()) +
                                " is not below 1e9");
  }
  if (in.state() > static_cast<uint8_t>(ServiceHealth::State::kShuttingDown)) {
    return InvalidArgumentError(field + ".state: unknown state " + std::to_string(in.state()));
  }
  CURB_RETURN_IF_ERROR(CheckString(field + ".backend", in.backend(), limits.max_string_length));
  CURB_RETURN_IF_ERROR(CheckString(field + ".model", in.model(), limits.max_string_length));
  CURB_CHECK_FINITE(field + ".uptime_s", in.uptime_s());
  out->state = static_cast<ServiceHealth::State>(in.state());
  out->backend = in.backend();
  out->model = in.model();
  out->scenes_received = in.scenes_received();
  out->scenes_dropped = in.scenes_dropped();
  out->areas_published = in.areas_published();
  out->requests_ok = in.requests_ok();
  out->requests_failed = in.requests_failed();
  out->requests_rejected = in.requests_rejected();
  out->requests_inline = in.requests_inline();
  out->samples_rejected = in.samples_rejected();
  out->replies_dropped = in.replies_dropped();
  out->queue_depth = in.queue_depth();
  out->queue_capacity = in.queue_capacity();
  out->uptime_s = in.uptime_s();
  out->stamp_s = TimeFromWire(in.header().stamp());
  return Status::Ok();
}

void ToWire(const Status& status, wire::Status* out) {
  out->code(static_cast<int32_t>(status.code()));
  out->message(status.ok() ? std::string(kOkMessage) : status.message());
}

Status FromWire(const wire::Status& in) {
  const StatusCode code = StatusCodeFromInt(in.code());
  if (code == StatusCode::kOk) return Status::Ok();
  return Status(code, in.message());
}

}  // namespace curb::msgs
