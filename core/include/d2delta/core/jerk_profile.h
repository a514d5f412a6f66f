#ifndef D2DELTA_CORE_JERK_PROFILE_H_
#define D2DELTA_CORE_JERK_PROFILE_H_

/// @file
/// Time-optimal jerk-limited 1-D motion from rest to rest (the seven-segment
/// "S-curve"), in any unit (rad for joints, mm for path length), and the
/// time-optimal jerk-limited stop from a moving state (the controller's
/// category 1 and 2 stops).

#include <array>

#include "absl/status/statusor.h"

namespace d2delta::core {

/// Limits of one axis; units per second, per second squared, per second
/// cubed of whatever the axis measures.
struct AxisLimits {
  double max_velocity = 0.0;
  double max_acceleration = 0.0;
  double max_jerk = 0.0;

  /// Each finite and > 0. @return INVALID_ARGUMENT naming the field.
  absl::Status Validate() const;
};

/// Position, velocity, acceleration and jerk at one time.
struct AxisSample {
  double position = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
  double jerk = 0.0;
};

class JerkProfile {
 public:
  /// The time-optimal rest-to-rest motion from `start` to `end`: jerk
  /// +-max_jerk or 0 in seven segments, peak acceleration and velocity at
  /// most the limits, reached only when the distance allows.
  /// @return INVALID_ARGUMENT for invalid limits or non-finite positions.
  static absl::StatusOr<JerkProfile> RestToRest(double start, double end,
                                                const AxisLimits& limits);

  /// The same path slowed down uniformly in time to last `duration_s`
  /// (>= duration_s()): velocity scales by 1/k, acceleration 1/k^2, jerk
  /// 1/k^3 with k = duration_s / this->duration_s(). Used to synchronise
  /// axes. @return INVALID_ARGUMENT if shorter than this profile.
  absl::StatusOr<JerkProfile> StretchedTo(double duration_s) const;

  /// The time-optimal jerk-limited stop from (position, velocity,
  /// acceleration) to rest: jerk -max_jerk down to a peak deceleration (at
  /// most max_acceleration), a plateau if needed, +max_jerk back to zero
  /// acceleration exactly when the velocity reaches zero. The acceleration is
  /// clamped to the limit first. If the state already decelerates harder
  /// than a monotone stop allows (a0^2 / 2j > v0), the deceleration is
  /// released at once and the end velocity undershoots zero by at most
  /// a0^2 / 2j - v0 (on the profiles of this class only by rounding: their
  /// decelerating phases keep a^2 / 2j <= v). Closed form, no allocation,
  /// usable on the control loop.
  /// @pre limits.Validate().ok() and all inputs finite.
  static JerkProfile Brake(double position, double velocity,
                           double acceleration, const AxisLimits& limits);

  double duration_s() const { return time_scale_ * base_duration_s_; }
  double start() const { return start_; }
  double end() const { return end_; }

  /// The motion at time t (clamped to [0, duration_s()]).
  AxisSample At(double t_s) const;

  /// The seven segment durations of the unstretched profile (s).
  const std::array<double, 7>& segment_durations_s() const { return dt_; }

 private:
  JerkProfile() = default;
  void Integrate(const AxisSample& initial);  // knots_ and base duration

  double start_ = 0.0, end_ = 0.0;
  double direction_ = 1.0;            // sign of end - start
  std::array<double, 7> jerk_seg_{};  // signed jerk of each segment
  std::array<double, 7> dt_{};
  std::array<AxisSample, 8> knots_{};  // state at each segment start (+end)
  double base_duration_s_ = 0.0;
  double time_scale_ = 1.0;
};

/// Joint-space move of both joints that starts and ends at the same time:
/// each joint's time-optimal profile, the faster one stretched to the
/// slower one's duration.
struct SynchronisedMove {
  JerkProfile theta1;
  JerkProfile theta4;
  double duration_s() const { return theta1.duration_s(); }
};
absl::StatusOr<SynchronisedMove> SynchroniseRestToRest(
    double theta1_from, double theta1_to, const AxisLimits& limits1,
    double theta4_from, double theta4_to, const AxisLimits& limits4);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_JERK_PROFILE_H_
