// CommonRoad 2020a scenario reader (see the contract in curb/data/recording.hpp).
#include <tinyxml2.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>

#include "readers.hpp"
#include "text_util.hpp"

namespace curb::data_internal {
namespace {

using tinyxml2::XMLElement;

constexpr double kTouchTol = 0.3;     // bounds closer than this are contiguous (edges)
constexpr double kCoverTol = 0.5;     // a lanelet covers s within this margin of its ends
constexpr double kJoinTol = 0.5;      // chained bounds: drop a first point this close to the last

struct Lanelet {
  std::int64_t id = 0;
  int line = 0;
  Polyline left;
  Polyline right;
  MarkingType left_marking = MarkingType::kUnknown;
  MarkingType right_marking = MarkingType::kUnknown;
  std::optional<std::int64_t> adj_left;   // same driving direction only
  std::optional<std::int64_t> adj_right;
  bool any_adjacent = false;              // any same-direction neighbour
  std::vector<std::int64_t> pred;
  std::vector<std::int64_t> succ;
  int lane_id = 0;
  bool opposite = false;                  // runs against the reference line
  FrenetPolyline left_f;
  FrenetPolyline right_f;
  double s_begin = 0.0;
  double s_end = 0.0;
};

class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {}

  std::string At(const XMLElement* e) const { return path_ + ":" + std::to_string(e->GetLineNum()); }

  Result<const XMLElement*> Child(const XMLElement* parent, const char* name) const {
    const XMLElement* c = parent->FirstChildElement(name);
    if (!c) return InvalidArgumentError(At(parent) + ": <" + parent->Name() + "> lacks required <" + name + ">");
    return c;
  }

  // Follows a path of child names ("position/point/x") and parses the element's text.
  Result<double> Number(const XMLElement* parent, const std::string& child_path) const {
    const XMLElement* e = parent;
    std::size_t start = 0;
    while (start <= child_path.size()) {
      const std::size_t slash = child_path.find('/', start);
      const std::string name = child_path.substr(start, slash == std::string::npos ? std::string::npos : slash - start);
      const XMLElement* c = e->FirstChildElement(name.c_str());
      if (!c) {
        return InvalidArgumentError(At(e) + ": <" + e->Name() + "> lacks required <" + name + "> (reading " +
                                    child_path + " of <" + parent->Name() + ">)");
      }
      e = c;
      if (slash == std::string::npos) break;
      start = slash + 1;
    }
    const char* text = e->GetText();
    const auto v = text ? ParseDouble(text) : std::nullopt;
    if (!v) {
      return InvalidArgumentError(At(e) + ": <" + child_path + "> of <" + parent->Name() + ">: '" +
                                  (text ? text : "") + "' is not a number");
    }
    if (!std::isfinite(*v)) {
      return InvalidArgumentError(At(e) + ": <" + child_path + "> of <" + parent->Name() + ">: '" + text +
                                  "' is not finite");
    }
    return *v;
  }

  Result<std::int64_t> IntAttribute(const XMLElement* e, const char* name) const {
    const char* text = e->Attribute(name);
    if (!text) return InvalidArgumentError(At(e) + ": <" + e->Name() + "> lacks attribute " + name);
    const auto v = ParseInteger(text);
    if (!v) return InvalidArgumentError(At(e) + ": <" + e->Name() + "> attribute " + name + "='" + text + "' is not an integer");
    return *v;
  }

  Result<Polyline> Bound(const XMLElement* lanelet, const char* name, MarkingType& marking) const {
    CURB_ASSIGN_OR_RETURN(const XMLElement* bound, Child(lanelet, name));
    Polyline pts;
    for (const XMLElement* p = bound->FirstChildElement("point"); p; p = p->NextSiblingElement("point")) {
      CURB_ASSIGN_OR_RETURN(const double x, Number(p, "x"));
      CURB_ASSIGN_OR_RETURN(const double y, Number(p, "y"));
      pts.emplace_back(x, y);
    }
    if (pts.size() < 2) {
      return InvalidArgumentError(At(bound) + ": <" + name + "> needs at least 2 <point>s, has " + std::to_string(pts.size()));
    }
    marking = MarkingType::kUnknown;
    if (const XMLElement* m = bound->FirstChildElement("lineMarking")) {
      const std::string v(Trim(m->GetText() ? m->GetText() : ""));
      if (v == "dashed" || v == "broad_dashed") marking = MarkingType::kDashed;
      else if (v == "solid" || v == "broad_solid") marking = MarkingType::kSolid;
      else if (v == "unknown" || v == "no_marking") marking = MarkingType::kUnknown;
      else return InvalidArgumentError(At(m) + ": unknown <lineMarking> '" + v + "'");
    }
    return pts;
  }

