#include "training_common.hpp"

#include <torch/utils.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace curb::learning {

double SecondsSince(TrainingClock::time_point since) {
  return std::chrono::duration<double>(TrainingClock::now() - since).count();
}

std::string Hms(double s) {
  if (!std::isfinite(s) || s < 0) s = 0;
  const long t = std::lround(s);
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

std::string Fmt(const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  va_end(ap);
  return buf;
}

std::uint64_t SeedFor(int seed, int phase, int step) {
  return static_cast<std::uint64_t>(seed) * 1000003ULL + static_cast<std::uint64_t>(phase) * 10007ULL +
         static_cast<std::uint64_t>(step);
}

void SeedAll(int seed, int phase, int step, std::mt19937_64& rng) {
  const std::uint64_t s = SeedFor(seed, phase, step);
  torch::manual_seed(s);
  rng.seed(s);
}

}  // namespace curb::learning
