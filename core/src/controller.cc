#include "d2delta/core/controller.h"

#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <utility>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

// A motion must start where the controller holds (the service plans from
// the published commanded position, so they agree exactly unless a motion
// ran in between).
constexpr double kStartMatchRad = 1e-9;
// How long an Enable may take until the drives report enabled.
constexpr int64_t kEnableTimeoutNs = 500'000'000;
// How far (in control periods) one late cycle may advance a trajectory:
// stalls up to 4 ms follow the wall clock exactly (the servo, which kept
// moving with the last velocity feed-forward, is where the plan is), longer
// ones slow the motion rather than jump the setpoint.
constexpr int64_t kMaxTrajectoryStepPeriods = 5;
// A cycle that starts this much after the previous one is late: the drives
// ran on at the last velocity feed-forward meanwhile (a stalled computer,
// not a drive that cannot follow).
constexpr int64_t kLateGapNs = 1'500'000;
// How long the run-on of a late cycle is allowed for in the following-error
// check: the drives take a few servo time constants to settle back onto the
// setpoints and, after a long stall (they came to rest ahead of the stale
// setpoint), the time to accelerate to speed again, lagging meanwhile (the
// default simulator: about 40 ms at 4 rad/s). docs/motion.md.
constexpr int64_t kRunOnSettleNs = 100'000'000;

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double MaxAbsDiff(JointAngles a, JointAngles b) {
  return std::max(std::fabs(a.theta1_rad - b.theta1_rad),
                  std::fabs(a.theta4_rad - b.theta4_rad));
}

// max over the joints of |a - b| less that joint's allowance (>= 0).
double MaxExcess(JointAngles a, JointAngles b, JointAngles allowance) {
  return std::max(std::max(0.0, std::fabs(a.theta1_rad - b.theta1_rad) -
                                    allowance.theta1_rad),
                  std::max(0.0, std::fabs(a.theta4_rad - b.theta4_rad) -
                                    allowance.theta4_rad));
}

// What a stop request tells a jog it ends.
JogEndReason JogReasonOf(MotionEndReason reason) {
  switch (reason) {
    case MotionEndReason::kLeaseLapsed:
      return JogEndReason::kLeaseLapsed;
    case MotionEndReason::kLeaseTaken:
      return JogEndReason::kLeaseTaken;
    default:
      return JogEndReason::kStopRequested;
  }
}

}  // namespace

const char* ToString(ControllerState s) {
  switch (s) {
    case ControllerState::kDisabled:
      return "DISABLED";
    case ControllerState::kIdle:
      return "IDLE";
    case ControllerState::kMoving:
      return "MOVING";
    case ControllerState::kStopping:
      return "STOPPING";
    case ControllerState::kFault:
      return "FAULT";
  }
  return "UNKNOWN";
}

const char* ToString(ControllerFault f) {
  switch (f) {
    case ControllerFault::kNone:
      return "none";
    case ControllerFault::kBackendFault:
      return "backend fault";
    case ControllerFault::kFeedbackLost:
      return "feedback lost";
    case ControllerFault::kWriteFailed:
      return "setpoint write failed";
    case ControllerFault::kDrivesDropped:
      return "drives disabled themselves";
    case ControllerFault::kFollowingError:
      return "following error";
    case ControllerFault::kEmergencyStop:
      return "emergency stop";
    case ControllerFault::kTrajectoryFailed:
      return "trajectory evaluation failed";
  }
  return "unknown";
}

absl::Status ControllerOptions::Validate() const {
  if (!std::isfinite(cycle_hz) || cycle_hz < 10.0 || cycle_hz > 10000.0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat("cycle_hz = ", Num(cycle_hz),
                                                " must be in [10, 10000]")),
        util::kReasonInvalidValue, "cycle_hz");
  }
  if (!std::isfinite(following_error_rad) || !(following_error_rad > 0.0)) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            absl::StrCat("following_error_rad = ", Num(following_error_rad),
                         " must be finite and > 0")),
        util::kReasonInvalidValue, "following_error_rad");
  }
  if (absl::Status s = speed_override.Validate(); !s.ok()) {
    // Named as the server's config keys are (motion.speed_override_...).
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            absl::StrCat("speed_override_", s.message())),
        util::kReasonInvalidValue,
        absl::StrCat("speed_override_", util::ErrorField(s)));
  }
  if (realtime_priority < 0 || realtime_priority > 99) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "realtime_priority = ", realtime_priority, " must be in [0, 99]")),
        util::kReasonInvalidValue, "realtime_priority");
  }
  return absl::OkStatus();
}

