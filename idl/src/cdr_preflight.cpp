#include "curb/msgs/cdr_preflight.hpp"

#include <cstring>

namespace curb::msgs {
namespace {

// A field's path in the message, rendered only when an error names it.
struct Path {
  const Path* parent = nullptr;
  const char* name = nullptr;  // nullptr: an element of the parent, at `index`
  std::uint64_t index = 0;

  Path Child(const char* child) const { return Path{this, child, 0}; }
  Path Element(std::uint64_t i) const { return Path{this, nullptr, i}; }

  // The root (no parent, no name) renders as "".
  std::string Render() const {
    if (parent == nullptr) return name != nullptr ? name : "";
    const std::string prefix = parent->Render();
    if (name == nullptr) return prefix + "[" + std::to_string(index) + "]";
    return prefix.empty() ? name : prefix + "." + name;
  }
};

// Reads the CDR body (after the encapsulation header; alignment is relative to its start).
class Walker {
 public:
  Walker(const std::uint8_t* body, std::size_t size, bool swap, const WireLimits& limits)
      : body_(body), size_(size), swap_(swap), limits_(limits) {}

  std::size_t position() const { return pos_; }

  Status Align(std::size_t n, const Path& path) {
    const std::size_t aligned = (pos_ + n - 1) / n * n;
    if (aligned > size_) return Truncated(path);
    pos_ = aligned;
    return Status::Ok();
  }

  // `n` bytes with alignment `align` (a primitive of size `align`, or an array of them).
  Status Skip(std::uint64_t n, std::size_t align, const Path& path) {
    CURB_RETURN_IF_ERROR(Align(align, path));
    if (n > size_ - pos_) return Truncated(path);
    pos_ += static_cast<std::size_t>(n);
    return Status::Ok();
  }

  Status U32(const Path& path, std::uint32_t* value) {
    CURB_RETURN_IF_ERROR(Align(4, path));
    if (size_ - pos_ < 4) return Truncated(path);
    std::uint32_t v;
    std::memcpy(&v, body_ + pos_, 4);
    if (swap_) v = __builtin_bswap32(v);
    pos_ += 4;
    *value = v;
    return Status::Ok();
  }

  Status Bool(const Path& path) {
    if (size_ - pos_ < 1) return Truncated(path);
    const std::uint8_t b = body_[pos_];
    if (b > 1) {
      return InvalidArgumentError(path.Render() + ": boolean byte " + std::to_string(b) + " at offset " +
                                  std::to_string(Offset()) + " is neither 0 nor 1");
    }
    ++pos_;
    return Status::Ok();
  }

  Status F64(const Path& path, int count = 1) { return Skip(8ull * static_cast<unsigned>(count), 8, path); }
  Status U8(const Path& path) { return Skip(1, 1, path); }

  // A string of at most `limit` characters; its text in `out` when given.
  Status String(const Path& path, int limit, std::string* out = nullptr) {
    std::uint32_t length = 0;  // including the terminating NUL
    CURB_RETURN_IF_ERROR(U32(path, &length));
    if (length > size_ - pos_) return PastTheEnd(path, length, 1);
    const std::uint64_t characters = length == 0 ? 0 : length - 1;
    if (characters > static_cast<std::uint64_t>(limit)) {
      return ResourceExhaustedError(path.Render() + ": " + std::to_string(characters) +
                                    " characters exceed the limit of " + std::to_string(limit));
    }
    if (out != nullptr) out->assign(reinterpret_cast<const char*>(body_ + pos_), static_cast<std::size_t>(characters));
    pos_ += length;
    return Status::Ok();
  }

  // The count of a sequence whose elements take at least `min_element_bytes` each: at most
  // `limit`, and not more elements than bytes left for them.
  Status Count(const Path& path, int limit, std::uint64_t min_element_bytes, std::uint32_t* count) {
    CURB_RETURN_IF_ERROR(U32(path, count));
    if (*count > static_cast<std::uint64_t>(limit)) {
      return ResourceExhaustedError(path.Render() + ": " + std::to_string(*count) + " elements exceed the limit of " +
                                    std::to_string(limit));
    }
    if (static_cast<std::uint64_t>(*count) * min_element_bytes > size_ - pos_) {
      return PastTheEnd(path, *count, min_element_bytes);
    }
    return Status::Ok();
  }

