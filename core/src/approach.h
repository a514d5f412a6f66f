#ifndef D2DELTA_CORE_SRC_APPROACH_H_
#define D2DELTA_CORE_SRC_APPROACH_H_

// Internal: the discrete-time, time-optimal approach of a quantity x to a
// target with |dx/dt| <= max_rate and |d2x/dt2| <= max_rate_change, one
// control cycle at a time. Used for the speed override's scale (x = k) and
// for each jog axis (x = velocity: rate = acceleration, rate change = jerk).

#include <algorithm>
#include <cmath>

namespace d2delta::core::internal {

/// The constant second derivative to apply over the next cycle of `dt_s`.
/// Two cycles that land exactly on the target with zero rate when that is
/// within `max_rate_change` (so it never overshoots or chatters); else the
/// fastest rate (at most max_rate) from which braking at max_rate_change,
/// one cycle at a time, still stops short of the target. No allocation.
inline double ApproachRateChange(double error, double rate, double max_rate,
                                 double max_rate_change, double dt_s) {
  const double dt = dt_s;
  const double slack = max_rate_change * (1.0 + 1e-9);
  const double land = error / (dt * dt) - 1.5 * rate / dt;
  const double then = -rate / dt - land;
  if (std::fabs(land) <= slack && std::fabs(then) <= slack) return land;
  const double sign = error >= 0.0 ? 1.0 : -1.0;
  const double room = sign * error - 0.5 * sign * rate * dt;
  const double b = max_rate_change;
  const double goal =
      room <= 0.0
          ? 0.0
          : std::min(max_rate,
                     -b * dt + std::sqrt(b * b * dt * dt + 2.0 * b * room));
  return std::clamp((sign * goal - rate) / dt, -b, b);
}

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_APPROACH_H_