Controller::Controller(const ControllerOptions& options, Backend* backend,
                       const Clock* clock)
    : options_(options),
      backend_(backend),
      clock_(clock),
      period_ns_(std::llround(1e9 / options.cycle_hz)),
      override_(options.speed_override, 1.0 / options.cycle_hz) {
  snapshot_.referenced = backend_->referenced();
}

Controller::~Controller() { Shutdown(); }

// ---------------------------------------------------------------------------
// Service side.

absl::Status Controller::Enable() {
  const auto state = static_cast<ControllerState>(
      published_state_.load(std::memory_order_acquire));
  if (state == ControllerState::kFault) {
    const ControllerSnapshot snap = Snapshot();
    return util::Error(absl::FailedPreconditionError(absl::StrCat(
                           "controller is in FAULT (", ToString(snap.fault),
                           "); reset faults first")),
                       util::kReasonControllerFault,
                       {{util::kMetaFault, ToString(snap.fault)},
                        {util::kMetaFaultWord, absl::StrCat(snap.fault_word)}});
  }
  if (state == ControllerState::kStopping) {
    return util::Error(
        absl::FailedPreconditionError(
            "controller is stopping; enable when it is DISABLED"),
        util::kReasonControllerStopping, {{util::kMetaState, ToString(state)}});
  }
  if (state != ControllerState::kDisabled) return absl::OkStatus();
  if (absl::Status s = backend_->Enable(); !s.ok()) return s;
  enable_request_ns_.store(std::max<int64_t>(1, clock_->NowNs()),
                           std::memory_order_release);
  return absl::OkStatus();
}

absl::Status Controller::ResetFaults() {
  const auto state = static_cast<ControllerState>(
      published_state_.load(std::memory_order_acquire));
  if (state != ControllerState::kFault) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "controller is not in FAULT (state ", ToString(state), ")")),
        util::kReasonNoFault, {{util::kMetaState, ToString(state)}});
  }
  if (absl::Status s = backend_->ResetFaults(); !s.ok()) return s;
  reset_request_.store(true, std::memory_order_release);
  return absl::OkStatus();
}

absl::Status Controller::SetSpeedOverride(double fraction) {
  if (!std::isfinite(fraction) || fraction < 0.0 || fraction > 1.0) {
    return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                   "speed override = ", Num(fraction * 100.0),
                                   " % must be in [0, 100] %")),
                               util::kReasonInvalidValue, "speed_override");
  }
  speed_override_.store(fraction, std::memory_order_release);
  return absl::OkStatus();
}

uint64_t Controller::RequestStop(StopCategory category,
                                 MotionEndReason reason) {
  const uint64_t epoch =
      stop_epoch_.fetch_add(1, std::memory_order_acq_rel) + 1;
  const int code = static_cast<int>(category) | static_cast<int>(reason) << 8;
  // A stronger (lower-numbered) stop is never overwritten by a weaker one.
  int current = stop_request_.load(std::memory_order_acquire);
  while (current < 0 || (code & 0xff) < (current & 0xff)) {
    if (stop_request_.compare_exchange_weak(current, code,
                                            std::memory_order_acq_rel)) {
      break;
    }
  }
  return epoch;
}

absl::Status Controller::Submit(std::shared_ptr<Motion> motion) {
  std::lock_guard<std::mutex> lock(submit_mu_);
  if (kept_[0] != nullptr && !IsFinal(kept_[0]->outcome())) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "motion ", kept_[0]->id(), " is ", ToString(kept_[0]->outcome()),
            "; stop it or ask to preempt")),
        util::kReasonMotionRunning,
        {{util::kMetaMotionId, absl::StrCat(kept_[0]->id())}});
  }
  kept_[1] = std::move(kept_[0]);
  kept_[0] = motion;
  mailbox_.store(motion.get(), std::memory_order_release);
  return absl::OkStatus();
}

