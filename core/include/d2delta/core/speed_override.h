#ifndef D2DELTA_CORE_SPEED_OVERRIDE_H_
#define D2DELTA_CORE_SPEED_OVERRIDE_H_

/// @file
/// The speed override: a time scaling of the running trajectory. The plan
/// runs on its own time tau, and the loop advances tau by k dt, where the
/// scale k in [0, 1] follows the operator's override smoothly. Along the
/// path the executed motion is then
///
///   v = s' k,   a = s'' k^2 + s' k_dot,
///   j = s''' k^3 + 3 s'' k k_dot + s' k_ddot,
///
/// (primes: derivatives of the plan in tau). At a constant k every limit
/// scales down (v by k, a by k^2, j by k^3); a changing k adds the k_dot and
/// k_ddot terms, which could push a motion that is already at its
/// acceleration or jerk limit beyond it. So each cycle the governor takes
/// the step toward the target (|k_dot| <= max_rate, |k_ddot| <=
/// max_rate_change) only if it keeps |a| and |j| within the section's limits
/// now and if, from the state it leads to, bringing k_dot back to zero at
/// max_rate_change keeps them along the plan's actual future; otherwise it
/// brakes k_dot (a step the previous cycle proved safe) or holds k. Nothing
/// is assumed about the plan beyond sampling it, so the guarantee holds on
/// the control cycle's samples (docs/operating.md).

#include "absl/status/status.h"
#include "d2delta/core/trajectory.h"

namespace d2delta::core {

struct SpeedOverrideOptions {
  /// Fastest change of the scale k, 1/s (5: from 100 to 0 % in 0.2 s plus
  /// 0.1 s of ramps, when the motion's limits leave room for it).
  double max_rate_per_s = 5.0;
  /// Fastest change of that rate, 1/s^2.
  double max_rate_change_per_s2 = 50.0;
  /// Each finite and > 0. @return INVALID_ARGUMENT naming the field.
  absl::Status Validate() const;
};

/// The executed path state at plan state `plan` with scale k and rates.
PathState ScaledPathState(const PathState& plan, double k, double k_dot,
                          double k_ddot);

class SpeedOverrideGovernor {
 public:
  /// @pre options.Validate().ok(); period_s > 0 (the control period the
  ///   safety look-ahead steps with).
  SpeedOverrideGovernor(const SpeedOverrideOptions& options, double period_s);

  /// Sets k to `scale` at once with no rate: only while nothing runs.
  void Reset(double scale);
  /// One cycle of `dt_s` along `trajectory` from plan time `tau_s` toward
  /// `target` (clamped to [0, 1]). @return the new plan time. No allocation.
  double Step(const Trajectory& trajectory, double tau_s, double target,
              double dt_s);

  double scale() const { return k_; }
  double rate_per_s() const { return k_dot_; }
  /// The k_ddot the last Step used.
  double rate_change_per_s2() const { return k_ddot_; }

 private:
  // Whether cycle (k, k_dot, k_ddot) at plan time tau keeps the limits.
  bool Admissible(const Trajectory& t, double tau_s, double k, double k_dot,
                  double k_ddot) const;
  bool AdmissibleAt(const Trajectory& t, double tau_s, double k, double k_dot,
                    double k_ddot) const;
  // Whether, from (tau, k, k_dot), braking k_dot to zero keeps them.
  bool CanSettle(const Trajectory& t, double tau_s, double k,
                 double k_dot) const;
  // k_ddot that brings k_dot toward zero within this cycle's bound.
  double SettlingRateChange(double k_dot) const;

  SpeedOverrideOptions options_;
  double period_s_;
  double k_ = 1.0;
  double k_dot_ = 0.0;
  double k_ddot_ = 0.0;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_SPEED_OVERRIDE_H_
