// Fuzz target: raw DDS samples (CDR bytes, encapsulation header included) of every endpoint curbd
// or the client library reads, through what they do with one: DecodeSample, then the matching
// FromWire, and for scenes ValidateScene and RoadModel::Create (curbd's ReadScene / Prepare;
// the client's OnAreas, OnHealth and reply handlers).
//
// Input: byte 0 chooses the endpoint (bits 0-2, in the order of msgs::Endpoint: scene,
// drivable_area, drivable_area/grid, health, check request, check reply, area request, area
// reply) and, with bit 3, the rmw_cyclonedds service mapping for a request (curbd's path for a
// Cyclone DDS writer: SplitRequestHeader, then the rest as an ordinary sample); the other bits
// are ignored. The other bytes are the sample, copied to a fresh allocation as Fast DDS's payload
// buffer is.
// Built twice: curb_fuzz_dds stops where curbd hands the request to its backend;
// curb_fuzz_dds_backend (CURB_FUZZ_DDS_BACKEND=1, the same corpus) also runs the rule-based backend
// (curbd's default) on every accepted scene: Check for a check request, DrivableArea for a scene
// or an area request. That costs milliseconds per accepted input, hence a target of its own.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "curb/msgs/convert.hpp"
#include "curb/msgs/sample_decoder.hpp"
#include "curb/msgs/service_mapping.hpp"
#include "curb/planner/constraint_oracle.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/srv/CheckTrajectories.h"
#include "curb_msgs/srv/GetDrivableArea.h"
#include "fuzz_util.hpp"

#ifndef CURB_FUZZ_DDS_BACKEND
#define CURB_FUZZ_DDS_BACKEND 0
#endif

