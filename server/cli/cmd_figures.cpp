// `curb figures`: PNGs of the paper's Figure 2 (VAE reconstructions) and Figure 3 (drivable region).
#include <cstdio>

#include "args.hpp"
#include "commands.hpp"
#include "curb/learning/figures.hpp"

namespace curb::cli {

int RunFigures(const std::vector<std::string>& argv) {
  auto args = Args::Parse(argv, {"model", "data", "out", "vehicle", "frame", "scale"});
  if (!args.ok()) {
    std::fprintf(stderr, "curb figures: %s\n", args.status().ToString().c_str());
    return 2;
  }
  auto model = args->Required("model");
  auto data = args->Required("data");
  auto out = args->Required("out");
  auto scale = args->Integer("scale", 4, 1, 16);
  if (!model.ok() || !data.ok() || !out.ok() || !scale.ok()) {
    std::fprintf(stderr,
                 "curb figures: usage: curb figures --model DIR --data FILE --out DIR [--vehicle ID [--frame N]] "
                 "[--scale K]\n");
    return 2;
  }
  learning::FigureOptions options;
  options.model_dir = *model;
  options.data_path = *data;
  options.out_dir = *out;
  options.scale = static_cast<int>(*scale);
  if (args->Has("vehicle")) {
    auto v = args->RequiredInteger("vehicle", 0, 1LL << 40);
    if (!v.ok()) {
      std::fprintf(stderr, "curb figures: %s\n", v.status().ToString().c_str());
      return 2;
    }
    options.vehicle = *v;
  }
  if (args->Has("frame")) {
    auto f = args->RequiredInteger("frame", 0, 1 << 30);
    if (!f.ok()) {
      std::fprintf(stderr, "curb figures: %s\n", f.status().ToString().c_str());
      return 2;
    }
    options.frame = static_cast<int>(*f);
  }
  auto written = learning::WriteFigures(options);
  if (!written.ok()) {
    std::fprintf(stderr, "curb figures: %s\n", written.status().ToString().c_str());
    return 1;
  }
  for (const auto& p : *written) std::printf("wrote %s\n", p.c_str());
  return 0;
}

}  // namespace curb::cli
