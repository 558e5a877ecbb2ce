#include "curb/dds/worker_pool.hpp"

#include <algorithm>

namespace curb::dds {

WorkerPool::WorkerPool(int threads, std::size_t capacity, std::function<void()> thread_init)
    : capacity_(capacity < 1 ? 1 : capacity) {
  const int n = threads < 1 ? 1 : threads;
  thread_count_ = static_cast<std::size_t>(n);
  for (int i = 0; i < n; ++i) waiters_.push_back(std::make_unique<Waiter>());
  for (int i = 0; i < n; ++i) {
    threads_.emplace_back([this, i, thread_init] {
      if (thread_init) thread_init();
      Run(i);
    });
  }
}

WorkerPool::~WorkerPool() { Shutdown(); }

bool WorkerPool::TryPush(Job job) {
  Waiter* wake = nullptr;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ || queue_.size() >= capacity_) return false;
    queue_.push_back(std::move(job));
    if (!idle_.empty()) {
      wake = waiters_[static_cast<std::size_t>(idle_.back())].get();
      idle_.pop_back();
      wake->signalled = true;
    }
  }
  // No idle worker: a busy one takes the job when it finishes its own.
  if (wake != nullptr) wake->cv.notify_one();
  return true;
}

std::size_t WorkerPool::depth() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

WorkerPool::Load WorkerPool::load() const {
  std::lock_guard<std::mutex> lock(mu_);
  return Load{queue_.size(), busy_, idle_.size()};
}

int WorkerPool::TryBorrowIdle() {
  std::lock_guard<std::mutex> lock(mu_);
  if (stopping_ || !queue_.empty() || idle_.empty()) return -1;
  const int worker = idle_.back();
  idle_.pop_back();
  ++busy_;
  return worker;
}

void WorkerPool::ReturnBorrowed(int worker) {
  Waiter* wake = nullptr;
  {
    std::lock_guard<std::mutex> lock(mu_);
    --busy_;
    if (!queue_.empty() && !stopping_) {
      // A job came while the worker was lent: it runs it now (it still waits on its own
      // condition variable, off the idle list).
      wake = waiters_[static_cast<std::size_t>(worker)].get();
      wake->signalled = true;
    } else {
      idle_.push_back(worker);
    }
  }
  if (wake != nullptr) wake->cv.notify_one();
}

void WorkerPool::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  for (auto& w : waiters_) w->cv.notify_all();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

void WorkerPool::Run(int worker) {
  Waiter& me = *waiters_[static_cast<std::size_t>(worker)];
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      while (!stopping_ && queue_.empty()) {
        idle_.push_back(worker);
        me.cv.wait(lock, [this, &me] { return stopping_ || me.signalled; });
        if (me.signalled) {
          me.signalled = false;  // TryPush took this worker off idle_
        } else {
          idle_.erase(std::remove(idle_.begin(), idle_.end(), worker), idle_.end());  // stopping
        }
        // A worker that finished its own job may have taken this one first: wait again.
      }
      if (queue_.empty()) return;  // stopping, and every queued job has run
      job = std::move(queue_.front());
      queue_.pop_front();
      ++busy_;
    }
    job(worker);
    std::lock_guard<std::mutex> lock(mu_);
    --busy_;
  }
}

}  // namespace curb::dds