  Status Adjacent(const XMLElement* lanelet, const char* name, std::optional<std::int64_t>& out, bool& any) const {
    const XMLElement* e = lanelet->FirstChildElement(name);
    if (!e) return Status::Ok();
    CURB_ASSIGN_OR_RETURN(const std::int64_t ref, IntAttribute(e, "ref"));
    const char* dir = e->Attribute("drivingDir");
    if (!dir) return InvalidArgumentError(At(e) + ": <" + name + "> lacks attribute drivingDir");
    if (std::strcmp(dir, "same") == 0) {
      out = ref;
      any = true;
    } else if (std::strcmp(dir, "opposite") != 0) {
      return InvalidArgumentError(At(e) + ": <" + name + "> drivingDir='" + dir + "' (expected same or opposite)");
    }
    return Status::Ok();
  }

  Result<Lanelet> ParseLanelet(const XMLElement* e) const {
    Lanelet l;
    l.line = e->GetLineNum();
    CURB_ASSIGN_OR_RETURN(l.id, IntAttribute(e, "id"));
    CURB_ASSIGN_OR_RETURN(l.left, Bound(e, "leftBound", l.left_marking));
    CURB_ASSIGN_OR_RETURN(l.right, Bound(e, "rightBound", l.right_marking));
    CURB_RETURN_IF_ERROR(Adjacent(e, "adjacentLeft", l.adj_left, l.any_adjacent));
    CURB_RETURN_IF_ERROR(Adjacent(e, "adjacentRight", l.adj_right, l.any_adjacent));
    for (const XMLElement* p = e->FirstChildElement("predecessor"); p; p = p->NextSiblingElement("predecessor")) {
      CURB_ASSIGN_OR_RETURN(const std::int64_t ref, IntAttribute(p, "ref"));
      l.pred.push_back(ref);
    }
    for (const XMLElement* s = e->FirstChildElement("successor"); s; s = s->NextSiblingElement("successor")) {
      CURB_ASSIGN_OR_RETURN(const std::int64_t ref, IntAttribute(s, "ref"));
      l.succ.push_back(ref);
    }
    return l;
  }

  struct State {
    int time = 0;
    Vec2 position = Vec2::Zero();
    double orientation = 0.0;
    double velocity = 0.0;
    std::optional<double> acceleration;
    int line = 0;
  };

  Result<State> ParseState(const XMLElement* e) const {
    State s;
    s.line = e->GetLineNum();
    CURB_ASSIGN_OR_RETURN(const double t, Number(e, "time/exact"));
    if (t < 0.0 || t != std::floor(t) || t > 1e8) {
      return InvalidArgumentError(At(e) + ": <time><exact> must be a non-negative integer time step, got " + std::to_string(t));
    }
    s.time = static_cast<int>(t);
    CURB_ASSIGN_OR_RETURN(const double x, Number(e, "position/point/x"));
    CURB_ASSIGN_OR_RETURN(const double y, Number(e, "position/point/y"));
    s.position = Vec2(x, y);
    CURB_ASSIGN_OR_RETURN(s.orientation, Number(e, "orientation/exact"));
    CURB_ASSIGN_OR_RETURN(s.velocity, Number(e, "velocity/exact"));
    if (e->FirstChildElement("acceleration")) {
      CURB_ASSIGN_OR_RETURN(const double a, Number(e, "acceleration/exact"));
      s.acceleration = a;
    }
    return s;
  }

