#include "d2delta/core/sim_backend.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

absl::Status Positive(const char* field, double value) {
  if (std::isfinite(value) && value > 0.0) return absl::OkStatus();
  return util::WithErrorInfo(
      absl::InvalidArgumentError(
          absl::StrCat(field, " = ", Num(value), " must be finite and > 0")),
      util::kReasonInvalidValue, field);
}

absl::Status NonNegative(const char* field, double value) {
  if (std::isfinite(value) && value >= 0.0) return absl::OkStatus();
  return util::WithErrorInfo(
      absl::InvalidArgumentError(
          absl::StrCat(field, " = ", Num(value), " must be finite and >= 0")),
      util::kReasonInvalidValue, field);
}

}  // namespace

std::string FaultWordToString(uint32_t w) {
  if (w == 0) return "none";
  std::string out;
  const std::pair<uint32_t, const char*> names[] = {
      {kFaultDriveTheta1, "drive theta1"},
      {kFaultDriveTheta4, "drive theta4"},
      {kFaultEncoderDropout, "encoder dropout"},
      {kFaultCommTimeout, "communication timeout"},
      {kFaultEmergencyStop, "emergency stop"}};
  for (const auto& [bit, name] : names) {
    if (w & bit) absl::StrAppend(&out, out.empty() ? "" : ", ", name);
  }
  return out;
}

absl::Status SimOptions::Validate() const {
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"natural_frequency_hz",
                                       natural_frequency_hz},
        {"damping_ratio", damping_ratio},
        {"max_velocity_rad_per_s", max_velocity_rad_per_s},
        {"max_acceleration_rad_per_s2", max_acceleration_rad_per_s2},
        {"quick_stop_deceleration_rad_per_s2",
         quick_stop_deceleration_rad_per_s2},
        {"coast_time_constant_s", coast_time_constant_s}}) {
    if (absl::Status s = Positive(field, value); !s.ok()) return s;
  }
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"position_noise_rad",
                                       position_noise_rad},
        {"velocity_noise_rad_per_s", velocity_noise_rad_per_s},
        {"latency_ns", static_cast<double>(latency_ns)},
        {"counts_per_revolution",
         static_cast<double>(counts_per_revolution)}}) {
    if (absl::Status s = NonNegative(field, value); !s.ok()) return s;
  }
  if (step_ns <= 0 || step_ns > 1'000'000) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "step_ns = ", step_ns, " must be within [1, 1000000] ns")),
        util::kReasonInvalidValue, "step_ns");
  }
  if (digital_outputs < 0 || digital_outputs > 64) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "digital_outputs = ", digital_outputs, " must be within [0, 64]")),
        util::kReasonInvalidValue, "digital_outputs");
  }
  if (absl::Status s = CheckFinite("initial_position.theta1_rad",
                                   initial_position.theta1_rad);
      !s.ok()) {
    return s;
  }
  return CheckFinite("initial_position.theta4_rad",
                     initial_position.theta4_rad);
}

SimBackend::SimBackend(const SimOptions& options, const Clock* clock)
    : options_(options),
      clock_(clock),
      referenced_(options.referenced),
      rng_(options.noise_seed),
      outputs_(static_cast<size_t>(options.digital_outputs), false) {
  joints_[0].x = joints_[0].target = options.initial_position.theta1_rad;
  joints_[1].x = joints_[1].target = options.initial_position.theta4_rad;
  sim_time_ns_ = clock_->NowNs();
  output_log_.reserve(1024);
}

BackendCapabilities SimBackend::capabilities() const {
  BackendCapabilities c;
  c.max_cycle_hz = 1e9 / static_cast<double>(options_.step_ns);
  c.max_velocity_rad_per_s = options_.max_velocity_rad_per_s;
  c.max_acceleration_rad_per_s2 = options_.max_acceleration_rad_per_s2;
  c.digital_outputs = options_.digital_outputs;
  return c;
}

absl::Status SimBackend::Open() {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  open_ = true;
  return absl::OkStatus();
}

void SimBackend::Close() {
  std::lock_guard<std::mutex> lock(mu_);
  enabled_ = false;
  quick_stopping_ = false;
  open_ = false;
}

uint32_t SimBackend::FaultWord() const {
  return latched_ | (estop_ ? kFaultEmergencyStop : 0u) |
         (dropout_active_ ? kFaultEncoderDropout : 0u) |
         (comm_timeout_active_ ? kFaultCommTimeout : 0u);
}

