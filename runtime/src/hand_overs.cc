#include "hand_overs.h"

#include <chrono>
#include <iterator>
#include <utility>

namespace d2delta::runtime::internal {

// How often a waiting task looks again: the loop's state changes at most
// once per cycle (1 ms by default).
constexpr auto kPollInterval = std::chrono::milliseconds(1);

HandOvers::HandOvers(const core::Clock* clock)
    : clock_(clock), thread_([this] { Run(); }) {}

HandOvers::~HandOvers() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void HandOvers::Add(Task task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    added_.push_back(std::move(task));
  }
  wake_.notify_one();
}

void HandOvers::AwaitIdle() {
  std::unique_lock<std::mutex> lock(mu_);
  idle_.wait(lock, [this] { return added_.empty() && working_ == 0; });
}

size_t HandOvers::pending() const {
  std::lock_guard<std::mutex> lock(mu_);
  return added_.size() + working_;
}

void HandOvers::Run() {
  std::vector<Task> tasks;  // only this thread touches them
  while (true) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (tasks.empty()) {
        wake_.wait(lock, [this] { return !added_.empty() || stopping_; });
      } else {
        wake_.wait_for(lock, kPollInterval, [this] { return !added_.empty(); });
      }
      std::move(added_.begin(), added_.end(), std::back_inserter(tasks));
      added_.clear();
      working_ = tasks.size();
      if (stopping_ && tasks.empty()) return;
    }
    // Polled without the lock: a task may add another (it is polled on the
    // next pass) and answers its caller from here.
    const int64_t now_ns = clock_->NowNs();
    size_t kept = 0;
    for (size_t i = 0; i < tasks.size(); ++i) {
      if (tasks[i](now_ns)) continue;
      if (kept != i) tasks[kept] = std::move(tasks[i]);
      ++kept;
    }
    tasks.resize(kept);
    std::lock_guard<std::mutex> lock(mu_);
    working_ = tasks.size();
    if (working_ == 0 && added_.empty()) idle_.notify_all();
  }
}

}  // namespace d2delta::runtime::internal