absl::Status Controller::SubmitJog(std::shared_ptr<JogSession> jog) {
  std::lock_guard<std::mutex> lock(submit_mu_);
  if (kept_jog_[0] != nullptr && !kept_jog_[0]->finished()) {
    return util::Error(absl::FailedPreconditionError(absl::StrCat(
                           "jog ", kept_jog_[0]->id(), " is still running")),
                       util::kReasonJogRunning,
                       {{util::kMetaJogId, absl::StrCat(kept_jog_[0]->id())}});
  }
  kept_jog_[1] = std::move(kept_jog_[0]);
  kept_jog_[0] = jog;
  jog_mailbox_.store(jog.get(), std::memory_order_release);
  return absl::OkStatus();
}

ControllerSnapshot Controller::Snapshot() const {
  std::lock_guard<std::mutex> lock(snapshot_mu_);
  return snapshot_;
}

// ---------------------------------------------------------------------------
// The cycle.

void Controller::RunCycle() {
  const int64_t now = clock_->NowNs();
  ++cycle_;
  started_cycle_.store(cycle_, std::memory_order_release);
  // Trajectory time follows the wall clock, but a late cycle advances it by
  // at most kMaxTrajectoryStepPeriods: a long-stalled loop slows the motion
  // instead of jumping the setpoint (which would trip the following error
  // or jerk the drives).
  const int64_t max_step_ns = kMaxTrajectoryStepPeriods * period_ns_;
  const int64_t step_ns =
      last_cycle_ns_ == 0
          ? period_ns_
          : std::clamp<int64_t>(now - last_cycle_ns_, 0, max_step_ns);
  if (last_cycle_ns_ != 0 && now - last_cycle_ns_ > kLateGapNs) {
    NoteLateCycle(now, now - last_cycle_ns_);
  }
  last_cycle_ns_ = now;
  const double override_target =
      speed_override_.load(std::memory_order_acquire);
  if (active_ != nullptr) {
    trajectory_time_ns_ += step_ns;
    // The plan runs at the override's pace (brakes use the wall clock).
    if (!braking_) {
      plan_time_s_ =
          override_.Step(active_->trajectory(), plan_time_s_, override_target,
                         static_cast<double>(step_ns) * 1e-9);
    }
  } else {
    override_.Reset(override_target);  // nothing runs: apply at once
  }
  JointState js;
  const absl::StatusCode read = backend_->ReadState(&js);
  // Non-finite feedback is no feedback.
  const bool have_js = read == absl::StatusCode::kOk &&
                       std::isfinite(js.position.theta1_rad) &&
                       std::isfinite(js.position.theta4_rad) &&
                       std::isfinite(js.velocity.theta1_rad_per_s) &&
                       std::isfinite(js.velocity.theta4_rad_per_s);
  // Without feedback the fault word still says why (backend.h).
  if (read == absl::StatusCode::kUnavailable) fault_word_ = js.fault_word;

  // 1. Faults reported by the backend reach FAULT in this cycle.
  if (state_ != ControllerState::kFault) {
    const bool estop = backend_->emergency_stop_active() ||
                       (have_js && (js.fault_word & kFaultEmergencyStop) != 0);
    if (estop) {
      // Stop category 1 by the drives: a coasting arm would run on for
      // longer than the drives' quick-stop ramp takes to brake it.
      backend_->QuickStop();
      enabled_ = false;
      EnterFault(ControllerFault::kEmergencyStop, js, have_js, now);
    } else if (!have_js &&
               !(state_ == ControllerState::kDisabled &&
                 read == absl::StatusCode::kFailedPrecondition && !enabled_)) {
      EnterFault(ControllerFault::kFeedbackLost, js, have_js, now);
    } else if (have_js && js.fault_word != 0) {
      EnterFault(ControllerFault::kBackendFault, js, have_js, now);
    } else if (have_js && enabled_ && !js.enabled) {
      EnterFault(ControllerFault::kDrivesDropped, js, have_js, now);
    }
  }
  if (have_js) fault_word_ = js.fault_word;
  if (state_ == ControllerState::kDisabled && have_js) {
    // Disabled, the commanded position follows the measured one, so plans
    // made before Enable start where the joints are.
    hold_ = js.position;
    last_setpoint_ = {hold_, {0.0, 0.0}};
  }

  // 2. Requests. A cancel of the running motion is a stop that only it can
  // take (Motion::RequestCancel): it cannot reach a motion that replaced it.
  int stop = stop_request_.exchange(-1, std::memory_order_acq_rel);
  if (active_ != nullptr) {
    if (const int cancel = active_->TakeCancel(); cancel >= 0) {
      // The stronger category of the two; the pending stop's reason, but a
      // preemption's: a cancelled motion reports STOPPED.
      int reason = static_cast<int>(MotionEndReason::kStopRequested);
      int category = cancel;
      if (stop >= 0) {
        category = std::min(cancel, stop & 0xff);
        if ((stop >> 8) != static_cast<int>(MotionEndReason::kPreempted)) {
          reason = stop >> 8;
        }
      }
      stop = category | reason << 8;
    }
  }
  if (reset_request_.exchange(false, std::memory_order_acq_rel) &&
      state_ == ControllerState::kFault && have_js && js.fault_word == 0 &&
      !backend_->emergency_stop_active()) {
    // FAULT -> DISABLED means the drives are off.
    backend_->Disable();
    state_ = ControllerState::kDisabled;
    fault_ = ControllerFault::kNone;
    enabled_ = false;
  }
  if (stop >= 0) {
    const auto category = static_cast<StopCategory>(stop & 0xff);
    const auto reason = static_cast<MotionEndReason>(stop >> 8);
    const bool power_off = category != StopCategory::kCategory2;
    if (category == StopCategory::kCategory0 ||
        (power_off && state_ != ControllerState::kMoving &&
         state_ != ControllerState::kStopping)) {
      // Power off now: category 0 always (the joints coast); category 1
      // with no path to brake on, through the drives' quick stop (also in
      // DISABLED, where a pending Enable may have powered the drives, and
      // in FAULT, which stays FAULT, where they may still be moving).
      if (category == StopCategory::kCategory0) {
        backend_->Disable();
      } else {
        backend_->QuickStop();
      }
      enabled_ = false;
      enable_request_ns_.store(0, std::memory_order_release);
      if (active_ != nullptr) active_->MarkStopping(cycle_);
      FinishActive(reason == MotionEndReason::kPreempted
                       ? MotionOutcome::kPreempted
                       : MotionOutcome::kStopped,
                   reason, now);
      FinishJog(JogReasonOf(reason));
      if (state_ != ControllerState::kFault)
        state_ = ControllerState::kDisabled;
    } else if (jog_ != nullptr) {
      EndJog(JogReasonOf(reason), power_off);
    } else if (state_ == ControllerState::kMoving) {
      BeginBrake(category, reason);
    } else if (state_ == ControllerState::kStopping) {
      brake_.disable_after |= power_off;
      // A real stop overrides a preemption: the motion reports STOPPED.
      if (reason != MotionEndReason::kPreempted) brake_.reason = reason;
    }
  }
  const int64_t enable_ns = enable_request_ns_.load(std::memory_order_acquire);
  if (enable_ns != 0 && state_ == ControllerState::kDisabled && have_js) {
    if (js.enabled) {
      hold_ = js.position;  // bumpless: start from where the joints are
      last_setpoint_ = {hold_, {0.0, 0.0}};
      enabled_ = true;
      state_ = ControllerState::kIdle;
      enable_request_ns_.store(0, std::memory_order_release);
    } else if (now - enable_ns > kEnableTimeoutNs) {
      backend_->Disable();  // never half-enabled behind a DISABLED state
      enable_request_ns_.store(0, std::memory_order_release);
    }
  } else if (enable_ns != 0 && state_ != ControllerState::kDisabled) {
    enable_request_ns_.store(0, std::memory_order_release);
  }
  const int64_t lease = lease_deadline_ns_.load(std::memory_order_acquire);
  const uint64_t lease_generation =
      lease_generation_.load(std::memory_order_acquire);
  const bool lease_lapsed = lease != 0 && now > lease;
  if (state_ == ControllerState::kMoving && active_ != nullptr &&
      (lease_lapsed || active_->lease_generation() != lease_generation)) {
    BeginBrake(StopCategory::kCategory2, MotionEndReason::kLeaseLapsed);
  }
  if (jog_ != nullptr && jog_end_ == JogEndReason::kNone &&
      (lease_lapsed || jog_->lease_generation() != lease_generation)) {
    EndJog(JogEndReason::kLeaseLapsed, false);
  }
  TakeNewMotion(now);
  TakeNewJog(now);

  // 3. Setpoint.
  if (state_ == ControllerState::kIdle || state_ == ControllerState::kMoving ||
      state_ == ControllerState::kStopping) {
    JointSetpoint sp;
    const bool done = ComputeSetpoint(now, &sp);
    if (state_ != ControllerState::kFault) {
      // After a late cycle: less what the drives ran on meanwhile
      // (NoteLateCycle).
      following_error_rad_ =
          !have_js ? 0.0
          : now < run_on_until_ns_
              ? MaxExcess(js.position, last_setpoint_.position, run_on_rad_)
              : MaxAbsDiff(js.position, last_setpoint_.position);
      if (active_ != nullptr) active_->NoteFollowingError(following_error_rad_);
      if (!(following_error_rad_ <= options_.following_error_rad)) {
        EnterFault(ControllerFault::kFollowingError, js, have_js, now);
      } else if (backend_->WriteSetpoint(sp) != absl::StatusCode::kOk) {
        EnterWriteFault(js, have_js, now);
      } else {
        last_setpoint_ = sp;
        if (active_ != nullptr) {
          // Outputs fire in the cycle whose setpoint passes their point.
          active_->FireEventsUpTo(path_state_.s, now - motion_t0_ns_, backend_);
          active_->NoteProgress(path_state_.s, plan_time_s_,
                                !braking_ && override_.scale() == 0.0);
          RecordSample r;
          r.t_ns = now - motion_t0_ns_;
          r.path = path_state_;
          r.commanded = sp.position;
          r.commanded_velocity = sp.velocity_feedforward;
          r.measured = js.position;
          r.measured_velocity = js.velocity;
          r.braking = braking_ ? 1 : 0;
          active_->Record(r, motion_cycle_++);
        }
        if (done && jog_ != nullptr) {
          hold_ = sp.position;
          last_setpoint_.velocity_feedforward = {0.0, 0.0};
          FinishJog(jog_end_);
          state_ = ControllerState::kIdle;
          if (jog_disable_after_) {
            backend_->Disable();
            enabled_ = false;
            state_ = ControllerState::kDisabled;
          }
        } else if (done) {
          hold_ = sp.position;
          last_setpoint_.velocity_feedforward = {0.0, 0.0};
          if (!braking_) {
            FinishActive(MotionOutcome::kSucceeded, MotionEndReason::kCompleted,
                         now);
            state_ = ControllerState::kIdle;
          } else {
            FinishActive(brake_.reason == MotionEndReason::kPreempted
                             ? MotionOutcome::kPreempted
                             : MotionOutcome::kStopped,
                         brake_.reason, now);
            braking_ = false;
            state_ = ControllerState::kIdle;
            if (brake_.disable_after) {
              backend_->Disable();
              enabled_ = false;
              state_ = ControllerState::kDisabled;
            }
          }
        }
      }
    }
  } else if (state_ == ControllerState::kFault && have_js && js.enabled) {
    // Hold where the fault found the joints, if the drives still listen.
    backend_->WriteSetpoint({hold_, {0.0, 0.0}});
  }
  Publish(now, js, have_js);
}