absl::Status SimBackend::Enable() {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  if (!open_) return absl::FailedPreconditionError("sim backend is not open");
  if (const uint32_t f = FaultWord(); f != 0) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "cannot enable the drives: fault ", FaultWordToString(f))),
        (f & kFaultEmergencyStop) != 0 ? util::kReasonEmergencyStopActive
                                       : util::kReasonControllerFault,
        {{util::kMetaFaultWord, absl::StrCat(f)}});
  }
  if (!enabled_ || quick_stopping_) {
    // Bumpless: hold where the joints are (a quick stop ends here, like a
    // drive's "enable operation" in quick stop active).
    for (Joint& j : joints_) {
      j.target = j.x;
      j.ff = 0.0;
    }
    pending_size_ = 0;
  }
  enabled_ = true;
  quick_stopping_ = false;
  return absl::OkStatus();
}

void SimBackend::Disable() {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  enabled_ = false;
  quick_stopping_ = false;
}

void SimBackend::QuickStop() {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  BeginQuickStop();
}

void SimBackend::BeginQuickStop() {
  if (!enabled_) return;  // unpowered joints cannot brake: they coast
  quick_stopping_ = true;
  pending_size_ = 0;  // setpoints not yet applied are dropped
  if (joints_[0].v == 0.0 && joints_[1].v == 0.0) {
    quick_stopping_ = false;
    enabled_ = false;
  }
}

double SimBackend::Accel(const Joint& j, double x, double v) const {
  if (!enabled_) return -v / options_.coast_time_constant_s;
  const double wn = 2.0 * M_PI * options_.natural_frequency_hz;
  double a =
      wn * wn * (j.target - x) + 2.0 * options_.damping_ratio * wn * (j.ff - v);
  a = std::clamp(a, -options_.max_acceleration_rad_per_s2,
                 options_.max_acceleration_rad_per_s2);
  // The drive's velocity limit: no further acceleration beyond it.
  const double vmax = options_.max_velocity_rad_per_s;
  if ((v >= vmax && a > 0.0) || (v <= -vmax && a < 0.0)) a = 0.0;
  return a;
}

void SimBackend::StepQuickStop(double dt) {
  // Constant deceleration to rest, each joint on its own (the drives do not
  // know the path), then power off.
  const double decel = options_.quick_stop_deceleration_rad_per_s2;
  bool at_rest = true;
  for (Joint& j : joints_) {
    const double speed = std::fabs(j.v);
    const double sign = j.v > 0.0 ? 1.0 : -1.0;
    if (speed <= decel * dt) {
      j.x += 0.5 * j.v * (speed / decel);
      j.v = 0.0;
    } else {
      j.x += j.v * dt - 0.5 * sign * decel * dt * dt;
      j.v -= sign * decel * dt;
      at_rest = false;
    }
  }
  if (at_rest) {
    quick_stopping_ = false;
    enabled_ = false;
  }
}

void SimBackend::Step(double dt) {
  if (quick_stopping_ && enabled_) {  // (a drive fault cut the power)
    StepQuickStop(dt);
    return;
  }
  for (Joint& j : joints_) {
    // RK4 on (x, v).
    const double x0 = j.x, v0 = j.v;
    const double a1 = Accel(j, x0, v0);
    const double a2 = Accel(j, x0 + 0.5 * dt * v0, v0 + 0.5 * dt * a1);
    const double v2 = v0 + 0.5 * dt * a1;
    const double a3 = Accel(j, x0 + 0.5 * dt * v2, v0 + 0.5 * dt * a2);
    const double v3 = v0 + 0.5 * dt * a2;
    const double a4 = Accel(j, x0 + dt * v3, v0 + dt * a3);
    const double v4 = v0 + dt * a3;
    j.x = x0 + dt / 6.0 * (v0 + 2.0 * v2 + 2.0 * v3 + v4);
    j.v = std::clamp(v0 + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
                     -options_.max_velocity_rad_per_s,
                     options_.max_velocity_rad_per_s);
  }
}

void SimBackend::AdvanceTo(int64_t t_ns) {
  while (sim_time_ns_ < t_ns) {
    // Apply setpoints whose transport delay has passed.
    while (pending_size_ > 0 &&
           pending_[pending_head_].apply_ns <= sim_time_ns_) {
      const JointSetpoint& sp = pending_[pending_head_].setpoint;
      if (enabled_ && !quick_stopping_) {
        joints_[0].target = sp.position.theta1_rad;
        joints_[0].ff = sp.velocity_feedforward.theta1_rad_per_s;
        joints_[1].target = sp.position.theta4_rad;
        joints_[1].ff = sp.velocity_feedforward.theta4_rad_per_s;
      }
      pending_head_ = (pending_head_ + 1) % pending_.size();
      --pending_size_;
    }
    const int64_t step = std::min(options_.step_ns, t_ns - sim_time_ns_);
    Step(static_cast<double>(step) * 1e-9);
    sim_time_ns_ += step;
  }
}

