// A fixed pool of worker threads fed by a bounded FIFO queue: a full queue rejects new jobs
// (the caller answers RESOURCE_EXHAUSTED) instead of growing without bound. Jobs run in the
// order queued; a job that finds workers idle wakes the one that became idle last (LIFO, as
// folly's LifoSem does for its thread pools), so that requests arriving one at a time keep
// running on one warm worker and its oracle instead of taking turns through cold ones.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace curb::dds {

class WorkerPool {
 public:
  /// A job receives the index (0..threads-1) of the worker running it, so that workers can
  /// own non-thread-safe resources (one oracle each).
  using Job = std::function<void(int worker)>;

  /// Starts `threads` (>= 1) workers; at most `capacity` (>= 1) jobs wait at once. Each worker
  /// runs `thread_init` (if set) once, before its first job.
  WorkerPool(int threads, std::size_t capacity, std::function<void()> thread_init = {});
  /// Stops after the jobs already queued have run.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues a job; false (and the job is not run) when the queue is full or the pool stopping.
  bool TryPush(Job job);
  /// Jobs waiting for a worker now.
  std::size_t depth() const;
  /// Jobs waiting for a worker and workers running one, read together.
  struct Load {
    std::size_t waiting = 0;
    std::size_t busy = 0;
    std::size_t idle = 0;  ///< Workers waiting for a job.
  };
  /// The pool's load now (one lock for both counts).
  Load load() const;
  /// Worker threads.
  std::size_t threads() const { return thread_count_; }
  std::size_t capacity() const { return capacity_; }
  /// Takes the worker that became idle last off the idle workers, for the caller to run a job
  /// on its own thread with that worker's resources (curbd's inline answers use the worker's
  /// oracle, so that a request and the next one from the same planner share its memo and
  /// caches); counted busy until ReturnBorrowed. -1 when a job waits, no worker is idle, or
  /// the pool is stopping.
  int TryBorrowIdle();
  /// Gives back a worker from TryBorrowIdle: it is the most recently idle one again, or runs
  /// the next queued job.
  void ReturnBorrowed(int worker);
  /// Runs the queued jobs, then joins the workers; later TryPush calls return false.
  void Shutdown();

 private:
  void Run(int worker);

  // One per worker: woken alone, when a job is pushed while it is the most recently idle one.
  struct Waiter {
    std::condition_variable cv;
    bool signalled = false;  // guarded by mu_
  };

  const std::size_t capacity_;
  std::size_t thread_count_ = 0;
  std::size_t busy_ = 0;  // guarded by mu_
  mutable std::mutex mu_;
  std::deque<Job> queue_;
  std::vector<std::unique_ptr<Waiter>> waiters_;  // by worker index
  std::vector<int> idle_;  // workers waiting for a job, the most recently idle last; guarded by mu_
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace curb::dds
