// Fuzz target: NGSIM trajectory text (curb::data). The input is the whole file's content, read
// by LoadRecordingFromString (its format sniffing included: text that starts with '<' goes to
// the CommonRoad reader, which curb_fuzz_commonroad fuzzes; everything else to ParseNgsimText);
// a recording that loads is then used as `curb train` uses one: a scene is cut at the first
// frame of its first and last track and its road model built, and its demonstrations counted.
#include <cstddef>
#include <cstdint>
#include <string>

#include "curb/data/demonstrations.hpp"
#include "curb/data/recording.hpp"
#include "curb/road/road_model.hpp"
#include "fuzz_util.hpp"

namespace {

void UseRecording(const curb::Recording& rec) {
  if (rec.tracks.empty()) return;
  const curb::DemonstrationConfig config;
  for (const curb::Track* t : {&rec.tracks.front(), &rec.tracks.back()}) {
    auto scene = curb::SceneAt(rec, t->vehicle_id, t->first_frame(), config);
    if (!curb::fuzz::Stage("SceneAt", scene.status())) continue;
    curb::fuzz::Stage("RoadModel::Create", curb::RoadModel::Create(scene->road).status());
  }
  (void)curb::CountDemonstrations(rec, config);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string content(reinterpret_cast<const char*>(data), size);
  curb::LoadOptions options;
  // windows.csv beside the file is another input (and must not come from the working directory).
  options.read_windows_index = false;
  // The path only names the file in errors and gives the window name.
  auto rec = curb::LoadRecordingFromString(content, "/nonexistent/curb_fuzz/us101_crwin_fuzz.csv", options);
  if (curb::fuzz::Stage("LoadRecordingFromString", rec.status())) UseRecording(*rec);
  return 0;
}
