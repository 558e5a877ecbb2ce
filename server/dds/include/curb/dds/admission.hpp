// Admission by expected wait: whether curbd computes a request or answers RESOURCE_EXHAUSTED at
// once (ServerOptions::shed_wait_factor). Decided on the receiving thread, before the request is
// converted, from the worker pool's load and the service's recent compute time (ComputeCost).
#pragma once

#include <chrono>
#include <cstddef>

#include "curb/core/status.hpp"
#include "curb/dds/worker_pool.hpp"

namespace curb::dds {

/// What admission knows of the pool and the service when a request arrives.
struct AdmissionState {
  WorkerPool::Load load;       ///< Requests waiting for a worker and workers busy, read together.
  std::size_t capacity = 1;    ///< The pool's queue capacity (>= 1).
  std::size_t workers = 1;     ///< Worker threads (>= 1).
  double compute_s = -1.0;     ///< The service's recent compute time, s; negative while unknown.
  double shed_wait_factor = 0.0;  ///< ServerOptions::shed_wait_factor (0: shed only when full).
};

/// OK when a request received at `received` with `deadline` may wait for a worker;
/// RESOURCE_EXHAUSTED saying why otherwise:
/// - the queue holds `capacity` requests already (QueueFullError);
/// - with shed_wait_factor > 0 and a known compute time: the expected wait, (requests ahead of
///   it beyond the workers) x compute_s / workers, exceeds shed_wait_factor x compute_s, or that
///   wait plus one compute time ends after `deadline`.
/// Nothing is shed on the wait rule before the first compute time is known.
Status Admit(const AdmissionState& state, std::chrono::system_clock::time_point received,
             std::chrono::system_clock::time_point deadline);

/// RESOURCE_EXHAUSTED "curbd: the request queue is full (<capacity> waiting)".
Status QueueFullError(std::size_t capacity);

}  // namespace curb::dds
