#ifndef D2DELTA_RUNTIME_TICKER_H_
#define D2DELTA_RUNTIME_TICKER_H_

// One thread that calls registered tasks every millisecond. The
// motion service drives its state streams and motion waiters with it (the
// gRPC callback API has no timers). Tasks run under the ticker's lock, so
// Remove() returns only when the task is not running and never will again.
// A task returns false to be removed. The lock is recursive because a gRPC
// reaction may run inline in a task and remove that same task.

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <thread>

namespace d2delta::runtime::internal {

class Ticker {
 public:
  using Task = std::function<bool(int64_t steady_now_ns)>;

  Ticker() : thread_([this] { Run(); }) {}
  ~Ticker() {
    running_.store(false);
    thread_.join();
  }
  Ticker(const Ticker&) = delete;
  Ticker& operator=(const Ticker&) = delete;

  void Add(const void* key, Task task) {
    std::lock_guard<std::recursive_mutex> lock(mu_);
    tasks_[key] = std::move(task);
  }
  void Remove(const void* key) {
    std::lock_guard<std::recursive_mutex> lock(mu_);
    tasks_.erase(key);
  }

 private:
  void Run() {
    auto next = std::chrono::steady_clock::now();
    while (running_.load()) {
      next += std::chrono::milliseconds(1);
      std::this_thread::sleep_until(next);
      const auto now = std::chrono::steady_clock::now();
      if (now > next + std::chrono::milliseconds(5)) next = now;  // no bursts
      const int64_t now_ns =
          std::chrono::duration_cast<std::chrono::nanoseconds>(
              now.time_since_epoch())
              .count();
      std::lock_guard<std::recursive_mutex> lock(mu_);
      // A task may remove itself while running: step past it first.
      for (auto it = tasks_.begin(); it != tasks_.end();) {
        const void* key = it->first;
        Task& task = it->second;
        ++it;
        if (!task(now_ns)) tasks_.erase(key);
      }
    }
  }

  std::recursive_mutex mu_;
  std::map<const void*, Task> tasks_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

}  // namespace d2delta::runtime::internal

#endif  // D2DELTA_RUNTIME_TICKER_H_
