#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_INTERRUPT_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_INTERRUPT_H_

// Internal to d2ctl: Ctrl-C handling for the commands that move the robot
// (move, watch, jog): the first Ctrl-C runs an action (stop, cancel), the
// second exits at once.

#include <signal.h>
#include <time.h>

#include <atomic>
#include <cstdlib>
#include <functional>
#include <thread>
#include <utility>

namespace d2delta::client::cli {

/// While alive, runs `action` on a thread of its own at the first Ctrl-C
/// (after BlockInterrupts()); a second Ctrl-C exits at once with 130.
class OnInterrupt {
 public:
  explicit OnInterrupt(std::function<void()> action)
      : thread_([this, action = std::move(action)] { Watch(action); }) {}
  ~OnInterrupt() {
    done_ = true;
    thread_.join();
  }
  OnInterrupt(const OnInterrupt&) = delete;
  OnInterrupt& operator=(const OnInterrupt&) = delete;
  /// True from just before the action runs.
  bool interrupted() const { return interrupted_; }

 private:
  void Watch(const std::function<void()>& action) {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    timespec tick{};
    tick.tv_nsec = 50'000'000;
    while (!done_) {
      if (sigtimedwait(&set, nullptr, &tick) != SIGINT) continue;
      if (interrupted_) std::_Exit(130);
      interrupted_ = true;
      action();
    }
  }

  std::atomic<bool> done_{false};
  std::atomic<bool> interrupted_{false};
  std::thread thread_;
};

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_INTERRUPT_H_