  // A sequence of `element_bytes`-sized elements of `align`-byte primitives (e.g. Point2: 16, 8).
  Status FixedSequence(const Path& path, int limit, std::uint64_t element_bytes, std::size_t align) {
    std::uint32_t count = 0;
    CURB_RETURN_IF_ERROR(Count(path, limit, element_bytes, &count));
    if (count == 0) return Status::Ok();
    return Skip(count * element_bytes, align, path);
  }

  // ---- the types ------------------------------------------------------------------------

  Status Time(const Path& p) {
    CURB_RETURN_IF_ERROR(Skip(4, 4, p.Child("sec")));
    return Skip(4, 4, p.Child("nanosec"));
  }

  Status Header(const Path& p) {
    CURB_RETURN_IF_ERROR(Time(p.Child("stamp")));
    return String(p.Child("frame_id"), limits_.max_string_length);
  }

  // TrajectoryPoint: t_s x_m y_m yaw_rad speed_mps (5 float64).
  Status Points(const Path& p) { return FixedSequence(p, limits_.max_trajectory_points, 40, 8); }
  // Point2: x_m y_m.
  Status Polyline(const Path& p) { return FixedSequence(p, limits_.max_polyline_points, 16, 8); }

  Status ObjectState(const Path& p) {
    CURB_RETURN_IF_ERROR(Skip(8, 8, p.Child("id")));
    CURB_RETURN_IF_ERROR(F64(p.Child("x_m"), 7));  // x y yaw vx vy length width
    CURB_RETURN_IF_ERROR(U8(p.Child("object_class")));
    return Points(p.Child("predicted_path"));
  }

  Status Road(const Path& p) {
    CURB_RETURN_IF_ERROR(Polyline(p.Child("reference_line")));
    const Path markings = p.Child("markings");
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(Count(markings, limits_.max_markings, 8, &n));  // type, pad, count
    for (std::uint32_t i = 0; i < n; ++i) {
      const Path m = markings.Element(i);
      CURB_RETURN_IF_ERROR(U8(m.Child("type")));
      CURB_RETURN_IF_ERROR(Polyline(m.Child("points")));
    }
    CURB_RETURN_IF_ERROR(Polyline(p.Child("left_edge")));
    CURB_RETURN_IF_ERROR(Polyline(p.Child("right_edge")));
    return F64(p.Child("speed_limit_mps"));
  }

  Status Scene(const Path& p) {
    CURB_RETURN_IF_ERROR(Header(p.Child("header")));
    CURB_RETURN_IF_ERROR(ObjectState(p.Child("ego")));
    const Path objects = p.Child("objects");
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(Count(objects, limits_.max_objects, 72, &n));  // id + 7 float64 + class + count
    for (std::uint32_t i = 0; i < n; ++i) CURB_RETURN_IF_ERROR(ObjectState(objects.Element(i)));
    return Road(p.Child("road"));
  }

  Status CheckRequest(PreflightInfo* info) {
    const Path root;
    CURB_RETURN_IF_ERROR(String(root.Child("request_id"), limits_.max_string_length, &info->request_id));
    CURB_RETURN_IF_ERROR(Scene(root.Child("scene")));
    const Path candidates = root.Child("candidates");
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(Count(candidates, limits_.max_candidates, 4, &n));
    for (std::uint32_t i = 0; i < n; ++i) CURB_RETURN_IF_ERROR(Points(candidates.Element(i).Child("points")));
    CURB_RETURN_IF_ERROR(Bool(root.Child("stop_at_first_violation")));
    CURB_RETURN_IF_ERROR(Bool(root.Child("relaxed")));
    return Time(root.Child("deadline"));
  }

  Status AreaRequest(PreflightInfo* info) {
    const Path root;
    CURB_RETURN_IF_ERROR(String(root.Child("request_id"), limits_.max_string_length, &info->request_id));
    CURB_RETURN_IF_ERROR(Scene(root.Child("scene")));
    return Time(root.Child("deadline"));
  }

  Status StatusField(const Path& p) {
    CURB_RETURN_IF_ERROR(Skip(4, 4, p.Child("code")));
    return String(p.Child("message"), kMaxStatusMessageLength);
  }