double SimBackend::Measure(double x) {
  if (options_.position_noise_rad > 0.0) {
    x += options_.position_noise_rad * normal_(rng_);
  }
  if (options_.counts_per_revolution > 0) {
    const double q =
        2.0 * M_PI / static_cast<double>(options_.counts_per_revolution);
    x = std::round(x / q) * q;
  }
  return x;
}

absl::StatusCode SimBackend::ReadState(JointState* out) {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  if (!open_) return absl::StatusCode::kFailedPrecondition;
  if (comm_timeout_active_ || dropout_active_) {
    out->fault_word = FaultWord();
    return absl::StatusCode::kUnavailable;
  }
  JointState& s = *out;
  s.position = {Measure(joints_[0].x), Measure(joints_[1].x)};
  double w1 = joints_[0].v, w4 = joints_[1].v;
  if (options_.velocity_noise_rad_per_s > 0.0) {
    w1 += options_.velocity_noise_rad_per_s * normal_(rng_);
    w4 += options_.velocity_noise_rad_per_s * normal_(rng_);
  }
  s.velocity = {w1, w4};
  s.timestamp_ns = sim_time_ns_;
  s.fault_word = FaultWord();
  s.enabled = enabled_ && !quick_stopping_;
  return absl::StatusCode::kOk;
}

std::string SimBackend::CheckSetpoint(const JointSetpoint& sp) const {
  const double q[2] = {sp.position.theta1_rad, sp.position.theta4_rad};
  const double v[2] = {sp.velocity_feedforward.theta1_rad_per_s,
                       sp.velocity_feedforward.theta4_rad_per_s};
  const double lo[2] = {position_limits_.theta1_min_rad,
                        position_limits_.theta4_min_rad};
  const double hi[2] = {position_limits_.theta1_max_rad,
                        position_limits_.theta4_max_rad};
  const char* names[2] = {"theta1", "theta4"};
  const double vmax = options_.max_velocity_rad_per_s * 1.01;
  for (int i = 0; i < 2; ++i) {
    if (!std::isfinite(q[i]) || !std::isfinite(v[i])) {
      return absl::StrFormat("%s setpoint not finite: %g rad, %g rad/s",
                             names[i], q[i], v[i]);
    }
    if (std::fabs(v[i]) > vmax) {
      return absl::StrFormat(
          "%s velocity feed-forward %.6g rad/s beyond "
          "%.6g rad/s",
          names[i], v[i], vmax);
    }
    if (check_positions_ && (q[i] < lo[i] - 1e-6 || q[i] > hi[i] + 1e-6)) {
      return absl::StrFormat("%s setpoint %.9g rad outside [%.9g, %.9g] rad",
                             names[i], q[i], lo[i], hi[i]);
    }
  }
  return "";
}

void SimBackend::SetPositionLimits(const JointLimits& limits) {
  std::lock_guard<std::mutex> lock(mu_);
  position_limits_ = limits;
  check_positions_ = true;
}

uint64_t SimBackend::setpoint_violations() const {
  std::lock_guard<std::mutex> lock(mu_);
  return violations_;
}

uint64_t SimBackend::setpoints_checked() const {
  std::lock_guard<std::mutex> lock(mu_);
  return checked_;
}

uint64_t SimBackend::moving_setpoints_checked() const {
  std::lock_guard<std::mutex> lock(mu_);
  return checked_moving_;
}

std::string SimBackend::first_setpoint_violation() const {
  std::lock_guard<std::mutex> lock(mu_);
  return first_violation_;
}

SetpointAudit SimBackend::setpoint_audit() const {
  std::lock_guard<std::mutex> lock(mu_);
  return {checked_, checked_moving_, violations_, first_violation_};
}

absl::StatusCode SimBackend::WriteSetpoint(const JointSetpoint& sp) {
  std::lock_guard<std::mutex> lock(mu_);
  ++checked_;
  if (sp.velocity_feedforward.theta1_rad_per_s != 0.0 ||
      sp.velocity_feedforward.theta4_rad_per_s != 0.0) {
    ++checked_moving_;
  }
  if (std::string why = CheckSetpoint(sp); !why.empty()) {
    if (violations_++ == 0) first_violation_ = std::move(why);
    return absl::StatusCode::kInvalidArgument;
  }
  AdvanceTo(clock_->NowNs());
  if (comm_timeout_active_) return absl::StatusCode::kUnavailable;
  if (!enabled_ || quick_stopping_) {
    return absl::StatusCode::kFailedPrecondition;
  }
  if (pending_size_ == pending_.size()) {  // drop the oldest: latest wins
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_size_;
  }
  const size_t tail = (pending_head_ + pending_size_) % pending_.size();
  pending_[tail] = {sim_time_ns_ + options_.latency_ns, sp};
  ++pending_size_;
  return absl::StatusCode::kOk;
}

