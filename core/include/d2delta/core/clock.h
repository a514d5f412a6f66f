#ifndef D2DELTA_CORE_CLOCK_H_
#define D2DELTA_CORE_CLOCK_H_

/// @file
/// Time for the controller and backends, injected so tests are
/// deterministic: a monotonic clock in nanoseconds.

#include <atomic>
#include <cstdint>

namespace d2delta::core {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Monotonic time in nanoseconds (origin unspecified).
  virtual int64_t NowNs() const = 0;
};

/// std::chrono::steady_clock.
class SteadyClock final : public Clock {
 public:
  int64_t NowNs() const override;
};

/// A clock that moves only when told to (tests, simulation). Thread-safe.
class SteppedClock final : public Clock {
 public:
  explicit SteppedClock(int64_t start_ns = 0) : now_ns_(start_ns) {}
  int64_t NowNs() const override { return now_ns_.load(); }
  void AdvanceNs(int64_t delta_ns) { now_ns_.fetch_add(delta_ns); }
  void AdvanceS(double delta_s) {
    AdvanceNs(static_cast<int64_t>(delta_s * 1e9));
  }

 private:
  std::atomic<int64_t> now_ns_;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_CLOCK_H_
