#ifndef D2DELTA_BENCH_BARE_LOOP_H_
#define D2DELTA_BENCH_BARE_LOOP_H_

// The controller's loop thread minus its work (Controller's ThreadMain
// without RunCycle): an absolute-deadline sleep at SCHED_FIFO, recording how
// late each wake-up is. bench_loop_timing and d2load compare the
// controller's lateness with this loop's, measured in the same run under the
// same load, so what the machine itself adds cancels out of the ratio.

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <thread>

#include "absl/strings/str_cat.h"
#include "d2delta/core/loop_timing.h"

namespace d2delta::bench {

class BareLoop {
 public:
  /// @pre period_ns > 0; priority in [1, 99].
  BareLoop(int64_t period_ns, int priority)
      : period_ns_(period_ns), priority_(priority) {}
  ~BareLoop() { Stop(); }
  BareLoop(const BareLoop&) = delete;
  BareLoop& operator=(const BareLoop&) = delete;

  /// Starts the thread and, as Controller::Start does, sets its scheduler
  /// from outside; scheduler() says whether SCHED_FIFO was granted.
  void Start() {
    thread_ = std::thread([this] { Run(); });
    sched_param param{};
    param.sched_priority = priority_;
    const int err =
        pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &param);
    scheduler_ = err == 0
                     ? absl::StrCat("SCHED_FIFO priority ", priority_)
                     : absl::StrCat("default scheduler: SCHED_FIFO refused (",
                                    std::strerror(err), ")");
  }

  /// Wake-ups are recorded only while measuring (on from the start unless
  /// turned off, so a warm-up can be left out).
  void set_measuring(bool on) {
    measuring_.store(on, std::memory_order_relaxed);
  }

  void Stop() {
    running_.store(false, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
  }

  core::LoopTiming Summary() const { return histogram_->Summary(); }
  const std::string& scheduler() const { return scheduler_; }

 private:
  static int64_t MonotonicNs() {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  }

  void Run() {
    int64_t next = MonotonicNs() + period_ns_;
    while (running_.load(std::memory_order_acquire)) {
      timespec ts{static_cast<time_t>(next / 1'000'000'000),
                  static_cast<long>(next % 1'000'000'000)};  // NOLINT
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) ==
             EINTR) {
      }
      if (measuring_.load(std::memory_order_relaxed)) {
        histogram_->Record(std::max<int64_t>(0, MonotonicNs() - next),
                           period_ns_);
      }
      next += period_ns_;
      // Skip whole periods after a long stall, as the controller does,
      // instead of running them back to back.
      const int64_t now = MonotonicNs();
      if (now > next + period_ns_) {
        next += ((now - next) / period_ns_) * period_ns_;
      }
    }
  }

  const int64_t period_ns_;
  const int priority_;
  // On the heap: the histogram's bins are about 40 kB.
  const std::unique_ptr<core::LatenessHistogram> histogram_ =
      std::make_unique<core::LatenessHistogram>();
  std::atomic<bool> running_{true};
  std::atomic<bool> measuring_{true};
  std::string scheduler_;
  std::thread thread_;
};

}  // namespace d2delta::bench

#endif  // D2DELTA_BENCH_BARE_LOOP_H_
