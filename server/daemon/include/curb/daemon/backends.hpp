// curbd's constraint backends: one ConstraintOracle instance per thread that uses it.
#pragma once

#include <memory>
#include <string>

#include "curb/core/status.hpp"
#include "curb/daemon/curbd_config.hpp"
#include "curb/planner/constraint_oracle.hpp"

namespace curb::daemon {

/// Creates one oracle of the configured backend: RuleBasedOracle from config.rule_based_config,
/// or the learned model of config.model_dir ("learned" / "learned_dense"). Errors name the file
/// (kNotFound for a missing model or config, kFailedPrecondition / kDataLoss for an incompatible
/// or corrupt model, kInvalidArgument for a bad config).
Result<std::unique_ptr<ConstraintOracle>> MakeBackend(const CurbdConfig& config);

/// Process-wide memory settings for serving: glibc malloc keeps freed memory for reuse
/// (M_MMAP_THRESHOLD 256 MiB, M_TRIM_THRESHOLD 1 GiB) instead of returning it to the kernel.
/// The learned backends allocate and free megabytes of tensors per call on curbd's worker
/// threads; with glibc's defaults every call unmapped or trimmed them and faulted fresh zeroed
/// pages back in (measured: the dense mask took 3x its in-process time in curbd). Call once at
/// start-up; the resident size then stays at the peak working set.
void ConfigureServingProcess();

/// Prepares the calling thread to run oracles of the configured backend; curbd calls it at the
/// start of every worker and of the scene pipeline. For the learned backends it sets this
/// thread's libtorch intra-op (OpenMP) threads to 1, as MakeBackend did for the thread that
/// loaded the model: a new thread otherwise starts with one OpenMP thread per core, and its
/// convolutions oversubscribe the cores that curbd's other threads use (measured: the dense
/// Check ~3x slower than in-process on 2 loaded cores). No-op for rule_based.
void PrepareBackendThread(const CurbdConfig& config);

}  // namespace curb::daemon
