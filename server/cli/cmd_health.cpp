// `curb health`: reads curbd's latest health report (rt/curb/health) and exits 0 only when curbd
// reports that it is serving (state ACTIVE) in a fresh report: the health check of the container
// image and of the Kubernetes probes (deploy/docker, deploy/k8s).
#include <chrono>
#include <cstdio>
#include <ctime>

#include "args.hpp"
#include "commands.hpp"
#include "dds_options.hpp"

namespace curb::cli {
namespace {

constexpr const char* kUsage =
    "usage: curb health [--max-age-s S] [DDS flags]\n"
    "  Prints curbd's latest health report; exits 0 when curbd is SERVING, 1 when no report came\n"
    "  within --wait, the report is older than --max-age-s (default 5) or curbd is not serving.\n";

constexpr CommandErrors kErrors{"curb health", kUsage};

const char* StateName(ServiceHealth::State s) {
  switch (s) {
    case ServiceHealth::State::kConfiguring:
      return "CONFIGURING";
    case ServiceHealth::State::kActive:
      return "SERVING";
    case ServiceHealth::State::kShuttingDown:
      return "SHUTTING_DOWN";
  }
  return "UNKNOWN";
}

}  // namespace

int RunHealth(const std::vector<std::string>& argv) {
  const auto args = Args::Parse(argv, WithDdsFlags({"max-age-s"}), {});
  if (!args.ok()) return kErrors.Usage(args.status());
  const auto max_age_s = args->Number("max-age-s", 5.0, 0.0, 3600.0);
  if (!max_age_s.ok()) return kErrors.Usage(max_age_s.status());
  const auto wait_s = args->Number("wait", 10.0, 0.0, 3600.0);
  if (!wait_s.ok()) return kErrors.Usage(wait_s.status());
  auto options = DdsOptionsFromArgs(*args, "curb_health");
  if (!options.ok()) return kErrors.Usage(options.status());
  auto client = client::Client::Create(*options);
  if (!client.ok()) return kErrors.Fail(client.status());
  auto health = (*client)->GetHealth(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(*wait_s)));
  if (!health.ok()) return kErrors.Fail(health.status());
  const double now_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const double age_s = now_s - health->stamp_s;
  std::printf("curbd %s backend %s%s%s uptime %.1f s, report %.1f s old; requests %llu ok %llu failed %llu shed; "
              "queue %u/%u; samples rejected %llu\n",
              StateName(health->state), health->backend.c_str(), health->model.empty() ? "" : " model ",
              health->model.c_str(), health->uptime_s, age_s, static_cast<unsigned long long>(health->requests_ok),
              static_cast<unsigned long long>(health->requests_failed),
              static_cast<unsigned long long>(health->requests_rejected), health->queue_depth, health->queue_capacity,
              static_cast<unsigned long long>(health->samples_rejected));
  if (health->state != ServiceHealth::State::kActive) {
    return kErrors.Fail(UnavailableError(std::string("curbd is ") + StateName(health->state)));
  }
  if (age_s > *max_age_s) {
    return kErrors.Fail(UnavailableError("curbd's latest health report is " + std::to_string(age_s) +
                                         " s old (--max-age-s " + std::to_string(*max_age_s) + ")"));
  }
  return 0;
}

}  // namespace curb::cli
