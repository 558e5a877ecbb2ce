// WorkerPool: every worker runs its thread_init once before its first job, a full queue rejects,
// Shutdown runs what is queued.
#include "curb/dds/worker_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <set>
#include <thread>

namespace curb::dds {
namespace {

thread_local bool t_initialised = false;

TEST(WorkerPool, ThreadInitRunsOnEveryWorkerBeforeItsJobs) {
  std::atomic<int> inits{0};
  std::atomic<int> jobs_on_uninitialised{0};
  std::mutex mu;
  std::set<std::thread::id> threads;
  {
    WorkerPool pool(3, 100, [&] {
      t_initialised = true;
      ++inits;
    });
    for (int i = 0; i < 60; ++i) {
      ASSERT_TRUE(pool.TryPush([&](int worker) {
        EXPECT_GE(worker, 0);
        EXPECT_LT(worker, 3);
        if (!t_initialised) ++jobs_on_uninitialised;
        std::lock_guard<std::mutex> lock(mu);
        threads.insert(std::this_thread::get_id());
      }));
    }
    pool.Shutdown();
  }
  EXPECT_EQ(inits.load(), 3);
  EXPECT_EQ(jobs_on_uninitialised.load(), 0);
  EXPECT_FALSE(threads.count(std::this_thread::get_id()));
}

TEST(WorkerPool, FullQueueRejectsAndShutdownRunsWhatIsQueued) {
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::promise<void> started;
  std::atomic<int> ran{0};
  WorkerPool pool(1, 2);
  ASSERT_TRUE(pool.TryPush([&](int) {
    started.set_value();
    gate.wait();
    ++ran;
  }));
  started.get_future().wait();  // the worker is busy: the queue holds the next two
  EXPECT_TRUE(pool.TryPush([&](int) { ++ran; }));
  EXPECT_TRUE(pool.TryPush([&](int) { ++ran; }));
  EXPECT_FALSE(pool.TryPush([&](int) { ++ran; }));
  EXPECT_EQ(pool.depth(), 2u);
  release.set_value();
  pool.Shutdown();
  EXPECT_EQ(ran.load(), 3);
  EXPECT_FALSE(pool.TryPush([&](int) { ++ran; }));
}

}  // namespace
}  // namespace curb::dds
