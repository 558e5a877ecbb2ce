// `curb query`: asks the running curbd for the drivable area of one scene and writes one of its
// time slices as a picture (white = free).
#include <cstdio>
#include <limits>

#include "args.hpp"
#include "commands.hpp"
#include "curb/grid/grid_image.hpp"
#include "dds_options.hpp"

namespace curb::cli {
namespace {

constexpr const char* kUsage =
    "usage: curb query --data FILE --vehicle ID --frame N --out MASK.png [--slice K] [--scale S]\n"
    "                  [--deadline-ms MS] [DDS flags]\n"
    "  --data     NGSIM trajectory file or CommonRoad 2020a XML scenario\n"
    "  --vehicle  vehicle id used as the ego; --frame its frame (0-based)\n"
    "  --out      PNG to write: slice K of the mask, forward to the right, left at the top\n"
    "  --slice    time slice k (t = 0.5 k s), default 0\n"
    "  --scale    pixels per cell, 1..64 (default 4)\n"
    "  --deadline-ms  deadline of the request (default 2000)\n";

constexpr CommandErrors kErrors{"curb query", kUsage};

}  // namespace

int RunQuery(const std::vector<std::string>& argv) {
  const std::vector<std::string> flags = WithDdsFlags({"data", "vehicle", "frame", "out", "slice", "scale", "deadline-ms"});
  const auto args = Args::Parse(argv, flags);
  if (!args.ok()) return kErrors.Usage(args.status());
  const auto data = args->Required("data");
  if (!data.ok()) return kErrors.Usage(data.status());
  const auto vehicle = args->RequiredInteger("vehicle", std::numeric_limits<long long>::min(),
                                             std::numeric_limits<long long>::max());
  if (!vehicle.ok()) return kErrors.Usage(vehicle.status());
  const auto frame = args->RequiredInteger("frame", 0, std::numeric_limits<int>::max());
  if (!frame.ok()) return kErrors.Usage(frame.status());
  const auto out = args->Required("out");
  if (!out.ok()) return kErrors.Usage(out.status());
  if (out->size() < 5 || out->compare(out->size() - 4, 4, ".png") != 0) {
    return kErrors.Usage(InvalidArgumentError("flag --out: '" + *out + "' must name a .png file"));
  }
  const auto slice = args->Integer("slice", 0, 0, 1000);
  if (!slice.ok()) return kErrors.Usage(slice.status());
  const auto scale = args->Integer("scale", 4, 1, grid::kMaxImageScale);
  if (!scale.ok()) return kErrors.Usage(scale.status());
  const auto deadline_ms = args->Integer("deadline-ms", 2000, 1, 3600000);
  if (!deadline_ms.ok()) return kErrors.Usage(deadline_ms.status());

  auto recording = LoadRecording(*data);
  if (!recording.ok()) return kErrors.Fail(recording.status());
  auto scene = SceneOf(*recording, *vehicle, static_cast<int>(*frame));
  if (!scene.ok()) return kErrors.Fail(scene.status());
  auto client = ConnectFromArgs(*args, "curb_query");
  if (!client.ok()) return kErrors.Fail(client.status());
  auto mask = (*client)->GetDrivableArea(*scene, std::chrono::milliseconds(*deadline_ms));
  if (!mask.ok()) return kErrors.Fail(mask.status());
  if (*slice >= static_cast<long long>(mask->slices.size())) {
    return kErrors.Usage(InvalidArgumentError("flag --slice: " + std::to_string(*slice) + " is beyond the " +
                                      std::to_string(mask->slices.size()) + " slices curbd returned"));
  }
  const MaskSlice& s = mask->slices[static_cast<size_t>(*slice)];
  const Status written = grid::WriteMaskSlicePng(s, mask->spec, static_cast<int>(*scale), *out);
  if (!written.ok()) return kErrors.Fail(written);
  size_t free_cells = 0;
  for (uint8_t v : s.free_probability) free_cells += v >= 128;
  std::printf("wrote %s: slice %lld (t = %.1f s) of %zu, %d x %d cells at %.2f m, %zu free (p >= 0.5); "
              "ood score %.4f%s\n",
              out->c_str(), *slice, s.t_s, mask->slices.size(), mask->spec.rows, mask->spec.cols,
              mask->spec.resolution_m, free_cells, mask->ood_score,
              mask->out_of_distribution ? " (OUT OF DISTRIBUTION)" : "");
  return 0;
}

}  // namespace curb::cli
