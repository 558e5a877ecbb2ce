// Writes the binary seeds of the fuzz corpora (run by tests/fuzz/make_corpus.sh; its output is
// committed):
//   corpus/dds/<endpoint>_<n>: real samples of every endpoint, serialized by the generated type
//     supports from real NGSIM scenes (the reference planner's candidates, the rule-based
//     backend's verdicts and drivable area), each behind the selector byte of fuzz_dds.cpp;
//   data/small_model/: a model directory with the small networks of
//     tests/unit/support/small_model_metadata.hpp (small_model.cpp, torch::manual_seed(1));
//   corpus/model_dir/: its model.yaml and weight files behind the selector of fuzz_model_dir.cpp.
// Usage: curb_fuzz_make_corpus OUT_DIR (tests/fuzz)
#include <algorithm>
#include <cstdio>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/msgs/convert.hpp"
#include "curb/msgs/occupancy_grid.hpp"
#include "curb/msgs/sample_decoder.hpp"
#include "curb/planner/frenet_planner.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/msg/DrivableAreaPubSubTypes.h"
#include "curb_msgs/msg/HealthPubSubTypes.h"
#include "curb_msgs/msg/ScenePubSubTypes.h"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curb_msgs/srv/GetDrivableAreaPubSubTypes.h"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"

namespace curb::fuzz {
Status WriteSmallModel(const std::string& dir);  // small_model.cpp (compiled by GCC: libtorch)
}

namespace {

namespace fs = std::filesystem;
namespace msgs = curb::msgs;
using Bytes = std::vector<std::uint8_t>;

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "curb_fuzz_make_corpus: %s\n", what.c_str());
  std::exit(1);
}

template <typename T>
T OrDie(curb::Result<T> r, const std::string& what) {
  if (!r.ok()) Die(what + ": " + r.status().ToString());
  return std::move(r).value();
}

template <typename PubSubType, typename T>
Bytes Serialize(const T& value) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&value))());
  if (!type.serialize(const_cast<T*>(&value), &payload)) Die("serialize failed");
  return Bytes(payload.data, payload.data + payload.length);
}

void Write(const fs::path& path, std::uint8_t selector, const Bytes& body) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (selector != 0xff) out.put(static_cast<char>(selector));
  out.write(reinterpret_cast<const char*>(body.data()), static_cast<std::streamsize>(body.size()));
  if (!out) Die("cannot write " + path.string());
  std::printf("%8zu %s\n", body.size() + (selector != 0xff ? 1 : 0), path.string().c_str());
}

Bytes ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Die("cannot read " + path.string());
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Selector byte of fuzz_dds.cpp: the endpoint's index.
std::uint8_t Sel(msgs::Endpoint e) { return static_cast<std::uint8_t>(e); }

// An ordinary little-endian sample with rmw_cyclonedds's request header (client id, sequence
// number) put after its encapsulation, as its CDR writer does.
Bytes WithRequestHeader(const Bytes& plain, std::uint64_t guid, std::int64_t seq) {
  Bytes out(plain.begin(), plain.begin() + 4);
  for (std::uint64_t v : {guid, static_cast<std::uint64_t>(seq)}) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  out.insert(out.end(), plain.begin() + 4, plain.end());
  return out;
}

// The road of a scene clipped to x in [ego - behind_m, ego + ahead_m] (the NGSIM frame: x along
// the road), as a planner with a local map sends it: SceneAt gives the whole recording's road
// (~600 m), whose road model costs the fuzzer most of its time per input.
void CropRoad(curb::Scene& scene, double behind_m, double ahead_m) {
  const double x0 = scene.ego.center_m.x() - behind_m;
  const double x1 = scene.ego.center_m.x() + ahead_m;
  const auto clip = [&](curb::Polyline& line) {
    curb::Polyline out;
    for (std::size_t i = 0; i < line.size(); ++i) {
      if (i > 0) {
        const curb::Vec2 a = line[i - 1], b = line[i];
        std::vector<double> ts;
        for (double bound : {x0, x1}) {
          if ((a.x() - bound) * (b.x() - bound) < 0.0) ts.push_back((bound - a.x()) / (b.x() - a.x()));
        }
        std::sort(ts.begin(), ts.end());
        for (double t : ts) out.push_back(a + (b - a) * t);
      }
      if (line[i].x() >= x0 && line[i].x() <= x1) out.push_back(line[i]);
    }
    if (out.size() >= 2) line = std::move(out);
  };
  clip(scene.road.reference_line_m);
  clip(scene.road.left_edge_m);
  clip(scene.road.right_edge_m);
  for (auto& m : scene.road.markings) clip(m.points_m);
}

