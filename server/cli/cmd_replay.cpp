// `curb replay`: publishes the scenes of one vehicle of a recording on rt/curb/scene, as a
// planner would, at a fixed rate; counts the drivable areas curbd publishes in return.
#include <chrono>
#include <cmath>
#include <mutex>
#include <set>
#include <cstdio>
#include <limits>
#include <thread>

#include "args.hpp"
#include "commands.hpp"
#include "dds_options.hpp"

namespace curb::cli {
namespace {

constexpr const char* kUsage =
    "usage: curb replay --data FILE --vehicle ID [--rate HZ] [--from N] [--to N] [DDS flags]\n"
    "  --data     NGSIM trajectory file or CommonRoad 2020a XML scenario\n"
    "  --vehicle  vehicle id used as the ego\n"
    "  --rate     scenes per second, 0.1..1000 (default 10, the recording's rate)\n"
    "  --from     first frame (default: the vehicle's first), --to last frame (default: its last)\n";

constexpr CommandErrors kErrors{"curb replay", kUsage};

}  // namespace

int RunReplay(const std::vector<std::string>& argv) {
  const std::vector<std::string> flags = WithDdsFlags({"data", "vehicle", "rate", "from", "to"});
  const auto args = Args::Parse(argv, flags);
  if (!args.ok()) return kErrors.Usage(args.status());
  const auto data = args->Required("data");
  if (!data.ok()) return kErrors.Usage(data.status());
  const auto vehicle = args->RequiredInteger("vehicle", std::numeric_limits<long long>::min(),
                                             std::numeric_limits<long long>::max());
  if (!vehicle.ok()) return kErrors.Usage(vehicle.status());
  const auto rate = args->Number("rate", 10.0, 0.1, 1000.0);
  if (!rate.ok()) return kErrors.Usage(rate.status());

  auto recording = LoadRecording(*data);
  if (!recording.ok()) return kErrors.Fail(recording.status());
  const Track* track = recording->FindTrack(*vehicle);
  if (track == nullptr) {
    return kErrors.Fail(NotFoundError(*data + ": no vehicle " + std::to_string(*vehicle)));
  }
  const auto from = args->Integer("from", track->first_frame(), track->first_frame(), track->last_frame());
  if (!from.ok()) return kErrors.Usage(from.status());
  const auto to = args->Integer("to", track->last_frame(), *from, track->last_frame());
  if (!to.ok()) return kErrors.Usage(to.status());

  auto client = ConnectFromArgs(*args, "curb_replay");
  if (!client.ok()) return kErrors.Fail(client.status());
  // Areas are matched to the published scenes by stamp (the topic is latched: an area of an
  // earlier run may arrive first and is not counted).
  std::mutex mu;
  std::set<long long> published_stamps_ns;
  int areas = 0;
  long long last_stamp_ns = std::numeric_limits<long long>::min();
  bool last_answered = false;
  const auto to_ns = [](double t_s) { return std::llround(t_s * 1e9); };
  auto sub = (*client)->SubscribeDrivableArea([&](const DrivableMask& m) {
    std::lock_guard<std::mutex> lock(mu);
    const long long ns = to_ns(m.stamp_s);
    if (published_stamps_ns.count(ns) == 0) return;
    ++areas;
    last_answered |= ns == last_stamp_ns;
  });
  if (!sub.ok()) return kErrors.Fail(sub.status());

  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / *rate));
  auto next = std::chrono::steady_clock::now();
  int published = 0;
  for (long long frame = *from; frame <= *to; ++frame) {
    auto scene = SceneOf(*recording, *vehicle, static_cast<int>(frame));
    if (!scene.ok()) return kErrors.Fail(scene.status());
    {
      std::lock_guard<std::mutex> lock(mu);
      published_stamps_ns.insert(to_ns(scene->stamp_s));
      last_stamp_ns = to_ns(scene->stamp_s);
    }
    const Status st = (*client)->PublishScene(*scene);
    if (!st.ok()) return kErrors.Fail(st);
    ++published;
    next += period;
    std::this_thread::sleep_until(next);
  }
  // Give curbd one more period to answer the last scene.
  std::this_thread::sleep_for(std::max(period, std::chrono::steady_clock::duration(std::chrono::milliseconds(500))));
  std::lock_guard<std::mutex> lock(mu);
  // curbd answers the latest scene when it falls behind (one-slot mailbox): fewer areas than
  // scenes means it dropped some; the last scene is always answered.
  std::printf("published %d scenes of vehicle %lld (frames %lld..%lld) at %.1f Hz; received %d drivable areas "
              "for them; last scene answered: %s\n",
              published, *vehicle, *from, *to, *rate, areas, last_answered ? "yes" : "no");
  return 0;
}

}  // namespace curb::cli