bool Controller::ComputeSetpoint(int64_t now_ns, JointSetpoint* sp) {
  if (jog_ != nullptr) return JogSetpoint(now_ns, sp);
  if (state_ == ControllerState::kIdle || active_ == nullptr) {
    *sp = {hold_, {0.0, 0.0}};
    has_sample_ = false;
    return false;
  }
  const Trajectory& traj = active_->trajectory();
  bool done;
  if (!braking_) {
    path_state_ = ExecutedState(traj);
    done = plan_time_s_ >= traj.duration_s();
  } else {
    const double tb =
        static_cast<double>(trajectory_time_ns_ - brake_.t0_ns) * 1e-9;
    const AxisSample a = brake_.profile.At(tb);
    path_state_ = {brake_.section,
                   std::min(a.position, traj.section_end(brake_.section)),
                   std::max(a.velocity, 0.0), a.acceleration};
    done = tb >= brake_.profile.duration_s();
  }
  if (!traj.Evaluate(path_state_, false, &sample_)) {
    JointState none;
    EnterFault(ControllerFault::kTrajectoryFailed, none, false, now_ns);
    *sp = {hold_, {0.0, 0.0}};
    return false;
  }
  has_sample_ = true;
  *sp = {sample_.joints, sample_.joint_velocity};
  if (done) sp->velocity_feedforward = {0.0, 0.0};
  return done;
}

