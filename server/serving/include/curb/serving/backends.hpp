// curbd's constraint backends: one ConstraintOracle instance per thread that uses it.
#pragma once

#include <memory>
#include <string>

#include "curb/core/status.hpp"
#include "curb/serving/curbd_config.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb::serving {

/// Creates one oracle of the configured backend: RuleBasedOracle from config.rule_based_config,
/// or the learned model of config.model_dir ("learned" / "learned_dense"). Errors name the file
/// (kNotFound for a missing model or config, kFailedPrecondition / kDataLoss for an incompatible
/// or corrupt model, kInvalidArgument for a bad config).
Result<std::unique_ptr<ConstraintOracle>> MakeBackend(const CurbdConfig& config);

/// Process-wide memory settings for serving: glibc malloc keeps freed memory for reuse
/// (M_MMAP_THRESHOLD 256 MiB, M_TRIM_THRESHOLD 1 GiB) instead of returning it to the kernel.
/// The learned backends allocate and free megabytes of tensors per call on curbd's worker
/// threads; with glibc's defaults every call would unmap or trim them and fault fresh zeroed
/// pages back in. All threads share one arena (M_ARENA_MAX 1), so that memory warmed up on one
/// thread (WarmUpBackend on the main thread) serves the first calls of the others instead of
/// each new thread faulting in a fresh heap of its own. Call once at start-up, before any
/// thread starts; the resident size then stays at the peak working set.
void ConfigureServingProcess();

/// Prepares the calling thread to run oracles of the configured backend; curbd calls it at the
/// start of every worker and of the scene pipeline. For the learned backends it sets this
/// thread's libtorch intra-op (OpenMP) threads to 1, as MakeBackend did for the thread that
/// loaded the model: a new thread otherwise starts with one OpenMP thread per core, and its
/// convolutions oversubscribe the cores that curbd's other threads use; and it sets OpenBLAS's
/// pool to 1 again on this thread (see ConfigureBackendProcess), because setting it once at
/// start-up did not keep curbd's dense Check off OpenBLAS's pool. No-op for rule_based.
void PrepareBackendThread(const CurbdConfig& config);

/// Runs one check of 91 candidates x 11 poses and one drivable area on a synthetic scene (a
/// straight three-lane road, the ego at 20 m/s, one vehicle ahead) through `oracle`, so that
/// its first real request does not pay for the backend's one-time set-up (libtorch's and
/// oneDNN's first-call allocations and kernel set-up). curbd runs it on every backend instance
/// before it activates; an error (the backend cannot serve this scene) stops curbd with the
/// message.
Status WarmUpBackend(ConstraintOracle& oracle);

/// Process-wide settings of the configured backend's libraries for serving; curbd calls it once
/// after reading its config. For the learned backends, BLAS runs on the calling thread only
/// (model::SetBlasThreads(1)): curbd's workers are its parallelism, and OpenBLAS's own pool
/// spins after every call on the core that DDS threads and clients need, slowing both the
/// backend's next call and the reply's write. Training (`curb train`) keeps OpenBLAS's pool,
/// which helps its large batches. Returns a line for the log saying what was set.
std::string ConfigureBackendProcess(const CurbdConfig& config);

}  // namespace curb::serving
