#include "d2delta/core/jerk_profile.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

// Constant-jerk motion for tau seconds from state s.
AxisSample Advance(const AxisSample& s, double jerk, double tau) {
  return {s.position + s.velocity * tau + s.acceleration * tau * tau / 2 +
              jerk * tau * tau * tau / 6,
          s.velocity + s.acceleration * tau + jerk * tau * tau / 2,
          s.acceleration + jerk * tau, jerk};
}

// Jerk sign of each of the seven segments.
constexpr double kJerkSign[7] = {1, 0, -1, 0, -1, 0, 1};

}  // namespace

absl::Status AxisLimits::Validate() const {
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"max_velocity", max_velocity},
        {"max_acceleration", max_acceleration},
        {"max_jerk", max_jerk}}) {
    if (!std::isfinite(value) || !(value > 0.0)) {
      return util::WithErrorInfo(
          absl::InvalidArgumentError(absl::StrCat(field, " = ", Num(value),
                                                  " must be finite and > 0")),
          util::kReasonInvalidValue, field);
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<JerkProfile> JerkProfile::RestToRest(double start, double end,
                                                    const AxisLimits& limits) {
  if (absl::Status s = limits.Validate(); !s.ok()) return s;
  if (absl::Status s = CheckFinite("start", start); !s.ok()) return s;
  if (absl::Status s = CheckFinite("end", end); !s.ok()) return s;
  JerkProfile p;
  p.start_ = start;
  p.end_ = end;
  p.direction_ = end >= start ? 1.0 : -1.0;
  const double d = std::fabs(end - start);
  const double v_max = limits.max_velocity, a_max = limits.max_acceleration,
               j_max = limits.max_jerk;
  // Distance covered while accelerating from rest to v (and, by symmetry,
  // decelerating back): with a triangular acceleration when v < a^2/j, else
  // a trapezoidal one.
  auto accel_distance = [&](double v) {
    if (v <= a_max * a_max / j_max) return v * std::sqrt(v / j_max);
    return 0.5 * v * (v / a_max + a_max / j_max);
  };
  double v_peak = v_max;
  if (2.0 * accel_distance(v_max) > d) {
    // No cruise: the peak velocity whose accel + decel covers exactly d.
    v_peak = std::cbrt(0.25 * d * d * j_max);  // (d sqrt(j) / 2)^(2/3)
    if (v_peak > a_max * a_max / j_max) {
      const double b = a_max * a_max / j_max;
      v_peak = 0.5 * (-b + std::sqrt(b * b + 4.0 * d * a_max));
    }
  }
  double tj, ta;
  if (v_peak <= a_max * a_max / j_max) {
    tj = std::sqrt(v_peak / j_max);
    ta = 0.0;
  } else {
    tj = a_max / j_max;
    ta = v_peak / a_max - tj;
  }
  const double cruise =
      v_peak > 0.0 ? std::max(0.0, (d - 2.0 * accel_distance(v_peak)) / v_peak)
                   : 0.0;
  p.dt_ = {tj, ta, tj, cruise, tj, ta, tj};
  for (int i = 0; i < 7; ++i) p.jerk_seg_[i] = kJerkSign[i] * j_max;
  p.Integrate({0.0, 0.0, 0.0, 0.0});
  return p;
}

void JerkProfile::Integrate(const AxisSample& initial) {
  knots_[0] = initial;
  double total = 0.0;
  for (int i = 0; i < 7; ++i) {
    knots_[i + 1] = Advance(knots_[i], jerk_seg_[i], dt_[i]);
    total += dt_[i];
  }
  base_duration_s_ = total;
}

JerkProfile JerkProfile::Brake(double position, double velocity,
                               double acceleration, const AxisLimits& limits) {
  JerkProfile p;
  // Work in the direction of motion: v0 >= 0.
  p.direction_ = velocity < 0.0 ? -1.0 : 1.0;
  const double v0 = p.direction_ * velocity;
  const double a0 =
      std::clamp(p.direction_ * acceleration, -limits.max_acceleration,
                 limits.max_acceleration);
  const double j = limits.max_jerk, a_max = limits.max_acceleration;
  // Jerk -j takes the acceleration from a0 to -a_p, the plateau holds -a_p,
  // jerk +j brings it back to 0 exactly when the velocity reaches 0:
  //   v0 + (a0^2 - a_p^2) / (2j) - a_p^2 / (2j) - a_p * t_plateau = 0.
  double a_p = std::sqrt(std::max(0.0, j * v0 + 0.5 * a0 * a0));
  double plateau = 0.0;
  if (a_p > a_max) {
    a_p = a_max;
    plateau = (v0 + (a0 * a0 - 2.0 * a_max * a_max) / (2.0 * j)) / a_max;
  }
  double t1 = (a0 + a_p) / j, t3 = a_p / j;
  if (a0 < 0.0 && -a0 > a_p) {
    // Already braking harder than a monotone stop allows: release the
    // acceleration at once. On the profiles of this class (whose decelerating
    // phases satisfy a^2 / 2j <= v) this happens only by rounding.
    t1 = 0.0;
    t3 = -a0 / j;
    plateau = 0.0;
  }
  p.dt_ = {std::max(0.0, t1), std::max(0.0, plateau), t3, 0.0, 0.0, 0.0, 0.0};
  p.jerk_seg_ = {-j, 0.0, j, 0.0, 0.0, 0.0, 0.0};
  p.Integrate({0.0, v0, a0, 0.0});
  p.start_ = position;
  p.end_ = position + p.direction_ * p.knots_[7].position;
  return p;
}

absl::StatusOr<JerkProfile> JerkProfile::StretchedTo(double duration_s) const {
  if (!std::isfinite(duration_s) || duration_s < this->duration_s()) {
    return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                   "duration_s = ", Num(duration_s),
                                   " is shorter than the time-optimal ",
                                   Num(this->duration_s()), " s")),
                               util::kReasonInvalidValue, "duration_s");
  }
  JerkProfile out = *this;
  out.time_scale_ =
      base_duration_s_ > 0.0 ? duration_s / base_duration_s_ : 1.0;
  return out;
}