  Status CheckResponse(PreflightInfo* info) {
    const Path root;
    CURB_RETURN_IF_ERROR(String(root.Child("request_id"), limits_.max_string_length, &info->request_id));
    CURB_RETURN_IF_ERROR(StatusField(root.Child("status")));
    const Path verdicts = root.Child("verdicts");
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(Count(verdicts, limits_.max_candidates, 22, &n));  // 1 + 4 + 8 + 1 + 8
    for (std::uint32_t i = 0; i < n; ++i) {
      const Path v = verdicts.Element(i);
      CURB_RETURN_IF_ERROR(Bool(v.Child("is_valid")));
      CURB_RETURN_IF_ERROR(Skip(4, 4, v.Child("first_violation_index")));
      CURB_RETURN_IF_ERROR(F64(v.Child("first_violation_time_s")));
      CURB_RETURN_IF_ERROR(U8(v.Child("reason")));
      CURB_RETURN_IF_ERROR(F64(v.Child("margin")));
    }
    CURB_RETURN_IF_ERROR(F64(root.Child("queue_time_s")));
    return F64(root.Child("compute_time_s"));
  }

  Status DrivableArea(const Path& p) {
    CURB_RETURN_IF_ERROR(Header(p.Child("header")));
    CURB_RETURN_IF_ERROR(Skip(4, 4, p.Child("rows")));
    CURB_RETURN_IF_ERROR(Skip(4, 4, p.Child("cols")));
    CURB_RETURN_IF_ERROR(F64(p.Child("resolution_m")));
    const Path slices = p.Child("slices");
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(Count(slices, limits_.max_slices, 36, &n));  // 4 float64 + count
    for (std::uint32_t i = 0; i < n; ++i) {
      const Path s = slices.Element(i);
      CURB_RETURN_IF_ERROR(F64(s.Child("t_s"), 4));  // t origin_x origin_y origin_yaw
      CURB_RETURN_IF_ERROR(FixedSequence(s.Child("free_probability"), limits_.max_grid_cells, 1, 1));
    }
    CURB_RETURN_IF_ERROR(F64(p.Child("ood_score")));
    return Bool(p.Child("out_of_distribution"));
  }

  Status AreaResponse(PreflightInfo* info) {
    const Path root;
    CURB_RETURN_IF_ERROR(String(root.Child("request_id"), limits_.max_string_length, &info->request_id));
    CURB_RETURN_IF_ERROR(StatusField(root.Child("status")));
    return DrivableArea(root.Child("area"));
  }

  Status Health(const Path& p) {
    CURB_RETURN_IF_ERROR(Header(p.Child("header")));
    CURB_RETURN_IF_ERROR(U8(p.Child("state")));
    CURB_RETURN_IF_ERROR(String(p.Child("backend"), limits_.max_string_length));
    CURB_RETURN_IF_ERROR(String(p.Child("model"), limits_.max_string_length));
    // scenes_received .. requests_inline, samples_rejected, replies_dropped: 9 uint64.
    CURB_RETURN_IF_ERROR(Skip(72, 8, p.Child("scenes_received")));
    CURB_RETURN_IF_ERROR(Skip(4, 4, p.Child("queue_depth")));
    CURB_RETURN_IF_ERROR(Skip(4, 4, p.Child("queue_capacity")));
    return F64(p.Child("uptime_s"));
  }

  Status OccupancyGrid(const Path& p) {
    CURB_RETURN_IF_ERROR(Header(p.Child("header")));
    const Path info = p.Child("info");
    CURB_RETURN_IF_ERROR(Time(info.Child("map_load_time")));
    CURB_RETURN_IF_ERROR(Skip(4, 4, info.Child("resolution")));
    CURB_RETURN_IF_ERROR(Skip(4, 4, info.Child("width")));
    CURB_RETURN_IF_ERROR(Skip(4, 4, info.Child("height")));
    CURB_RETURN_IF_ERROR(F64(info.Child("origin"), 7));  // position xyz, orientation xyzw
    return FixedSequence(p.Child("data"), limits_.max_grid_cells, 1, 1);
  }