PathState Controller::ExecutedState(const Trajectory& traj) const {
  return ScaledPathState(traj.StateAt(plan_time_s_), override_.scale(),
                         override_.rate_per_s(),
                         override_.rate_change_per_s2());
}

void Controller::BeginBrake(StopCategory category, MotionEndReason reason) {
  if (active_ == nullptr) return;
  const Trajectory& traj = active_->trajectory();
  const PathState st = ExecutedState(traj);
  brake_.profile = JerkProfile::Brake(st.s, st.s_dot, st.s_ddot,
                                      traj.section_limits(st.section));
  brake_.section = st.section;
  brake_.t0_ns = trajectory_time_ns_;
  brake_.disable_after = category == StopCategory::kCategory1;
  brake_.reason = reason;
  braking_ = true;
  active_->MarkStopping(cycle_);
  state_ = ControllerState::kStopping;
}

void Controller::TakeNewMotion(int64_t now_ns) {
  Motion* m = mailbox_.exchange(nullptr, std::memory_order_acq_rel);
  if (m == nullptr) return;
  MotionEndReason reject = MotionEndReason::kNone;
  const int64_t lease = lease_deadline_ns_.load(std::memory_order_acquire);
  if (state_ != ControllerState::kIdle || !backend_->referenced()) {
    reject = MotionEndReason::kNotReady;
  } else if (now_ns > m->start_deadline_ns()) {
    reject = MotionEndReason::kDeadlineExceeded;
  } else if ((lease != 0 && now_ns > lease) ||
             m->lease_generation() !=
                 lease_generation_.load(std::memory_order_acquire)) {
    reject = MotionEndReason::kLeaseLapsed;
  } else if (m->stop_epoch() != stop_epoch_.load(std::memory_order_acquire) ||
             m->cancel_requested()) {
    // A stop arrived after the motion was planned, or it was cancelled.
    reject = MotionEndReason::kStopRequested;
  } else if (MaxAbsDiff(m->trajectory().start_joints(), hold_) >
             kStartMatchRad) {
    reject = MotionEndReason::kNotReady;
  }
  if (reject != MotionEndReason::kNone) {
    m->Finish(MotionOutcome::kRejected, reject, now_ns, 0);
    return;
  }
  active_ = m;
  motion_t0_ns_ = now_ns;
  trajectory_time_ns_ = 0;
  plan_time_s_ = 0.0;
  motion_cycle_ = 0;
  braking_ = false;
  last_motion_id_ = m->id();
  m->MarkStarted(now_ns);
  state_ = ControllerState::kMoving;
}