void DdsCorpus(const fs::path& out) {
  const std::string src = CURB_SOURCE_DIR;
  const auto planner = OrDie(curb::FrenetPlanner::Create(OrDie(curb::LoadPlannerConfig(src + "/config/planner.yaml"), "planner")), "planner");
  auto oracle = OrDie(curb::RuleBasedOracle::Create(OrDie(curb::LoadRuleBasedConfig(src + "/config/rule_based.yaml"), "rule_based")), "oracle");
  // Two scenes of different windows: the first usable frame of the 5th and the 40th track.
  struct Pick { const char* file; int track; };
  const Pick picks[] = {{"us101_crwin_02.csv", 5}, {"us101_crwin_13.csv", 40}};
  int n = 0;
  for (const Pick& pick : picks) {
    const auto rec = OrDie(curb::LoadRecording(src + "/data/ngsim/" + pick.file), pick.file);
    const curb::Track& track = rec.tracks.at(static_cast<std::size_t>(pick.track));
    curb::DemonstrationConfig dc;
    bool done = false;
    for (int frame = track.first_frame(); frame <= track.last_frame() && !done; frame += 10) {
      auto scene = curb::SceneAt(rec, track.vehicle_id, frame, dc);
      if (!scene.ok()) continue;
      if (n == 0) CropRoad(*scene, 40.0, 160.0);  // the first scene with a local road, the second whole
      auto road = curb::RoadModel::Create(scene->road);
      if (!road.ok()) continue;
      auto candidates = planner.Candidates(*scene, *road);
      if (!candidates.ok()) continue;
      done = true;
      ++n;
      const std::string k = std::to_string(n);
      msgs::wire::Scene wscene;
      msgs::ToWire(*scene, &wscene);
      const Bytes scene_bytes = Serialize<curb_msgs::msg::dds_::Scene_PubSubType>(wscene);
      Write(out / "dds" / ("scene_" + k), Sel(msgs::Endpoint::kScene), scene_bytes);

      // A few candidates keep the seed small (91 x 51 poses would be ~220 KB).
      std::vector<curb::Trajectory> trajs;
      for (std::size_t i = 0; i < candidates->size() && trajs.size() < 4; i += 23) trajs.push_back((*candidates)[i].trajectory);
      curb_msgs::srv::dds_::CheckTrajectories_Request_ check;
      check.request_id("planner-42.1-" + k);
      check.scene(wscene);
      msgs::ToWire(trajs, &check.candidates());
      check.deadline(msgs::TimeToWire(scene->stamp_s + 0.2));
      check.stop_at_first_violation(n == 1);
      check.relaxed(n == 2);
      const Bytes check_bytes = Serialize<curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType>(check);
      Write(out / "dds" / ("check_request_" + k), Sel(msgs::Endpoint::kCheckRequest), check_bytes);
      // The same request as an rmw_cyclonedds client writes it (selector bit 3): the request
      // header after the encapsulation.
      Write(out / "dds" / ("check_request_rmw_cyclonedds_" + k), static_cast<std::uint8_t>(Sel(msgs::Endpoint::kCheckRequest) | 8),
            WithRequestHeader(check_bytes, 0x1122334455667788ULL + n, n));

      curb_msgs::srv::dds_::GetDrivableArea_Request_ area_request;
      area_request.request_id("planner-42.1-a" + k);
      area_request.scene(wscene);
      area_request.deadline(msgs::TimeToWire(scene->stamp_s + 0.2));
      const Bytes area_request_bytes = Serialize<curb_msgs::srv::dds_::GetDrivableArea_Request_PubSubType>(area_request);
      Write(out / "dds" / ("area_request_" + k), Sel(msgs::Endpoint::kGetAreaRequest), area_request_bytes);
      Write(out / "dds" / ("area_request_rmw_cyclonedds_" + k), static_cast<std::uint8_t>(Sel(msgs::Endpoint::kGetAreaRequest) | 8),
            WithRequestHeader(area_request_bytes, 0x1122334455667788ULL + n, 100 + n));

      auto verdicts = OrDie(oracle.Check(*scene, *road, trajs, {}), "check");
      curb_msgs::srv::dds_::CheckTrajectories_Response_ check_reply;
      check_reply.request_id(check.request_id());
      msgs::ToWire(curb::Status::Ok(), &check_reply.status());
      msgs::ToWire(verdicts, &check_reply.verdicts());
      check_reply.queue_time_s(1e-4);
      check_reply.compute_time_s(3e-4);
      Write(out / "dds" / ("check_reply_" + k), Sel(msgs::Endpoint::kCheckReply),
            Serialize<curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType>(check_reply));

      auto mask = OrDie(oracle.DrivableArea(*scene, *road), "drivable area");
      curb_msgs::srv::dds_::GetDrivableArea_Response_ area_reply;
      area_reply.request_id(area_request.request_id());
      msgs::ToWire(curb::Status::Ok(), &area_reply.status());
      msgs::ToWire(mask, &area_reply.area());
      Write(out / "dds" / ("area_reply_" + k), Sel(msgs::Endpoint::kGetAreaReply),
            Serialize<curb_msgs::srv::dds_::GetDrivableArea_Response_PubSubType>(area_reply));
      Write(out / "dds" / ("drivable_area_" + k), Sel(msgs::Endpoint::kDrivableArea),
            Serialize<curb_msgs::msg::dds_::DrivableArea_PubSubType>(area_reply.area()));
      msgs::wire::OccupancyGrid grid;
      if (!msgs::ToOccupancyGrid(mask, 0, 0.5, &grid).ok()) Die("occupancy grid");
      Write(out / "dds" / ("drivable_area_grid_" + k), Sel(msgs::Endpoint::kDrivableAreaGrid),
            Serialize<nav_msgs::msg::dds_::OccupancyGrid_PubSubType>(grid));

      // An error reply as curbd sends one for a refused request.
      curb_msgs::srv::dds_::CheckTrajectories_Response_ refused;
      refused.request_id(check.request_id());
      msgs::ToWire(curb::ResourceExhaustedError("scene.objects: 300 objects, at most 256"), &refused.status());
      Write(out / "dds" / ("check_reply_error_" + k), Sel(msgs::Endpoint::kCheckReply),
            Serialize<curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType>(refused));
    }
    if (!done) Die(std::string(pick.file) + ": no usable scene");
  }
  for (int i = 0; i < 2; ++i) {
    curb::ServiceHealth h;
    h.state = i == 0 ? curb::ServiceHealth::State::kActive : curb::ServiceHealth::State::kConfiguring;
    h.backend = i == 0 ? "learned" : "rule_based";
    h.model = i == 0 ? "models/default" : "";
    h.requests_ok = 12;
    h.samples_rejected = 3;
    h.uptime_s = 5.5;
    msgs::wire::Health health;
    msgs::ToWire(h, &health);
    Write(out / "dds" / ("health_" + std::to_string(i + 1)), Sel(msgs::Endpoint::kHealth),
          Serialize<curb_msgs::msg::dds_::Health_PubSubType>(health));
  }
}

