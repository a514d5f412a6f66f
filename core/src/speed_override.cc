#include "d2delta/core/speed_override.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "approach.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

// Relative slack for rounding: the plan itself runs exactly at its limits.
constexpr double kRelativeSlack = 1e-9;
constexpr double kAbsoluteSlack = 1e-9;

bool Within(double value, double limit) {
  return std::fabs(value) <= limit * (1.0 + kRelativeSlack) + kAbsoluteSlack;
}

absl::Status CheckPositive(const char* field, double value) {
  if (std::isfinite(value) && value > 0.0) return absl::OkStatus();
  return util::WithErrorInfo(
      absl::InvalidArgumentError(
          absl::StrCat(field, " = ", Num(value), " must be finite and > 0")),
      util::kReasonInvalidValue, field);
}

}  // namespace

absl::Status SpeedOverrideOptions::Validate() const {
  if (absl::Status s = CheckPositive("max_rate_per_s", max_rate_per_s);
      !s.ok()) {
    return s;
  }
  return CheckPositive("max_rate_change_per_s2", max_rate_change_per_s2);
}

PathState ScaledPathState(const PathState& plan, double k, double k_dot,
                          double k_ddot) {
  PathState out = plan;
  out.s_dot = plan.s_dot * k;
  out.s_ddot = plan.s_ddot * k * k + plan.s_dot * k_dot;
  out.s_dddot = plan.s_dddot * k * k * k + 3.0 * plan.s_ddot * k * k_dot +
                plan.s_dot * k_ddot;
  return out;
}

SpeedOverrideGovernor::SpeedOverrideGovernor(
    const SpeedOverrideOptions& options, double period_s)
    : options_(options), period_s_(period_s) {}

void SpeedOverrideGovernor::Reset(double scale) {
  k_ = std::clamp(scale, 0.0, 1.0);
  k_dot_ = 0.0;
  k_ddot_ = 0.0;
}

bool SpeedOverrideGovernor::Admissible(const Trajectory& t, double tau_s,
                                       double k, double k_dot,
                                       double k_ddot) const {
  // At both ends of the cycle: the plan's jerk may switch inside it.
  const double dt = period_s_;
  const double tau1 =
      tau_s + k * dt + 0.5 * k_dot * dt * dt + k_ddot * dt * dt * dt / 6.0;
  const double k1 = k + k_dot * dt + 0.5 * k_ddot * dt * dt;
  const double k_dot1 = k_dot + k_ddot * dt;
  return AdmissibleAt(t, tau_s, k, k_dot, k_ddot) &&
         AdmissibleAt(t, tau1, k1, k_dot1, k_ddot);
}

bool SpeedOverrideGovernor::AdmissibleAt(const Trajectory& t, double tau_s,
                                         double k, double k_dot,
                                         double k_ddot) const {
  if (k < -kAbsoluteSlack || k > 1.0 + kAbsoluteSlack) return false;
  const PathState plan = t.StateAt(tau_s);
  const AxisLimits& limits = t.section_limits(plan.section);
  const PathState run = ScaledPathState(plan, k, k_dot, k_ddot);
  return Within(run.s_dot, limits.max_velocity) &&
         Within(run.s_ddot, limits.max_acceleration) &&
         Within(run.s_dddot, limits.max_jerk);
}

double SpeedOverrideGovernor::SettlingRateChange(double k_dot) const {
  const double beta = options_.max_rate_change_per_s2;
  return std::clamp(-k_dot / period_s_, -beta, beta);
}

bool SpeedOverrideGovernor::CanSettle(const Trajectory& t, double tau_s,
                                      double k, double k_dot) const {
  const double dt = period_s_;
  // At most max_rate / (max_rate_change dt) cycles: 200 with the defaults.
  for (int i = 0; i < 100000 && k_dot != 0.0; ++i) {
    const double kdd = SettlingRateChange(k_dot);
    if (!Admissible(t, tau_s, k, k_dot, kdd)) return false;
    tau_s += k * dt + 0.5 * k_dot * dt * dt + kdd * dt * dt * dt / 6.0;
    k += k_dot * dt + 0.5 * kdd * dt * dt;
    const double next = k_dot + kdd * dt;
    // The last step lands on zero exactly.
    k_dot = (next > 0.0) == (k_dot > 0.0) && next != 0.0 ? next : 0.0;
  }
  return k >= -kAbsoluteSlack && k <= 1.0 + kAbsoluteSlack;
}

double SpeedOverrideGovernor::Step(const Trajectory& t, double tau_s,
                                   double target, double dt_s) {
  target = std::isfinite(target) ? std::clamp(target, 0.0, 1.0) : k_;
  const double dt = period_s_;
  const double wanted =
      internal::ApproachRateChange(target - k_, k_dot_, options_.max_rate_per_s,
                                   options_.max_rate_change_per_s2, dt);
  auto next_state = [&](double kdd, double* k1, double* kd1) {
    *k1 = k_ + k_dot_ * dt + 0.5 * kdd * dt * dt;
    *kd1 = k_dot_ + kdd * dt;
    return tau_s + k_ * dt + 0.5 * k_dot_ * dt * dt + kdd * dt * dt * dt / 6.0;
  };
  double kdd = SettlingRateChange(k_dot_);
  if (wanted != kdd) {
    double k1, kd1;
    const double tau1 = next_state(wanted, &k1, &kd1);
    if (Admissible(t, tau_s, k_, k_dot_, wanted) &&
        CanSettle(t, tau1, k1, kd1)) {
      kdd = wanted;
    }
  }
  // The step itself uses the cycle's real length (longer after a late
  // cycle); the look-ahead above assumed the nominal period.
  const double h = dt_s;
  const double tau_next =
      tau_s + k_ * h + 0.5 * k_dot_ * h * h + kdd * h * h * h / 6.0;
  k_ = std::clamp(k_ + k_dot_ * h + 0.5 * kdd * h * h, 0.0, 1.0);
  const double kd_next = k_dot_ + kdd * h;
  k_dot_ = std::fabs(kd_next) < 1e-12 ? 0.0 : kd_next;
  if (std::fabs(target - k_) < 1e-12 && k_dot_ == 0.0) k_ = target;
  k_ddot_ = kdd;
  return tau_next;
}

}  // namespace d2delta::core
