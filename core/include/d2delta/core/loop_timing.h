#ifndef D2DELTA_CORE_LOOP_TIMING_H_
#define D2DELTA_CORE_LOOP_TIMING_H_

/// @file
/// Lateness statistics of a periodic real-time loop: how late each wake-up
/// came after its scheduled time. Used by the controller's thread and by the
/// bare-loop baseline of bench_loop_timing, so both measure the same way.

#include <array>
#include <atomic>
#include <cstdint>

namespace d2delta::core {

/// A summary: cycles, cycles late by more than one period, percentiles.
struct LoopTiming {
  uint64_t cycles = 0;
  uint64_t late_cycles = 0;  ///< Woke more than one period late.
  double p50_lateness_us = 0.0;
  double p99_lateness_us = 0.0;
  double max_lateness_us = 0.0;
};

/// 1 us bins up to 10 ms (later wake-ups land in the last bin). Record() is
/// lock-free and allocation-free (the loop's side); Summary() may run on any
/// thread at any time.
class LatenessHistogram {
 public:
  void Record(int64_t late_ns, int64_t period_ns);
  LoopTiming Summary() const;

 private:
  static constexpr int kBins = 10000;
  std::array<std::atomic<uint32_t>, kBins + 1> bins_{};
  std::atomic<uint64_t> cycles_{0};
  std::atomic<uint64_t> late_{0};
  std::atomic<int64_t> max_ns_{0};
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_LOOP_TIMING_H_