void Controller::TakeNewJog(int64_t now_ns) {
  JogSession* j = jog_mailbox_.exchange(nullptr, std::memory_order_acq_rel);
  if (j == nullptr) return;
  const int64_t lease = lease_deadline_ns_.load(std::memory_order_acquire);
  JogEndReason reject = JogEndReason::kNone;
  if (state_ != ControllerState::kIdle || !backend_->referenced() ||
      j->stop_epoch() != stop_epoch_.load(std::memory_order_acquire)) {
    reject = JogEndReason::kNotReady;
  } else if ((lease != 0 && now_ns > lease) ||
             j->lease_generation() !=
                 lease_generation_.load(std::memory_order_acquire)) {
    reject = JogEndReason::kLeaseLapsed;
  } else if (!j->motion().Start(hold_)) {
    reject = JogEndReason::kNotReady;
  }
  if (reject != JogEndReason::kNone) {
    j->Finish(reject);
    return;
  }
  jog_ = j;
  jog_end_ = JogEndReason::kNone;
  jog_disable_after_ = false;
  j->MarkStarted();
  state_ = ControllerState::kMoving;
}

void Controller::EndJog(JogEndReason reason, bool disable_after) {
  if (jog_ == nullptr) return;
  // A stop or a lease lapse is what the jog reports, even when it came
  // while the jog was already braking for its deadman or its client's end.
  const bool stronger = reason == JogEndReason::kStopRequested ||
                        reason == JogEndReason::kLeaseLapsed ||
                        reason == JogEndReason::kLeaseTaken;
  if (jog_end_ == JogEndReason::kNone ||
      (stronger && jog_end_ != JogEndReason::kStopRequested)) {
    jog_end_ = reason;
  }
  jog_disable_after_ |= disable_after;
  state_ = ControllerState::kStopping;
}

