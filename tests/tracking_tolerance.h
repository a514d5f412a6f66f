#ifndef D2DELTA_TESTS_TRACKING_TOLERANCE_H_
#define D2DELTA_TESTS_TRACKING_TOLERANCE_H_

#include <cmath>
#include <limits>
#include <vector>

namespace d2delta::testing {

// The measured tool tracks the plan within 0.2 mm with the default simulator
// (docs/motion.md) on the cycles that ran on time (OnTimeSamples). Under
// AddressSanitizer everything runs several times slower; there the bound
// only guards against gross errors.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr double kTrackingToleranceMm = 1.0;
#else
inline constexpr double kTrackingToleranceMm = 0.2;
#endif

// After a late cycle the simulated drives run on at the commanded velocity,
// at most 2 zeta / wn = 9.5 ms of travel ahead of the last setpoint (the
// default simulator) whatever the stall: 1 mm at 100 mm/s.
inline constexpr double kLateTrackingToleranceMm = 2.0;

// Which samples of an execution record (their time_s, one per cycle) ran on
// time, as client/python/d2delta/_tracking.py decides it: not within 20 ms
// (three servo time constants) after a cycle that started more than 1.5 ms
// after the one before it. A stalled loop (a loaded machine, a VM's host
// taking the CPU) lets the drives run on; those samples measure the
// computer, not the motion. The deterministic form of the 0.2 mm bound, on
// a stepped clock, is controller_test's.
inline std::vector<bool> OnTimeSamples(const std::vector<double>& times_s) {
  constexpr double kLateGapS = 1.5e-3;
  constexpr double kSettleS = 0.020;
  std::vector<bool> on_time;
  on_time.reserve(times_s.size());
  double last_late_s = -std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < times_s.size(); ++i) {
    if (i > 0 && times_s[i] - times_s[i - 1] > kLateGapS) {
      last_late_s = times_s[i];
    }
    on_time.push_back(times_s[i] - last_late_s > kSettleS);
  }
  return on_time;
}

}  // namespace d2delta::testing

#endif  // D2DELTA_TESTS_TRACKING_TOLERANCE_H_
