// curb_bench_service: statistics, check requests and replies as the client and curbd build them, prepared scene cases.
#include "service_bench_support.hpp"

#include <algorithm>
#include <utility>

#include "curb/msgs/convert.hpp"

namespace curb::service_bench {

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

std::vector<curb::Trajectory> AtSlices(const std::vector<curb::Trajectory>& in) {
  std::vector<curb::Trajectory> out;
  for (const auto& t : in) {
    curb::Trajectory s;
    for (size_t i = 0; i < t.points.size(); i += 5) s.points.push_back(t.points[i]);
    out.push_back(s);
  }
  return out;
}

CheckRequest MakeRequest(const curb::Scene& scene, const std::vector<curb::Trajectory>& candidates) {
  CheckRequest req;
  req.request_id("curb_client-1234567.1-123");
  curb::msgs::ToWire(scene, &req.scene());
  curb::msgs::ToWire(candidates, &req.candidates());
  req.deadline(curb::msgs::TimeToWire(1.7e9));
  return req;
}

CheckResponse MakeResponse(int n) {
  CheckResponse resp;
  resp.request_id("curb_client-1234567.1-123");
  curb::msgs::ToWire(curb::Status::Ok(), &resp.status());
  std::vector<curb::TrajectoryVerdict> verdicts(static_cast<size_t>(n));
  curb::msgs::ToWire(verdicts, &resp.verdicts());
  return resp;
}

curb::Result<PreparedCases> Prepare(const std::vector<curb::testing::SceneCase>& cases) {
  PreparedCases p;
  for (const auto& c : cases) {
    CURB_ASSIGN_OR_RETURN(curb::RoadModel road, curb::RoadModel::Create(c.scene.road));
    p.roads.push_back(std::move(road));
    p.sliced.push_back(AtSlices(c.candidates));
  }
  return p;
}

}  // namespace curb::service_bench