void Controller::FinishJog(JogEndReason reason) {
  if (jog_ == nullptr) return;
  JogSession* j = jog_;
  jog_ = nullptr;
  j->Finish(reason);  // last touch of j
}

bool Controller::JogSetpoint(int64_t now_ns, JointSetpoint* sp) {
  has_sample_ = false;
  if (jog_end_ == JogEndReason::kNone) {
    if (jog_->end_requested()) {
      EndJog(JogEndReason::kClientEnded, false);
    } else if (now_ns > jog_->deadline_ns()) {
      // The deadman: this is the first cycle after the timeout.
      EndJog(JogEndReason::kDeadman, false);
    }
  }
  const bool commanded = jog_end_ == JogEndReason::kNone;
  JogMotion& m = jog_->motion();
  m.Step(commanded ? jog_->fraction(0) : 0.0,
         commanded ? jog_->fraction(1) : 0.0, sp);
  jog_->NoteHold(m.hold());
  return !commanded && m.at_rest();
}

void Controller::FinishActive(MotionOutcome outcome, MotionEndReason reason,
                              int64_t now_ns) {
  if (active_ == nullptr) return;
  Motion* m = active_;
  active_ = nullptr;
  braking_ = false;
  m->Finish(outcome, reason, now_ns, fault_word_);  // last touch of m
}

void Controller::EnterFault(ControllerFault fault, const JointState& js,
                            bool have_js, int64_t now_ns) {
  if (have_js) fault_word_ = js.fault_word;
  if (state_ != ControllerState::kFault) {
    fault_counts_[static_cast<size_t>(fault)].fetch_add(
        1, std::memory_order_relaxed);
  }
  FinishActive(MotionOutcome::kAborted, MotionEndReason::kFault, now_ns);
  FinishJog(JogEndReason::kFault);
  hold_ = have_js ? js.position : last_setpoint_.position;
  fault_ = fault;
  state_ = ControllerState::kFault;
  // Hold: stop feeding the motion forward even if feedback is gone (the
  // drives keep the last setpoint they got). Ignored if they refuse.
  (void)backend_->WriteSetpoint({hold_, {0.0, 0.0}});
  last_setpoint_ = {hold_, {0.0, 0.0}};
}

void Controller::EnterWriteFault(const JointState& js, bool have_js,
                                 int64_t now_ns) {
  // A drive that faults between this cycle's read and its write refuses the
  // write. Read once more so the fault is named by its cause (the drive's
  // fault word), not by the refusal it caused: the operator then sees
  // "drive theta4 fault" whichever side of the read the drive faulted on.
  // Classified as step 1 of RunCycle would next cycle.
  JointState again;
  const bool read = backend_->ReadState(&again) == absl::StatusCode::kOk &&
                    std::isfinite(again.position.theta1_rad) &&
                    std::isfinite(again.position.theta4_rad);
  if (backend_->emergency_stop_active() ||
      (read && (again.fault_word & kFaultEmergencyStop) != 0)) {
    backend_->QuickStop();
    enabled_ = false;
    EnterFault(ControllerFault::kEmergencyStop, read ? again : js,
               read || have_js, now_ns);
  } else if (read && again.fault_word != 0) {
    EnterFault(ControllerFault::kBackendFault, again, true, now_ns);
  } else if (read && enabled_ && !again.enabled) {
    EnterFault(ControllerFault::kDrivesDropped, again, true, now_ns);
  } else {
    EnterFault(ControllerFault::kWriteFailed, js, have_js, now_ns);
  }
}

