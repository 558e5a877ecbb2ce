#include "curb/dds/worker_pool.hpp"

namespace curb::dds {

WorkerPool::WorkerPool(int threads, std::size_t capacity, std::function<void()> thread_init)
    : capacity_(capacity < 1 ? 1 : capacity) {
  const int n = threads < 1 ? 1 : threads;
  thread_count_ = static_cast<std::size_t>(n);
  for (int i = 0; i < n; ++i) {
    threads_.emplace_back([this, i, thread_init] {
      if (thread_init) thread_init();
      Run(i);
    });
  }
}

WorkerPool::~WorkerPool() { Shutdown(); }

bool WorkerPool::TryPush(Job job) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ || queue_.size() >= capacity_) return false;
    queue_.push_back(std::move(job));
  }
  cv_.notify_one();
  return true;
}

std::size_t WorkerPool::depth() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

WorkerPool::Load WorkerPool::load() const {
  std::lock_guard<std::mutex> lock(mu_);
  return Load{queue_.size(), busy_};
}

void WorkerPool::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  cv_.notify_all();
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

void WorkerPool::Run(int worker) {
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;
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