absl::Status SimBackend::ResetFaults() {
  std::lock_guard<std::mutex> lock(mu_);
  // Latched bits clear only when their cause is gone.
  latched_ &= (dropout_active_ ? kFaultEncoderDropout : 0u) |
              (comm_timeout_active_ ? kFaultCommTimeout : 0u) |
              (estop_ ? kFaultEmergencyStop : 0u);
  if (const uint32_t f = FaultWord(); f != 0) {
    return util::Error(absl::FailedPreconditionError(absl::StrCat(
                           "fault persists: ", FaultWordToString(f))),
                       (f & kFaultEmergencyStop) != 0
                           ? util::kReasonEmergencyStopActive
                           : util::kReasonFaultPersists,
                       {{util::kMetaFaultWord, absl::StrCat(f)}});
  }
  return absl::OkStatus();
}

bool SimBackend::referenced() const {
  std::lock_guard<std::mutex> lock(mu_);
  return referenced_;
}

bool SimBackend::emergency_stop_active() const {
  std::lock_guard<std::mutex> lock(mu_);
  return estop_;
}

absl::Status SimBackend::SetDigitalOutput(int index, bool value) {
  std::lock_guard<std::mutex> lock(mu_);
  if (index < 0 || index >= static_cast<int>(outputs_.size())) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat("digital output ", index,
                                                " does not exist (the sim has ",
                                                outputs_.size(), ")")),
        util::kReasonInvalidValue, "index");
  }
  AdvanceTo(clock_->NowNs());
  outputs_[static_cast<size_t>(index)] = value;
  if (output_log_.size() < output_log_.capacity()) {
    output_log_.push_back({index, value, sim_time_ns_});
  }
  return absl::OkStatus();
}

void SimBackend::SetFault(InjectedFault fault, bool active) {
  SimFault f = SimFault::kDriveTheta1;
  switch (fault) {
    case InjectedFault::kEmergencyStop:
      SetEmergencyStop(active);
      return;
    case InjectedFault::kDriveTheta1:
      f = SimFault::kDriveTheta1;
      break;
    case InjectedFault::kDriveTheta4:
      f = SimFault::kDriveTheta4;
      break;
    case InjectedFault::kEncoderDropout:
      f = SimFault::kEncoderDropout;
      break;
    case InjectedFault::kCommTimeout:
      f = SimFault::kCommTimeout;
      break;
  }
  if (active) {
    InjectFault(f);
  } else {
    ClearFault(f);
  }
}

void SimBackend::InjectFault(SimFault fault) {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  switch (fault) {
    case SimFault::kDriveTheta1:
      latched_ |= kFaultDriveTheta1;
      enabled_ = false;  // a faulted drive disables itself
      break;
    case SimFault::kDriveTheta4:
      latched_ |= kFaultDriveTheta4;
      enabled_ = false;
      break;
    case SimFault::kEncoderDropout:
      dropout_active_ = true;
      latched_ |= kFaultEncoderDropout;
      break;
    case SimFault::kCommTimeout:
      comm_timeout_active_ = true;
      latched_ |= kFaultCommTimeout;
      enabled_ = false;  // the drives' watchdog stops them
      break;
  }
}

void SimBackend::ClearFault(SimFault fault) {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  if (fault == SimFault::kEncoderDropout) dropout_active_ = false;
  if (fault == SimFault::kCommTimeout) comm_timeout_active_ = false;
}

void SimBackend::SetEmergencyStop(bool active) {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  estop_ = active;
  if (active) {
    BeginQuickStop();  // safe stop 1: brake on the ramp, then power off
    latched_ |= kFaultEmergencyStop;
  }
}

void SimBackend::SetReferenced(bool referenced) {
  std::lock_guard<std::mutex> lock(mu_);
  referenced_ = referenced;
}

JointAngles SimBackend::TruePosition() {
  std::lock_guard<std::mutex> lock(mu_);
  AdvanceTo(clock_->NowNs());
  return {joints_[0].x, joints_[1].x};
}

std::vector<DigitalOutputEvent> SimBackend::DigitalOutputLog() const {
  std::lock_guard<std::mutex> lock(mu_);
  return output_log_;
}

}  // namespace d2delta::core