void ModelCorpus(const fs::path& out) {
  const fs::path dir = out / "data" / "small_model";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const curb::Status saved = curb::fuzz::WriteSmallModel(dir.string());
  if (!saved.ok()) Die(saved.ToString());
  for (const char* f : {"model.yaml", "vae.pt", "g.pt", "dense.pt", "distilled.pt"}) {
    std::printf("%8ju %s\n", static_cast<std::uintmax_t>(fs::file_size(dir / f)), (dir / f).string().c_str());
  }
  const Bytes yaml = ReadFile(dir / "model.yaml");
  Write(out / "corpus" / "model_dir" / "model_yaml_learned", 0, yaml);
  Write(out / "corpus" / "model_dir" / "model_yaml_learned_dense", 2, yaml);
  Write(out / "corpus" / "model_dir" / "model_yaml_learned_distilled", 16, yaml);
  // Selector bit 0: replace a weight file; bits 2-3: which (0 vae.pt, 1 g.pt, 2 dense.pt,
  // 3 distilled.pt); bit 1: learned_dense, bit 4: learned_distilled (fuzz_model_dir.cpp).
  const Bytes vae = ReadFile(dir / "vae.pt"), g = ReadFile(dir / "g.pt"), dense = ReadFile(dir / "dense.pt");
  const Bytes distilled = ReadFile(dir / "distilled.pt");
  Write(out / "corpus" / "model_dir" / "vae_pt", 1, vae);
  Write(out / "corpus" / "model_dir" / "g_pt", 1 | 4, g);
  Write(out / "corpus" / "model_dir" / "dense_pt_dense", 1 | 2 | 8, dense);
  Write(out / "corpus" / "model_dir" / "distilled_pt_distilled", 1 | 4 | 8 | 16, distilled);
  Write(out / "corpus" / "model_dir" / "vae_pt_truncated", 1, Bytes(vae.begin(), vae.begin() + vae.size() / 2));
  Write(out / "corpus" / "model_dir" / "g_pt_as_vae", 1, g);  // another network's weights
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) Die("usage: curb_fuzz_make_corpus OUT_DIR (tests/fuzz)");
  const fs::path out = argv[1];
  DdsCorpus(out / "corpus");
  ModelCorpus(out);
  return 0;
}
