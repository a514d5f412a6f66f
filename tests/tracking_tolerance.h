#ifndef D2DELTA_TESTS_TRACKING_TOLERANCE_H_
#define D2DELTA_TESTS_TRACKING_TOLERANCE_H_

namespace d2delta::testing {

// The measured tool tracks the plan within 0.2 mm with the default simulator
// (docs/motion.md). Under AddressSanitizer everything runs several times
// slower and the real-time loop wakes late, which shows up as tracking error;
// there the bound only guards against gross errors.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr double kTrackingToleranceMm = 1.0;
#else
inline constexpr double kTrackingToleranceMm = 0.2;
#endif

}  // namespace d2delta::testing

#endif  // D2DELTA_TESTS_TRACKING_TOLERANCE_H_