  Result<Track> ParseObstacle(const XMLElement* e) const {
    Track track;
    CURB_ASSIGN_OR_RETURN(track.vehicle_id, IntAttribute(e, "id"));
    track.source_vehicle_id = track.vehicle_id;
    CURB_ASSIGN_OR_RETURN(const XMLElement* type, Child(e, "type"));
    const std::string t(Trim(type->GetText() ? type->GetText() : ""));
    if (t == "car") track.object_class = ObjectClass::kCar;
    else if (t == "truck" || t == "bus") track.object_class = ObjectClass::kTruck;
    else if (t == "motorcycle") track.object_class = ObjectClass::kMotorcycle;
    else if (t.empty()) return InvalidArgumentError(At(type) + ": empty <type>");
    else track.object_class = ObjectClass::kUnknown;
    CURB_ASSIGN_OR_RETURN(const XMLElement* shape, Child(e, "shape"));
    if (!shape->FirstChildElement("rectangle")) {
      return InvalidArgumentError(At(shape) + ": dynamicObstacle " + std::to_string(track.vehicle_id) +
                                  ": only <rectangle> shapes are supported");
    }
    CURB_ASSIGN_OR_RETURN(track.length_m, Number(shape, "rectangle/length"));
    CURB_ASSIGN_OR_RETURN(track.width_m, Number(shape, "rectangle/width"));
    if (!(track.length_m > 0.0) || !(track.width_m > 0.0)) {
      return InvalidArgumentError(At(shape) + ": dynamicObstacle " + std::to_string(track.vehicle_id) +
                                  ": rectangle length and width must be > 0, got " + std::to_string(track.length_m) +
                                  " x " + std::to_string(track.width_m));
    }
    std::vector<State> states;
    CURB_ASSIGN_OR_RETURN(const XMLElement* init, Child(e, "initialState"));
    CURB_ASSIGN_OR_RETURN(State s0, ParseState(init));
    states.push_back(s0);
    if (const XMLElement* traj = e->FirstChildElement("trajectory")) {
      for (const XMLElement* st = traj->FirstChildElement("state"); st; st = st->NextSiblingElement("state")) {
        CURB_ASSIGN_OR_RETURN(State s, ParseState(st));
        const State& prev = states.back();
        if (s.time <= prev.time) {
          return InvalidArgumentError(path_ + ":" + std::to_string(s.line) + ": dynamicObstacle " +
                                      std::to_string(track.vehicle_id) + ": non-monotonic time step " +
                                      std::to_string(s.time) + " after " + std::to_string(prev.time));
        }
        if (s.time != prev.time + 1) {
          return InvalidArgumentError(path_ + ":" + std::to_string(s.line) + ": dynamicObstacle " +
                                      std::to_string(track.vehicle_id) + ": time step gap " + std::to_string(prev.time) +
                                      " -> " + std::to_string(s.time) + " (trajectory states must be consecutive)");
        }
        states.push_back(s);
      }
    }
    const int n = static_cast<int>(states.size());
    track.samples.resize(n);
    for (int i = 0; i < n; ++i) {
      const State& s = states[i];
      TrackSample& out = track.samples[i];
      out.frame = s.time;
      out.center_m = s.position;
      out.yaw_rad = s.orientation;
      out.speed_mps = s.velocity;
      out.velocity_mps = s.velocity * Vec2(std::cos(s.orientation), std::sin(s.orientation));
      if (s.acceleration) {
        out.accel_mps2 = *s.acceleration;
      } else if (n > 1) {
        const int a = std::max(0, i - 1);
        const int b = std::min(n - 1, i + 1);
        out.accel_mps2 = (states[b].velocity - states[a].velocity) / ((b - a) * dt_);
      }
    }
    return track;
  }

  double dt_ = 0.1;

 private:
  const std::string& path_;
};

Polyline Concatenate(const std::vector<const Polyline*>& parts) {
  Polyline out;
  for (const Polyline* p : parts) {
    for (std::size_t i = 0; i < p->size(); ++i) {
      if (i == 0 && !out.empty() && ((*p)[0] - out.back()).norm() < kJoinTol) continue;
      out.push_back((*p)[i]);
    }
  }
  return out;
}

// Chains of lanelets of the same lane id along successors.
std::vector<std::vector<std::int64_t>> Chains(const std::map<std::int64_t, Lanelet>& lanelets, int lane_id) {
  std::set<std::int64_t> members;
  for (const auto& [id, l] : lanelets) {
    if (l.lane_id == lane_id && !l.opposite) members.insert(id);
  }
  std::vector<std::vector<std::int64_t>> chains;
  std::set<std::int64_t> visited;
  const auto follow = [&](std::int64_t start) {
    std::vector<std::int64_t> chain;
    std::int64_t cur = start;
    while (!visited.count(cur)) {
      visited.insert(cur);
      chain.push_back(cur);
      std::optional<std::int64_t> next;
      for (std::int64_t s : lanelets.at(cur).succ) {
        if (members.count(s) && !visited.count(s)) {
          next = s;
          break;
        }
      }
      if (!next) break;
      cur = *next;
    }
    chains.push_back(chain);
  };
  for (std::int64_t id : members) {
    const auto& pred = lanelets.at(id).pred;
    const bool has_member_pred = std::any_of(pred.begin(), pred.end(), [&](std::int64_t p) { return members.count(p) > 0; });
    if (!has_member_pred) follow(id);
  }
  for (std::int64_t id : members) {
    if (!visited.count(id)) follow(id);  // cycles
  }
  return chains;
}

}  // namespace