  // diagnostic_msgs/DiagnosticArray: statuses of level, name, message, hardware id and key-values.
  Status DiagnosticArray(const Path& p) {
    CURB_RETURN_IF_ERROR(Header(p.Child("header")));
    const Path statuses = p.Child("status");
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(Count(statuses, kMaxDiagnosticStatuses, 17, &n));  // level + 3 strings + count
    for (std::uint32_t i = 0; i < n; ++i) {
      const Path s = statuses.Element(i);
      CURB_RETURN_IF_ERROR(U8(s.Child("level")));
      CURB_RETURN_IF_ERROR(String(s.Child("name"), limits_.max_string_length));
      CURB_RETURN_IF_ERROR(String(s.Child("message"), kMaxStatusMessageLength));
      CURB_RETURN_IF_ERROR(String(s.Child("hardware_id"), limits_.max_string_length));
      const Path values = s.Child("values");
      std::uint32_t m = 0;
      CURB_RETURN_IF_ERROR(Count(values, kMaxDiagnosticValues, 8, &m));  // two strings
      for (std::uint32_t j = 0; j < m; ++j) {
        CURB_RETURN_IF_ERROR(String(values.Element(j).Child("key"), limits_.max_string_length));
        CURB_RETURN_IF_ERROR(String(values.Element(j).Child("value"), kMaxStatusMessageLength));
      }
    }
    return Status::Ok();
  }

 private:
  std::size_t Offset() const { return pos_ + 4; }  // in the sample, header included

  Status Truncated(const Path& path) const {
    return InvalidArgumentError(path.Render() + ": the sample ends at byte " + std::to_string(size_ + 4) +
                                " before this field (offset " + std::to_string(Offset()) + ")");
  }

  Status PastTheEnd(const Path& path, std::uint64_t count, std::uint64_t min_bytes) const {
    return InvalidArgumentError(path.Render() + ": " + std::to_string(count) + " elements of at least " +
                                std::to_string(min_bytes) + " bytes do not fit in the " +
                                std::to_string(size_ - pos_) + " bytes left of the sample (offset " +
                                std::to_string(Offset()) + ")");
  }

  const std::uint8_t* body_;
  std::size_t size_;
  bool swap_;
  const WireLimits& limits_;
  std::size_t pos_ = 0;
};

constexpr bool kHostIsLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

}  // namespace

Status PreflightSample(Endpoint endpoint, const std::uint8_t* data, std::size_t size, const WireLimits& limits,
                       PreflightInfo* info) {
  PreflightInfo local;
  PreflightInfo* out = info != nullptr ? info : &local;
  *out = PreflightInfo{};
  if (static_cast<std::int64_t>(size) > limits.max_sample_bytes) {
    return ResourceExhaustedError("sample: " + std::to_string(size) + " bytes exceed max_sample_bytes " +
                                  std::to_string(limits.max_sample_bytes));
  }
  if (data == nullptr || size < 4) {
    return InvalidArgumentError("sample: " + std::to_string(size) + " bytes cannot hold the 4-byte encapsulation header");
  }
  // Plain CDR only (XCDR1, as rmw_fastrtps and rmw_cyclonedds write final types): 0x00 0x00 big
  // endian, 0x00 0x01 little endian; bytes 2-3 are options.
  if (data[0] != 0 || data[1] > 1) {
    static constexpr char kHex[] = "0123456789abcdef";
    const std::string kind = {'0', 'x', kHex[data[0] >> 4], kHex[data[0] & 15], ' ', '0', 'x', kHex[data[1] >> 4],
                              kHex[data[1] & 15]};
    return InvalidArgumentError("sample: encapsulation " + kind + " is not plain CDR (0x00 0x00 or 0x00 0x01)");
  }
  const bool little = data[1] == 1;
  Walker w(data + 4, size - 4, little != kHostIsLittleEndian, limits);
  const Path root;
  Status status;
  switch (endpoint) {
    case Endpoint::kScene:
      status = w.Scene(root.Child("scene"));
      break;
    case Endpoint::kDrivableArea:
      status = w.DrivableArea(root.Child("drivable_area"));
      break;
    case Endpoint::kDrivableAreaGrid:
      status = w.OccupancyGrid(root.Child("grid"));
      break;
    case Endpoint::kHealth:
      status = w.Health(root.Child("health"));
      break;
    case Endpoint::kCheckRequest:
      status = w.CheckRequest(out);
      break;
    case Endpoint::kCheckReply:
      status = w.CheckResponse(out);
      break;
    case Endpoint::kGetAreaRequest:
      status = w.AreaRequest(out);
      break;
    case Endpoint::kGetAreaReply:
      status = w.AreaResponse(out);
      break;
    case Endpoint::kDiagnostics:
      status = w.DiagnosticArray(root.Child("diagnostics"));
      break;
  }
  out->bytes_walked = w.position() + 4;
  return status;
}

}  // namespace curb::msgs
