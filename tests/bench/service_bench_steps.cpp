// curb_bench_service: where a check request's time goes besides the oracle and the transport (one thread, no DDS).
#include <fastdds/rtps/common/SerializedPayload.h>

#include <string>
#include <vector>

#include "curb/msgs/convert.hpp"
#include "service_bench_support.hpp"

namespace curb::service_bench {

std::vector<Step> ServiceSteps(const std::vector<curb::testing::SceneCase>& cases, int n) {
  std::vector<std::vector<double>> ms(9);
  curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType req_type;
  curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType resp_type;
  std::vector<std::vector<curb::Trajectory>> sliced;
  for (const auto& c : cases) sliced.push_back(AtSlices(c.candidates));
  const std::vector<curb::TrajectoryVerdict> verdicts(kCandidates);
  const curb::msgs::WireLimits limits;
  for (int i = 0; i < n; ++i) {
    const size_t k = static_cast<size_t>(i) % cases.size();
    auto t = Clock::now();
    auto lap = [&](int step) {
      const auto now = Clock::now();
      ms[static_cast<size_t>(step)].push_back(Ms(now - t));
      t = now;
    };
    CheckRequest req;
    req.request_id("curb_client-1234567.1-123");
    curb::msgs::ToWire(cases[k].scene, &req.scene());
    curb::msgs::ToWire(sliced[k], &req.candidates());
    lap(0);
    rtps::SerializedPayload_t payload(req_type.getSerializedSizeProvider(&req)());
    req_type.serialize(&req, &payload);
    lap(1);
    CheckRequest received;
    req_type.deserialize(&payload, &received);
    lap(2);
    curb::Scene scene;
    std::vector<curb::Trajectory> candidates;
    const bool converted = curb::msgs::FromWire(received.scene(), limits, "scene", &scene).ok() &&
                           curb::ValidateScene(scene).ok() &&
                           curb::msgs::FromWire(received.candidates(), limits, "candidates", &candidates).ok();
    lap(3);
    auto road = curb::RoadModel::Create(scene.road);
    lap(4);
    if (!converted || !road.ok()) continue;
    CheckResponse resp;
    resp.request_id(received.request_id());
    curb::msgs::ToWire(verdicts, &resp.verdicts());
    curb::msgs::ToWire(curb::Status::Ok(), &resp.status());
    lap(5);
    rtps::SerializedPayload_t reply_payload(resp_type.getSerializedSizeProvider(&resp)());
    resp_type.serialize(&resp, &reply_payload);
    lap(6);
    CheckResponse back;
    resp_type.deserialize(&reply_payload, &back);
    lap(7);
    std::vector<curb::TrajectoryVerdict> decoded;
    (void)curb::msgs::FromWire(back.verdicts(), "verdicts", &decoded);
    lap(8);
  }
  const char* names[9] = {"client: domain -> wire (scene + candidates)",
                          "client: serialize request (CDR)",
                          "curbd: deserialize request (CDR)",
                          "curbd: wire -> domain + validation",
                          "curbd: road model (RoadModel::Create)",
                          "curbd: verdicts -> wire",
                          "curbd: serialize reply (CDR)",
                          "client: deserialize reply (CDR)",
                          "client: wire -> verdicts"};
  std::vector<Step> steps;
  for (size_t i = 0; i < ms.size(); ++i) steps.push_back({names[i], Summarise(ms[i])});
  return steps;
}

}  // namespace curb::service_bench
