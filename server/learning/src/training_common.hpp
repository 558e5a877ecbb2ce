// Private to curb::learning: the seeding scheme of a `curb train` run and the formatting of its
// log lines, shared by the pipeline's phases, Algorithm 1, the checkpoint and the planner
// calibration. No torch in this header.
#pragma once

#include <chrono>
#include <cstdint>
#include <random>
#include <string>

namespace curb::learning {

using TrainingClock = std::chrono::steady_clock;

/// Seconds elapsed since `since`.
double SecondsSince(TrainingClock::time_point since);

/// `s` as hh:mm:ss (0 for a negative or non-finite `s`).
std::string Hms(double s);

/// printf-style formatting into a string of at most 1023 characters.
std::string Fmt(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

/// The seed of step `step` (an epoch or an iteration) of phase `phase` of a run with `seed`:
/// every phase and step reseeds from these, so that a resumed run repeats exactly.
std::uint64_t SeedFor(int seed, int phase, int step);

/// Seeds torch's generator and `rng` with SeedFor(seed, phase, step).
void SeedAll(int seed, int phase, int step, std::mt19937_64& rng);

}  // namespace curb::learning
