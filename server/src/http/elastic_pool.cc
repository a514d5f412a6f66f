#include "http/elastic_pool.h"

#include <algorithm>
#include <system_error>
#include <utility>

namespace d2delta::server::http {

ElasticPool::ElasticPool(size_t initial_threads, size_t max_threads)
    : max_threads_(std::max<size_t>(max_threads, 1)) {
  std::lock_guard<std::mutex> lock(mu_);
  const size_t n = std::min(std::max<size_t>(initial_threads, 1), max_threads_);
  for (size_t i = 0; i < n; ++i) threads_.emplace_back([this] { Work(); });
}

ElasticPool::~ElasticPool() { shutdown(); }

void ElasticPool::enqueue(std::function<void()> fn) {
  std::lock_guard<std::mutex> lock(mu_);
  jobs_.push_back(std::move(fn));
  // One idle thread per queued job; if there are fewer, a new thread.
  if (idle_ < jobs_.size() && threads_.size() < max_threads_ && !shutdown_) {
    try {
      threads_.emplace_back([this] { Work(); });
    } catch (const std::system_error&) {
      // No thread to be had (a pids limit): the job waits for a busy one.
    }
  }
  cv_.notify_one();
}

void ElasticPool::shutdown() {
  std::vector<std::thread> threads;
  {
    std::lock_guard<std::mutex> lock(mu_);
    shutdown_ = true;
    threads.swap(threads_);
  }
  cv_.notify_all();
  for (std::thread& t : threads) t.join();
}

size_t ElasticPool::threads() const {
  std::lock_guard<std::mutex> lock(mu_);
  return threads_.size();
}

void ElasticPool::Work() {
  for (;;) {
    std::function<void()> fn;
    {
      std::unique_lock<std::mutex> lock(mu_);
      ++idle_;
      cv_.wait(lock, [&] { return !jobs_.empty() || shutdown_; });
      --idle_;
      if (jobs_.empty()) return;  // shut down, nothing left
      fn = std::move(jobs_.front());
      jobs_.pop_front();
    }
    fn();
  }
}

}  // namespace d2delta::server::http