namespace {

namespace msgs = curb::msgs;
using CheckRequest = curb_msgs::srv::dds_::CheckTrajectories_Request_;
using CheckResponse = curb_msgs::srv::dds_::CheckTrajectories_Response_;
using AreaRequest = curb_msgs::srv::dds_::GetDrivableArea_Request_;
using AreaResponse = curb_msgs::srv::dds_::GetDrivableArea_Response_;

// The limits of config/curbd.yaml (the same as the defaults) and the client's.
const msgs::WireLimits kLimits{};

curb::RuleBasedOracle& Oracle() {
  static curb::RuleBasedOracle* oracle = [] {
    auto config = curb::LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
    if (!config.ok()) {
      std::fprintf(stderr, "%s\n", config.status().ToString().c_str());
      std::abort();
    }
    auto o = curb::RuleBasedOracle::Create(*config);
    if (!o.ok()) std::abort();
    return new curb::RuleBasedOracle(std::move(o).value());
  }();
  return *oracle;
}

// curbd's ReadScene without the road cache (the cache only keys RoadModel::Create's result).
bool ReadScene(const msgs::wire::Scene& in, curb::Scene* scene, curb::Result<curb::RoadModel>* road) {
  using curb::fuzz::Stage;
  if (!Stage("FromWire(scene)", msgs::FromWire(in, kLimits, "scene", scene))) return false;
  if (!Stage("ValidateScene", curb::ValidateScene(*scene))) return false;
  *road = curb::RoadModel::Create(scene->road);
  return Stage("RoadModel::Create", road->status());
}

void Handle(msgs::Endpoint endpoint, void* sample, bool backend) {
  curb::Scene scene;
  curb::Result<curb::RoadModel> road = curb::InternalError("unset");
  switch (endpoint) {
    case msgs::Endpoint::kScene: {
      if (ReadScene(*static_cast<msgs::wire::Scene*>(sample), &scene, &road) && backend) {
        (void)curb::fuzz::Stage("rule_based DrivableArea", Oracle().DrivableArea(scene, *road).status());
      }
      break;
    }
    case msgs::Endpoint::kDrivableArea: {
      curb::DrivableMask mask;
      (void)curb::fuzz::Stage("FromWire(drivable_area)",
                              msgs::FromWire(*static_cast<msgs::wire::DrivableArea*>(sample), kLimits, "drivable_area", &mask));
      break;
    }
    case msgs::Endpoint::kDrivableAreaGrid:
    case msgs::Endpoint::kDiagnostics:
      break;  // read by ROS tools only: decoding is all (and the selector below never picks diagnostics)
    case msgs::Endpoint::kHealth: {
      curb::ServiceHealth health;
      (void)curb::fuzz::Stage("FromWire(health)",
                              msgs::FromWire(*static_cast<msgs::wire::Health*>(sample), kLimits, "health", &health));
      break;
    }
    case msgs::Endpoint::kCheckRequest: {
      const auto& req = *static_cast<CheckRequest*>(sample);
      if (!ReadScene(req.scene(), &scene, &road)) break;
      std::vector<curb::Trajectory> candidates;
      if (!curb::fuzz::Stage("FromWire(candidates)", msgs::FromWire(req.candidates(), kLimits, "candidates", &candidates))) break;
      if (!curb::fuzz::Stage("ValidateCheckRequest", curb::ValidateCheckRequest(candidates))) break;
      if (backend) {
        curb::CheckOptions options;
        options.stop_at_first_violation = req.stop_at_first_violation();
        options.relaxed = req.relaxed();
        (void)curb::fuzz::Stage("rule_based Check", Oracle().Check(scene, *road, candidates, options).status());
      }
      break;
    }
    case msgs::Endpoint::kCheckReply: {
      const auto& r = *static_cast<CheckResponse*>(sample);
      (void)curb::fuzz::Stage("FromWire(status)", msgs::FromWire(r.status()));
      std::vector<curb::TrajectoryVerdict> verdicts;
      (void)curb::fuzz::Stage("FromWire(verdicts)", msgs::FromWire(r.verdicts(), "verdicts", &verdicts));
      break;
    }
    case msgs::Endpoint::kGetAreaRequest: {
      const auto& req = *static_cast<AreaRequest*>(sample);
      if (ReadScene(req.scene(), &scene, &road) && backend) {
        (void)curb::fuzz::Stage("rule_based DrivableArea", Oracle().DrivableArea(scene, *road).status());
      }
      break;
    }
    case msgs::Endpoint::kGetAreaReply: {
      const auto& r = *static_cast<AreaResponse*>(sample);
      (void)curb::fuzz::Stage("FromWire(status)", msgs::FromWire(r.status()));
      curb::DrivableMask mask;
      (void)curb::fuzz::Stage("FromWire(area)", msgs::FromWire(r.area(), kLimits, "area", &mask));
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (CURB_FUZZ_DDS_BACKEND) (void)Oracle();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto endpoint = static_cast<msgs::Endpoint>(data[0] & 7);
  const bool backend = CURB_FUZZ_DDS_BACKEND != 0;
  const std::size_t n = size - 1;
  std::unique_ptr<std::uint8_t[]> bytes(new std::uint8_t[n > 0 ? n : 1]);
  if (n > 0) std::memcpy(bytes.get(), data + 1, n);
  const bool with_header = (data[0] & 8) != 0 &&
                           (endpoint == msgs::Endpoint::kCheckRequest || endpoint == msgs::Endpoint::kGetAreaRequest);
  if (curb::fuzz::Verbose()) {
    std::fprintf(stderr, "endpoint %d header %d backend %d, %zu bytes\n", data[0] & 7, with_header ? 1 : 0,
                 backend ? 1 : 0, n);
  }
  std::size_t offset = 0;
  if (with_header) {
    msgs::RequestHeader header;
    if (!curb::fuzz::Stage("SplitRequestHeader", msgs::SplitRequestHeader(bytes.get(), n, &header))) return 0;
    offset = msgs::kRequestHeaderBytes;
  }
  void* sample = msgs::NewSample(endpoint);
  if (curb::fuzz::Stage("DecodeSample", msgs::DecodeSample(endpoint, bytes.get() + offset, n - offset, kLimits, sample))) {
    Handle(endpoint, sample, backend);
  }
  msgs::DeleteSample(endpoint, sample);
  return 0;
}
