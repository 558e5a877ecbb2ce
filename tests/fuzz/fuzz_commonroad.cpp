// Fuzz target: CommonRoad 2020a XML scenarios (curb::data). The input is the file's content; a
// recording that loads is then used as `curb train` uses one (a scene at the first frame of its
// first and last track, its road model, the demonstrations count).
#include <cstddef>
#include <cstdint>
#include <string>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/road/road_model.hpp"
#include "fuzz_util.hpp"
#include "readers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string content(reinterpret_cast<const char*>(data), size);
  const curb::LoadOptions options;
  auto rec = curb::data_internal::ParseCommonRoadXml(content, "/nonexistent/curb_fuzz/USA_US101-fuzz.xml", options);
  if (!curb::fuzz::Stage("ParseCommonRoadXml", rec.status()) || rec->tracks.empty()) return 0;
  const curb::DemonstrationConfig config;
  for (const curb::Track* t : {&rec->tracks.front(), &rec->tracks.back()}) {
    auto scene = curb::SceneAt(*rec, t->vehicle_id, t->first_frame(), config);
    if (!curb::fuzz::Stage("SceneAt", scene.status())) continue;
    curb::fuzz::Stage("RoadModel::Create", curb::RoadModel::Create(scene->road).status());
  }
  (void)curb::CountDemonstrations(*rec, config);
  return 0;
}