void Controller::Publish(int64_t now_ns, const JointState& js, bool have_js) {
  published_state_.store(static_cast<int>(state_), std::memory_order_release);
  std::unique_lock<std::mutex> lock(snapshot_mu_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // a reader is copying: next cycle
  ControllerSnapshot& s = snapshot_;
  s.time_ns = now_ns;
  s.cycle = cycle_;
  s.state = state_;
  s.fault = fault_;
  s.fault_word = fault_word_;
  s.enabled = have_js ? js.enabled : false;
  s.referenced = backend_->referenced();
  s.feedback_valid = have_js;
  if (have_js) {
    s.measured_time_ns = now_ns;
    s.measured = js.position;
    s.measured_velocity = js.velocity;
  }
  s.commanded = last_setpoint_.position;
  s.commanded_velocity = last_setpoint_.velocity_feedforward;
  s.has_commanded_tool = has_sample_ && active_ != nullptr;
  if (s.has_commanded_tool) {
    s.commanded_tool = sample_.tool;
    s.commanded_tool_velocity = sample_.tool_velocity;
  }
  s.following_error_rad = following_error_rad_;
  s.active_motion_id = active_ != nullptr ? active_->id() : 0;
  s.active_jog_id = jog_ != nullptr ? jog_->id() : 0;
  s.jog_hold = jog_ != nullptr && jog_->motion().hold().held
                   ? jog_->motion().hold().constraint
                   : "";
  s.last_motion_id = last_motion_id_;
  s.speed_override = speed_override_.load(std::memory_order_acquire);
  s.effective_speed_override = override_.scale();
}

// ---------------------------------------------------------------------------
// The real-time thread.

void Controller::Start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { ThreadMain(); });
  if (options_.realtime_priority > 0) {
    sched_param param{};
    param.sched_priority = options_.realtime_priority;
    const int err =
        pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &param);
    realtime_.store(err == 0, std::memory_order_release);
    realtime_report_ =
        err == 0
            ? absl::StrCat("SCHED_FIFO priority ", options_.realtime_priority)
            : absl::StrCat("default scheduler: SCHED_FIFO refused (",
                           std::strerror(err),
                           "; needs CAP_SYS_NICE or an rtprio limit)");
  } else {
    realtime_report_ = "default scheduler (realtime_priority = 0)";
  }
}

void Controller::Shutdown() {
  if (!running_.load()) return;
  RequestStop(StopCategory::kCategory1);
  const int64_t give_up = SteadyNowNs() + 3'000'000'000;
  while (SteadyNowNs() < give_up) {
    const auto s = static_cast<ControllerState>(published_state_.load());
    if (s == ControllerState::kDisabled || s == ControllerState::kFault) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  running_.store(false);
  if (thread_.joinable()) thread_.join();
  // The loop is gone: whatever happened (a brake that did not finish in
  // time, a FAULT), the drives are switched off and no motion stays open.
  backend_->Disable();
  enabled_ = false;
  FinishActive(MotionOutcome::kStopped, MotionEndReason::kStopRequested,
               clock_->NowNs());
  FinishJog(JogEndReason::kStopRequested);
}

std::string Controller::realtime_report() const { return realtime_report_; }

void Controller::NoteLateCycle(int64_t now_ns, int64_t gap_ns) {
  // The drives kept moving at the last velocity feed-forward for the time
  // beyond one period; the following-error checks of the next
  // kRunOnSettleNs allow for that travel (the largest of overlapping
  // stalls).
  const double late_s = static_cast<double>(gap_ns - period_ns_) * 1e-9;
  const JointRates& v = last_setpoint_.velocity_feedforward;
  const bool active = now_ns < run_on_until_ns_;
  run_on_rad_.theta1_rad = std::max(active ? run_on_rad_.theta1_rad : 0.0,
                                    std::fabs(v.theta1_rad_per_s) * late_s);
  run_on_rad_.theta4_rad = std::max(active ? run_on_rad_.theta4_rad : 0.0,
                                    std::fabs(v.theta4_rad_per_s) * late_s);
  run_on_until_ns_ = now_ns + kRunOnSettleNs;
}

void Controller::ThreadMain() {
  if (options_.on_loop_thread_start) options_.on_loop_thread_start();
  const int64_t period_ns = period_ns_;
  int64_t next = SteadyNowNs() + period_ns;
  while (running_.load(std::memory_order_acquire)) {
    timespec ts{static_cast<time_t>(next / 1'000'000'000),
                static_cast<long>(next % 1'000'000'000)};  // NOLINT
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) ==
           EINTR) {
    }
    lateness_.Record(SteadyNowNs() - next, period_ns);
    RunCycle();
    next += period_ns;
    const int64_t now = SteadyNowNs();
    if (now > next + period_ns) {
      // Fell behind by more than a cycle: skip the lost wake-ups rather
      // than running them back to back.
      next += ((now - next) / period_ns) * period_ns;
    }
  }
}

LoopTiming Controller::loop_timing() const { return lateness_.Summary(); }

}  // namespace d2delta::core