AxisSample JerkProfile::At(double t_s) const {
  // At and after the end: exactly the end, at rest (no rounding residue).
  if (t_s >= duration_s()) return {end_, 0.0, 0.0, 0.0};
  const double k = time_scale_;
  double tau = std::clamp(t_s / k, 0.0, base_duration_s_);
  int i = 0;
  while (i < 6 && tau > dt_[i]) {
    tau -= dt_[i];
    ++i;
  }
  tau = std::min(tau, dt_[i]);
  const AxisSample s = Advance(knots_[i], jerk_seg_[i], tau);
  // The end is exact: no rounding drift from summing segment states.
  const double position =
      (t_s >= duration_s()) ? end_ : start_ + direction_ * s.position;
  return {position, direction_ * s.velocity / k,
          direction_ * s.acceleration / (k * k),
          direction_ * s.jerk / (k * k * k)};
}

absl::StatusOr<SynchronisedMove> SynchroniseRestToRest(
    double theta1_from, double theta1_to, const AxisLimits& limits1,
    double theta4_from, double theta4_to, const AxisLimits& limits4) {
  absl::StatusOr<JerkProfile> a =
      JerkProfile::RestToRest(theta1_from, theta1_to, limits1);
  if (!a.ok()) return a.status();
  absl::StatusOr<JerkProfile> b =
      JerkProfile::RestToRest(theta4_from, theta4_to, limits4);
  if (!b.ok()) return b.status();
  const double t = std::max(a->duration_s(), b->duration_s());
  absl::StatusOr<JerkProfile> a2 = a->StretchedTo(t);
  absl::StatusOr<JerkProfile> b2 = b->StretchedTo(t);
  if (!a2.ok()) return a2.status();
  if (!b2.ok()) return b2.status();
  return SynchronisedMove{*a2, *b2};
}

}  // namespace d2delta::core
