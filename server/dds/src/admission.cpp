#include "curb/dds/admission.hpp"

#include <string>

namespace curb::dds {

Status QueueFullError(std::size_t capacity) {
  return ResourceExhaustedError("curbd: the request queue is full (" + std::to_string(capacity) + " waiting)");
}

Status Admit(const AdmissionState& state, std::chrono::system_clock::time_point received,
             std::chrono::system_clock::time_point deadline) {
  if (state.load.waiting >= state.capacity) return QueueFullError(state.capacity);
  const double compute_s = state.compute_s;
  if (state.shed_wait_factor <= 0.0 || compute_s < 0.0) return Status::Ok();
  const double workers = static_cast<double>(state.workers);
  const double ahead = static_cast<double>(state.load.waiting + state.load.busy) - workers + 1.0;
  const double wait_s = ahead > 0.0 ? ahead * compute_s / workers : 0.0;
  if (wait_s > state.shed_wait_factor * compute_s) {
    return ResourceExhaustedError("curbd: busy (expected wait " + std::to_string(wait_s * 1e3) + " ms > " +
                                  std::to_string(state.shed_wait_factor) + " x the recent compute time " +
                                  std::to_string(compute_s * 1e3) + " ms)");
  }
  const auto done = received + std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                   std::chrono::duration<double>(wait_s + compute_s));
  if (done > deadline) {
    return ResourceExhaustedError("curbd: busy (expected wait " + std::to_string(wait_s * 1e3) +
                                  " ms plus compute " + std::to_string(compute_s * 1e3) +
                                  " ms ends after the deadline)");
  }
  return Status::Ok();
}

}  // namespace curb::dds
