// WorkerPool: every worker runs its thread_init once before its first job, a full queue rejects,
// Shutdown runs what is queued, and a job arriving at an idle pool goes to the worker that
// became idle last.
#include "curb/dds/worker_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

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

// Waits up to 10 s until `n` workers of `pool` wait for a job; true when they do.
bool WaitForIdle(WorkerPool& pool, std::size_t n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (pool.load().idle < n && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return pool.load().idle == n;
}

// Runs one job on `pool` and returns the index of the worker that ran it (-1, and a failure,
// when the pool refuses the job).
int RunOne(WorkerPool& pool) {
  std::promise<int> done;
  if (!pool.TryPush([&done](int worker) { done.set_value(worker); })) {
    ADD_FAILURE() << "the pool refused a job";
    return -1;
  }
  return done.get_future().get();
}

// Requests one at a time (a planner's calls): each goes to the worker that finished the one
// before, whose caches and oracle are warm, not to the one that waited longest (with one shared
// condition variable the two workers took turns, and curbd's student check took 15 ms in its
// backend against 8.5 ms in-process; with one worker, 8.5 ms).
TEST(WorkerPool, AJobForAnIdlePoolGoesToTheWorkerIdleLast) {
  WorkerPool pool(3, 10);
  std::vector<int> ran_on;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(WaitForIdle(pool, 3)) << "job " << i;
    ran_on.push_back(RunOne(pool));
  }
  for (int i = 1; i < 20; ++i) EXPECT_EQ(ran_on[static_cast<std::size_t>(i)], ran_on[0]) << "job " << i;
  // Under load every worker serves.
  ASSERT_TRUE(WaitForIdle(pool, 3));
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::mutex mu;
  std::set<int> busy_workers;
  std::atomic<int> started{0};
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(pool.TryPush([&](int worker) {
      {
        std::lock_guard<std::mutex> lock(mu);
        busy_workers.insert(worker);
      }
      ++started;
      gate.wait();
    }));
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (started.load() < 3 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  EXPECT_EQ(busy_workers.size(), 3u);
  EXPECT_EQ(pool.load().idle, 0u);
  release.set_value();
  pool.Shutdown();
}

// curbd's inline answers borrow the last idle worker: it counts as busy meanwhile, a job then
// goes to another worker (or, with none idle, waits and runs on the returned one), and after
// the return the next job goes to it again.
TEST(WorkerPool, ABorrowedWorkerIsBusyUntilReturnedAndThenFirstInLine) {
  WorkerPool pool(2, 10);
  ASSERT_TRUE(WaitForIdle(pool, 2));
  const int last = RunOne(pool);
  ASSERT_TRUE(WaitForIdle(pool, 2));
  const int borrowed = pool.TryBorrowIdle();
  EXPECT_EQ(borrowed, last) << "the worker that became idle last is lent";
  EXPECT_EQ(pool.load().busy, 1u);
  EXPECT_EQ(pool.load().idle, 1u);
  EXPECT_NE(RunOne(pool), borrowed) << "a job while it is lent goes to the other worker";
  ASSERT_TRUE(WaitForIdle(pool, 1));
  pool.ReturnBorrowed(borrowed);
  EXPECT_EQ(pool.load().busy, 0u);
  ASSERT_TRUE(WaitForIdle(pool, 2));
  EXPECT_EQ(RunOne(pool), borrowed) << "given back, it is first in line";

  // One worker, lent: a job waits for it and runs once it is given back; nothing is lent while
  // a job waits.
  WorkerPool single(1, 10);
  ASSERT_TRUE(WaitForIdle(single, 1));
  const int only = single.TryBorrowIdle();
  ASSERT_EQ(only, 0);
  EXPECT_EQ(single.TryBorrowIdle(), -1) << "no idle worker left";
  std::promise<int> done;
  ASSERT_TRUE(single.TryPush([&done](int worker) { done.set_value(worker); }));
  auto ran = done.get_future();
  EXPECT_EQ(ran.wait_for(std::chrono::milliseconds(50)), std::future_status::timeout) << "it is lent";
  EXPECT_EQ(single.load().waiting, 1u);
  single.ReturnBorrowed(only);
  EXPECT_EQ(ran.get(), 0);
  single.Shutdown();
  EXPECT_EQ(single.TryBorrowIdle(), -1) << "stopped";
}

}  // namespace
}  // namespace curb::dds
