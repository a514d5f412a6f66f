#ifndef D2DELTA_RUNTIME_SRC_HAND_OVERS_H_
#define D2DELTA_RUNTIME_SRC_HAND_OVERS_H_

// Internal: the one thread on which calls that wait for the control loop
// are worked and answered (docs/dev/design.md, "Hand-overs"). A task is polled
// as soon as it is added and then every millisecond until it returns true
// (it has answered its caller). No RPC thread ever waits for the loop: a
// waiting call costs a task here, not one of gRPC's two callback threads.
// Tasks run one at a time, in the order they were added, so what they share
// (the start of motions) needs no lock.

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "d2delta/core/clock.h"

namespace d2delta::runtime::internal {

class HandOvers {
 public:
  /// Polled with the clock's time; returns true once it has answered.
  using Task = std::function<bool(int64_t now_ns)>;

  /// Starts the thread. `clock` must outlive this.
  explicit HandOvers(const core::Clock* clock);
  /// Polls what is left until it has answered, then ends the thread.
  ~HandOvers();
  HandOvers(const HandOvers&) = delete;
  HandOvers& operator=(const HandOvers&) = delete;

  /// Wakes the thread, which polls `task` before it sleeps again.
  void Add(Task task);
  /// Returns once every task has answered (each must answer on its own,
  /// e.g. UNAVAILABLE while shutting down). Tasks added later are still
  /// polled, until the destructor.
  void AwaitIdle();
  /// Tasks added and not yet answered (for tests and metrics).
  size_t pending() const;

 private:
  void Run();

  const core::Clock* const clock_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  std::condition_variable idle_;
  std::vector<Task> added_;  // by Add, not yet taken by the thread
  size_t working_ = 0;       // taken by the thread, not yet answered
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace d2delta::runtime::internal

#endif  // D2DELTA_RUNTIME_SRC_HAND_OVERS_H_