Result<Recording> ParseCommonRoadXml(const std::string& content, const std::string& path, const LoadOptions& options) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(content.data(), content.size()) != tinyxml2::XML_SUCCESS) {
    return InvalidArgumentError(path + ":" + std::to_string(doc.ErrorLineNum()) + ": XML error: " + doc.ErrorStr());
  }
  Reader rd(path);
  const XMLElement* root = doc.RootElement();
  if (!root || std::strcmp(root->Name(), "commonRoad") != 0) {
    return InvalidArgumentError(path + ":" + std::to_string(root ? root->GetLineNum() : 1) +
                                ": root element is <" + (root ? root->Name() : "") + ">, expected <commonRoad>");
  }
  const char* version = root->Attribute("commonRoadVersion");
  if (!version || std::strcmp(version, "2020a") != 0) {
    return InvalidArgumentError(rd.At(root) + ": commonRoadVersion='" + (version ? version : "") +
                                "', only 2020a is supported");
  }
  const char* dt_text = root->Attribute("timeStepSize");
  const auto dt = dt_text ? ParseDouble(dt_text) : std::nullopt;
  if (!dt || !std::isfinite(*dt) || *dt <= 0.0) {
    return InvalidArgumentError(rd.At(root) + ": attribute timeStepSize='" + (dt_text ? dt_text : "") +
                                "' must be a positive number");
  }
  rd.dt_ = *dt;

  // Lanelets.
  std::map<std::int64_t, Lanelet> lanelets;
  for (const XMLElement* e = root->FirstChildElement("lanelet"); e; e = e->NextSiblingElement("lanelet")) {
    CURB_ASSIGN_OR_RETURN(Lanelet l, rd.ParseLanelet(e));
    const std::int64_t id = l.id;
    if (!lanelets.emplace(id, std::move(l)).second) {
      return InvalidArgumentError(rd.At(e) + ": duplicate lanelet id " + std::to_string(id));
    }
  }
  if (lanelets.empty()) return InvalidArgumentError(rd.At(root) + ": no <lanelet>: the road is unknown");
  for (const auto& [id, l] : lanelets) {
    std::vector<std::int64_t> refs = l.pred;
    refs.insert(refs.end(), l.succ.begin(), l.succ.end());
    if (l.adj_left) refs.push_back(*l.adj_left);
    if (l.adj_right) refs.push_back(*l.adj_right);
    for (std::int64_t r : refs) {
      if (!lanelets.count(r)) {
        return InvalidArgumentError(path + ":" + std::to_string(l.line) + ": lanelet " + std::to_string(id) +
                                    " references lanelet " + std::to_string(r) + ", which does not exist");
      }
    }
  }
  // Lane ids.
  const bool any_adjacency = std::any_of(lanelets.begin(), lanelets.end(), [](const auto& kv) { return kv.second.any_adjacent; });
  for (auto& [id, l] : lanelets) {
    if (!any_adjacency) {
      l.lane_id = 1;
    } else if (!l.any_adjacent) {
      const bool p = !l.pred.empty();
      const bool s = !l.succ.empty();
      l.lane_id = s && !p ? 7 : (p && !s ? 8 : 0);
    } else {
      int n = 1;
      std::int64_t cur = id;
      while (lanelets.at(cur).adj_left) {
        cur = *lanelets.at(cur).adj_left;
        if (++n > static_cast<int>(lanelets.size())) {
          return InvalidArgumentError(path + ":" + std::to_string(l.line) + ": lanelet " + std::to_string(id) +
                                      ": adjacentLeft references form a cycle");
        }
      }
      l.lane_id = n;
    }
  }
  // Every bound within RoadModel's limit before the per-metre work below (densifying the bounds,
  // the edges' envelope), which a huge coordinate would otherwise make endless.
  for (const auto& [id, l] : lanelets) {
    for (const Polyline* b : {&l.left, &l.right}) {
      double len = 0.0;
      for (std::size_t i = 1; i < b->size(); ++i) len += ((*b)[i] - (*b)[i - 1]).norm();
      if (!(len <= kMaxPolylineLengthM)) {
        return InvalidArgumentError(path + ":" + std::to_string(l.line) + ": lanelet " + std::to_string(id) +
                                    ": a bound is longer than " + std::to_string(static_cast<int>(kMaxPolylineLengthM)) +
                                    " m");
      }
    }
  }
  // Reference line: the longest chain of lane-1 left bounds.
  std::vector<std::int64_t> ref_chain;
  double ref_len = -1.0;
  for (const auto& chain : Chains(lanelets, 1)) {
    double len = 0.0;
    for (std::int64_t id : chain) {
      const Polyline& b = lanelets.at(id).left;
      for (std::size_t i = 1; i < b.size(); ++i) len += (b[i] - b[i - 1]).norm();
    }
    if (len > ref_len) {
      ref_len = len;
      ref_chain = chain;
    }
  }
  std::vector<const Polyline*> ref_parts;
  for (std::int64_t id : ref_chain) ref_parts.push_back(&lanelets.at(id).left);
  const Polyline ref_line = Concatenate(ref_parts);
  if (!(ref_len <= kMaxPolylineLengthM)) {
    return InvalidArgumentError(path + ": reference line (left bound of lane 1) is longer than " +
                                std::to_string(static_cast<int>(kMaxPolylineLengthM)) + " m");
  }
  CURB_ASSIGN_OR_RETURN_CTX(const ReferencePath ref_path, ReferencePath::Create(ref_line),
                            path + ": reference line (left bound of lane 1)");
  for (auto& [id, l] : lanelets) {
    l.left_f = ToFrenetPolyline(ref_path, l.left);
    l.right_f = ToFrenetPolyline(ref_path, l.right);
    const FrenetPoint a = ref_path.ToFrenet(l.left.front());
    const FrenetPoint b = ref_path.ToFrenet(l.left.back());
    l.opposite = b.s_m <= a.s_m || l.left_f.size() < 2 || l.right_f.size() < 2;
    if (!l.opposite) {
      l.s_begin = std::max(l.left_f.front().s_m, l.right_f.front().s_m);
      l.s_end = std::min(l.left_f.back().s_m, l.right_f.back().s_m);
      l.opposite = !(l.s_end > l.s_begin);
    }
  }

  RoadGeometry geometry;
  geometry.reference_line_m = ref_line;
  geometry.speed_limit_mps = options.speed_limit_mps;
  std::vector<Lane> lanes;
  std::set<int> lane_ids;
  for (const auto& [id, l] : lanelets) lane_ids.insert(l.lane_id);
  for (int lane_id : lane_ids) {
    for (const auto& chain : Chains(lanelets, lane_id)) {
      if (chain.empty()) continue;
      std::vector<const Polyline*> left;
      std::vector<const Polyline*> right;
      for (std::int64_t id : chain) {
        left.push_back(&lanelets.at(id).left);
        right.push_back(&lanelets.at(id).right);
      }
      Lane lane;
      lane.lane_id = lane_id;
      lane.left_bound_m = Concatenate(left);
      lane.right_bound_m = Concatenate(right);
      lane.left_marking = lanelets.at(chain.front()).left_marking;
      lane.right_marking = lanelets.at(chain.front()).right_marking;
      lanes.push_back(std::move(lane));
      // Dividers: right bounds of lanelets with a same-direction right neighbour, chained
      // while the line type stays the same; merge/diverge pieces contribute both bounds.
      const bool isolated = any_adjacency && !lanelets.at(chain.front()).any_adjacent;
      if (isolated) {
        for (std::int64_t id : chain) {
          const Lanelet& l = lanelets.at(id);
          geometry.markings.push_back({l.left, l.left_marking});
          geometry.markings.push_back({l.right, l.right_marking});
        }
        continue;
      }
      std::vector<const Polyline*> run;
      MarkingType run_type = MarkingType::kUnknown;
      const auto flush = [&]() {
        if (!run.empty()) geometry.markings.push_back({Concatenate(run), run_type});
        run.clear();
      };
      for (std::int64_t id : chain) {
        const Lanelet& l = lanelets.at(id);
        if (!l.adj_right) {
          flush();
          continue;
        }
        if (!run.empty() && l.right_marking != run_type) flush();
        run_type = l.right_marking;
        run.push_back(&l.right);
      }
      flush();
    }
  }
  // Road edges: envelope of the contiguous carriageway, every metre of s.
  {
    const double len = ref_path.length_m();
    const int steps = std::max(1, static_cast<int>(std::ceil(len)));
    struct Interval {
      double left;
      double right;
      bool lane1;
    };
    std::vector<Interval> at;
    for (int k = 0; k <= steps; ++k) {
      const double s = std::min(len, static_cast<double>(k));
      at.clear();
      for (const auto& [id, l] : lanelets) {
        if (l.opposite || s < l.s_begin - kCoverTol || s > l.s_end + kCoverTol) continue;
        at.push_back({*InterpolateD(l.left_f, s), *InterpolateD(l.right_f, s), l.lane_id == 1});
      }
      if (at.empty()) continue;
      std::sort(at.begin(), at.end(), [](const Interval& a, const Interval& b) { return a.left > b.left; });
      auto start = std::find_if(at.begin(), at.end(), [](const Interval& i) { return i.lane1; });
      if (start == at.end()) start = at.begin();
      const double left = start->left;
      double right = start->right;
      for (auto it = start + 1; it != at.end(); ++it) {
        if (it->right >= right) continue;
        if (it->left < right - kTouchTol) break;
        right = it->right;
      }
      geometry.left_edge_m.push_back(ref_path.ToCartesian({s, left}));
      geometry.right_edge_m.push_back(ref_path.ToCartesian({s, right}));
    }
  }
  CURB_ASSIGN_OR_RETURN_CTX(RoadModel road, RoadModel::Create(std::move(geometry), std::move(lanes)), path);

  Recording rec;
  rec.source_path = path;
  rec.window_name = FileStem(path);
  rec.format = RecordingFormat::kCommonRoadXml;
  rec.dt_s = *dt;
  rec.road = std::move(road);
  std::set<std::int64_t> ids;
  int max_time = -1;
  for (const XMLElement* e = root->FirstChildElement("dynamicObstacle"); e; e = e->NextSiblingElement("dynamicObstacle")) {
    CURB_ASSIGN_OR_RETURN(Track t, rd.ParseObstacle(e));
    if (!ids.insert(t.vehicle_id).second) {
      return InvalidArgumentError(rd.At(e) + ": duplicate dynamicObstacle id " + std::to_string(t.vehicle_id));
    }
    max_time = std::max(max_time, t.last_frame());
    rec.num_rows += t.samples.size();
    rec.tracks.push_back(std::move(t));
  }
  if (rec.tracks.empty()) return InvalidArgumentError(rd.At(root) + ": no <dynamicObstacle>");
  std::sort(rec.tracks.begin(), rec.tracks.end(),
            [](const Track& a, const Track& b) { return a.vehicle_id < b.vehicle_id; });
  rec.num_frames = max_time + 1;
  rec.first_file_frame = 0;
  ComputeFrenet(rec);
  for (Track& t : rec.tracks) {
    for (TrackSample& s : t.samples) s.lane_id = rec.road.LaneIdAt(s.s_m, s.d_m);
  }
  // The removed planning-problem vehicle (exact point states only).
  if (const XMLElement* pp = root->FirstChildElement("planningProblem")) {
    if (const XMLElement* init = pp->FirstChildElement("initialState")) {
      const auto x = rd.Number(init, "position/point/x");
      const auto y = rd.Number(init, "position/point/y");
      const auto yaw = rd.Number(init, "orientation/exact");
      const auto v = rd.Number(init, "velocity/exact");
      if (x.ok() && y.ok() && yaw.ok() && v.ok()) {
        MissingVehicle ego;
        ego.source = "planningProblem";
        ego.center_m = Vec2(*x, *y);
        ego.yaw_rad = *yaw;
        ego.speed_mps = *v;
        const FrenetPoint f = rec.road.reference().ToFrenet(ego.center_m);
        ego.lane_id = rec.road.LaneIdAt(f.s_m, f.d_m);
        rec.missing_ego = ego;
      }
    }
  }
  return rec;
}

}  // namespace curb::data_internal
