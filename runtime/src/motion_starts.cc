// MotionRuntime's hand-overs: starting motions and jogs, Enable and
// ResetFaults. Each runs as a task on the hand-over thread (hand_overs.h),
// which polls it until it has answered; none of them sleeps or waits, and
// no RPC thread waits for them (docs/dev/design.md, "Hand-overs"). Being on
// one thread, they need no lock to decide who starts next.

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/core/tool_path.h"
#include "d2delta/runtime/motion_runtime.h"
#include "d2delta/util/error_info.h"
#include "hand_overs.h"

namespace d2delta::runtime {
namespace {

using core::ControllerState;

// Longest a call waits for the loop to take a motion or change state.
constexpr int64_t kHandOverWaitNs = 500'000'000;
// Longest a preempting call waits for the running motion to stop.
constexpr int64_t kPreemptWaitNs = 10'000'000'000;

// Output events of a move as path parameters of its plan. Errors name
// `move.events[i]` and the rule.
absl::StatusOr<std::vector<core::OutputEvent>> ResolveEvents(
    const MoveSpec& spec, const core::Trajectory& t,
    const core::Backend& backend) {
  const int outputs = backend.capabilities().digital_outputs;
  std::vector<core::OutputEvent> out;
  if (spec.events.empty()) return out;
  const core::ToolPath* path = t.tool_path();
  // The last cycle's path parameter: an event at the very end fires there.
  const double end = t.section_end(t.section_count() - 1);
  for (size_t i = 0; i < spec.events.size(); ++i) {
    const MoveSpec::Event& e = spec.events[i];
    const std::string field = absl::StrCat("move.events[", i, "]");
    if (path == nullptr) {
      return util::InvalidField(field,
                                "output events need a tool path (linear, "
                                "arc or path move)");
    }
    if (e.output < 0 || e.output >= outputs) {
      return util::InvalidField(
          field + ".output",
          absl::StrCat(field, ".output = ", e.output, ": the ", backend.name(),
                       " backend has ", outputs, " digital outputs",
                       outputs > 0 ? " (0.." : "",
                       outputs > 0 ? absl::StrCat(outputs - 1, ")") : ""));
    }
    core::OutputEvent ev;
    ev.output = e.output;
    ev.value = e.value;
    if (e.waypoint.has_value()) {
      const std::vector<double>& v = path->vertex_arc_lengths_mm();
      if (spec.kind != MoveSpec::Kind::kPath || *e.waypoint < 0 ||
          static_cast<size_t>(*e.waypoint) + 1 >= v.size()) {
        return util::InvalidField(
            field + ".waypoint",
            absl::StrCat(
                field, ".waypoint = ", *e.waypoint,
                spec.kind == MoveSpec::Kind::kPath
                    ? absl::StrCat(" is not in [0, ", v.size() - 2, "]")
                    : std::string(": only a path move has "
                                  "waypoints")));
      }
      ev.s = v[static_cast<size_t>(*e.waypoint) + 1];  // [0] is the start
    } else {
      const double s = e.arc_length_mm.value_or(0.0);
      if (!std::isfinite(s) || s < 0.0 || s > path->length_mm() + 1e-9) {
        return util::WithErrorInfo(
            absl::OutOfRangeError(absl::StrCat(field, ".arc_length_mm = ", s,
                                               " is outside the path [0, ",
                                               path->length_mm(), "] mm")),
            util::kReasonInvalidValue, field + ".arc_length_mm");
      }
      ev.s = s;
    }
    ev.s = std::min(ev.s, end);
    out.push_back(ev);
  }
  return out;
}

// FAULT and DISABLED take no motion and no jog (NotPowered says why).
bool Unpowered(const core::ControllerSnapshot& snap) {
  return snap.state == ControllerState::kFault ||
         snap.state == ControllerState::kDisabled;
}

// Why the controller cannot take a motion or a jog in FAULT or DISABLED.
absl::Status NotPowered(const core::ControllerSnapshot& snap) {
  if (snap.state == ControllerState::kFault) {
    return util::Error(
        absl::FailedPreconditionError(
            absl::StrCat("controller is in FAULT (", core::ToString(snap.fault),
                         "); reset faults and enable first")),
        util::kReasonControllerFault,
        {{util::kMetaFault, core::ToString(snap.fault)},
         {util::kMetaFaultWord, absl::StrCat(snap.fault_word)}});
  }
  return util::Error(
      absl::FailedPreconditionError("drives are disabled: enable first"),
      util::kReasonNotEnabled,
      {{util::kMetaState, core::ToString(snap.state)}});
}

// A motion the loop refused to start: why, as the controller saw it.
absl::Status FromEndReason(const core::Motion& m,
                           const core::ControllerSnapshot& snap) {
  const std::string what =
      absl::StrCat("motion ", m.id(), " rejected: ", ToString(m.end_reason()));
  const std::pair<absl::string_view, std::string> id = {util::kMetaMotionId,
                                                        absl::StrCat(m.id())};
  switch (m.end_reason()) {
    case core::MotionEndReason::kDeadlineExceeded:
      return util::Error(absl::DeadlineExceededError(what),
                         util::kReasonDeadlinePassed, {id});
    case core::MotionEndReason::kLeaseLapsed:
      return util::Error(absl::AbortedError(what), util::kReasonLeaseExpired,
                         {id});
    case core::MotionEndReason::kLeaseTaken:
      return util::Error(absl::AbortedError(what), util::kReasonLeaseTaken,
                         {id});
    case core::MotionEndReason::kStopRequested:
    case core::MotionEndReason::kPreempted:
      return util::Error(absl::AbortedError(what), util::kReasonInterrupted,
                         {id});
    default:
      break;
  }
  if (Unpowered(snap)) {
    const absl::Status s = NotPowered(snap);
    return util::WithErrorMetadata(
        util::WithMessage(s, absl::StrCat(what, ": ", s.message())), id.first,
        id.second);
  }
  if (!snap.referenced) {
    return util::Error(absl::FailedPreconditionError(absl::StrCat(
                           what, ": the joints are not referenced")),
                       util::kReasonNotReferenced, {id});
  }
  return util::Error(
      absl::FailedPreconditionError(absl::StrCat(
          what, ": the robot is no longer where the motion starts")),
      util::kReasonNotAtPathStart, {id});
}

absl::Status ShuttingDown() {
  return util::WithErrorInfo(
      absl::UnavailableError("the server is shutting down"),
      util::kReasonShuttingDown);
}

absl::Status Cancelled() {
  return util::WithErrorInfo(
      absl::CancelledError("the caller cancelled while the call waited"),
      util::kReasonCallerCancelled);
}

absl::Status DeadlinePassed(absl::string_view what) {
  return util::WithErrorInfo(absl::DeadlineExceededError(what),
                             util::kReasonDeadlinePassed);
}

absl::Status Interrupted(absl::string_view what) {
  return util::WithErrorInfo(absl::AbortedError(what),
                             util::kReasonInterrupted);
}

absl::Status NotReferenced(absl::string_view what) {
  return util::WithErrorInfo(
      absl::FailedPreconditionError(absl::StrCat(
          "the joints are not referenced (homed): ", what, " is refused")),
      util::kReasonNotReferenced);
}

}  // namespace

// A motion start in progress. kBegin: nothing done yet; kAwaitStop: the
// running motion was asked to stop (preempt), waiting for rest; kAwaitTake:
// handed to the loop, waiting for it to take it.
struct MotionRuntime::MotionStart {
  enum class Phase { kBegin, kAwaitStop, kAwaitTake };
  StartRequest request;
  std::shared_ptr<HandOver> handover;
  Answer<MotionEntry> answer;
  Phase phase = Phase::kBegin;
  bool superseded = false;  // a later preempting start took its place
  uint64_t stop_epoch = 0;  // the stop this start asked for (preempt)
  uint64_t lease_generation = 0;
  int64_t wait_until_ns = 0;
  MotionEntry entry;
};

// A jog start handed to the loop, waiting for it to take it.
struct MotionRuntime::JogStart {
  std::shared_ptr<HandOver> handover;
  Answer<std::shared_ptr<core::JogSession>> answer;
  std::shared_ptr<core::JogSession> jog;
  std::string holder;
  int64_t wait_until_ns = 0;
};

size_t MotionRuntime::pending_hand_overs() const {
  return hand_overs_->pending();
}

absl::Status MotionRuntime::Busy(const core::ControllerSnapshot& snap,
                                 const MotionStart* self,
                                 absl::string_view advice) const {
  auto motion = [&](uint64_t id, absl::string_view what) {
    return util::Error(absl::FailedPreconditionError(
                           absl::StrCat("motion ", id, " is ", what, advice)),
                       util::kReasonMotionRunning,
                       {{util::kMetaMotionId, absl::StrCat(id)}});
  };
  auto jog = [&](uint64_t id) {
    return util::Error(absl::FailedPreconditionError(
                           absl::StrCat("jog ", id, " is running", advice)),
                       util::kReasonJogRunning,
                       {{util::kMetaJogId, absl::StrCat(id)}});
  };
  if (snap.state == ControllerState::kMoving ||
      snap.state == ControllerState::kStopping) {
    return snap.active_jog_id != 0 ? jog(snap.active_jog_id)
                                   : motion(snap.active_motion_id, "running");
  }
  // Handed over and not ended: the snapshot may not show it yet.
  if (last_motion_ != nullptr && !core::IsFinal(last_motion_->outcome())) {
    return motion(last_motion_->id(), core::ToString(last_motion_->outcome()));
  }
  if (last_jog_ != nullptr && !last_jog_->finished()) {
    return jog(last_jog_->id());
  }
  if (preempting_ != nullptr && preempting_ != self) {
    return util::WithErrorInfo(
        absl::FailedPreconditionError(absl::StrCat(
            "a preempting start is waiting for the robot to stop", advice)),
        util::kReasonMotionRunning);
  }
  return absl::OkStatus();
}

void MotionRuntime::StartMotion(StartRequest request,
                                std::shared_ptr<HandOver> handover,
                                Answer<MotionEntry> answer) {
  auto op = std::make_shared<MotionStart>();
  op->request = std::move(request);
  op->handover = std::move(handover);
  op->answer = std::move(answer);
  hand_overs_->Add(
      [this, op](int64_t now_ns) { return PollMotionStart(*op, now_ns); });
}

bool MotionRuntime::PollMotionStart(MotionStart& op, int64_t now_ns) {
  // Answers and forgets `op`; the task then ends.
  auto reply = [&](absl::StatusOr<MotionEntry> r) {
    if (preempting_ == &op) preempting_ = nullptr;
    op.answer(std::move(r));
    return true;
  };
  if (op.phase == MotionStart::Phase::kAwaitTake) {
    // The loop has it: no cancel or shutdown takes it back.
    const core::MotionOutcome o = op.entry.motion->outcome();
    if (o == core::MotionOutcome::kQueued && now_ns < op.wait_until_ns) {
      return false;
    }
    if (o == core::MotionOutcome::kRejected) {
      return reply(FromEndReason(*op.entry.motion, controller_->Snapshot()));
    }
    log_->Info(
        "motion",
        absl::StrCat("id=", op.entry.motion->id(),
                     " kind=", ToString(op.request.spec.kind), " duration_s=",
                     absl::StrFormat(
                         "%.6g", op.entry.motion->trajectory().duration_s())));
    return reply(op.entry);
  }
  if (shutting_down_.load()) return reply(ShuttingDown());
  if (op.handover != nullptr && op.handover->cancelled()) {
    return reply(Cancelled());
  }
  if (op.phase == MotionStart::Phase::kBegin) {
    return BeginMotionStart(op, now_ns);
  }
  // kAwaitStop.
  if (op.superseded) {
    return reply(Interrupted(
        "a later preempting start took this one's place while it waited for "
        "the robot to stop"));
  }
  if (controller_->stop_epoch() != op.stop_epoch) {
    return reply(Interrupted(
        "a stop was requested while this start waited for the preempted "
        "motion to stop"));
  }
  if (now_ns > op.wait_until_ns) {
    return reply(DeadlinePassed(
        "the preempted motion did not stop before the call's deadline"));
  }
  const core::ControllerSnapshot snap = controller_->Snapshot();
  if (!Busy(snap, &op, "").ok()) return false;
  preempting_ = nullptr;
  if (snap.state != ControllerState::kIdle) {
    const absl::Status s = NotPowered(snap);
    return reply(util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "after preempting, the controller is ", core::ToString(snap.state),
            Unpowered(snap) ? absl::StrCat(": ", s.message()) : "")),
        Unpowered(snap) ? util::ErrorReason(s)
                        : util::kReasonControllerStopping,
        {{util::kMetaState, core::ToString(snap.state)}}));
  }
  return PlanAndSubmit(op, now_ns);
}

bool MotionRuntime::BeginMotionStart(MotionStart& op, int64_t now_ns) {
  auto reply = [&](absl::StatusOr<MotionEntry> r) {
    op.answer(std::move(r));
    return true;
  };
  const StartRequest& rq = op.request;
  // The motion runs under this lease generation and no other.
  const absl::StatusOr<core::LeaseInfo> lease = HeldLease(rq.lease_id);
  if (!lease.ok()) return reply(lease.status());
  op.lease_generation = lease->generation;
  // A stop after this point cancels the motion (the loop compares epochs).
  op.stop_epoch = controller_->stop_epoch();
  const core::ControllerSnapshot snap = controller_->Snapshot();
  if (Unpowered(snap)) {
    return reply(NotPowered(snap));
  }
  const absl::Status busy =
      Busy(snap, nullptr, ": wait for it, stop it, or set preempt");
  if (busy.ok()) return PlanAndSubmit(op, now_ns);
  if (!rq.preempt) return reply(busy);
  if (now_ns > rq.start_deadline_ns) {
    return reply(DeadlinePassed("the call's deadline passed"));
  }
  // A request that cannot be planned must not stop the running motion:
  // plan it from here first (the real plan starts where the robot stops).
  core::PlanOptions options;
  options.margins = rq.margins;
  options.period_s = controller_->period_s();
  if (absl::StatusOr<std::shared_ptr<const core::Trajectory>> trial = Plan(
          rq.spec, snap.commanded, rq.limits, rq.geometry, options, nullptr);
      !trial.ok() &&
      (trial.status().code() == absl::StatusCode::kInvalidArgument ||
       trial.status().code() == absl::StatusCode::kOutOfRange)) {
    return reply(trial.status());
  }
  // The last preempting start wins; the one it replaces answers on its
  // next poll.
  if (preempting_ != nullptr) preempting_->superseded = true;
  preempting_ = &op;
  op.stop_epoch = controller_->RequestStop(core::StopCategory::kCategory2,
                                           core::MotionEndReason::kPreempted);
  op.wait_until_ns = std::min(rq.start_deadline_ns, now_ns + kPreemptWaitNs);
  op.phase = MotionStart::Phase::kAwaitStop;
  return false;
}

bool MotionRuntime::PlanAndSubmit(MotionStart& op, int64_t now_ns) {
  auto reply = [&](absl::StatusOr<MotionEntry> r) {
    op.answer(std::move(r));
    return true;
  };
  const StartRequest& rq = op.request;
  const core::ControllerSnapshot snap = controller_->Snapshot();
  if (!snap.referenced) {
    return reply(NotReferenced("motion"));
  }
  core::PlanOptions options;
  options.margins = rq.margins;
  options.period_s = controller_->period_s();
  absl::StatusOr<std::shared_ptr<const core::Trajectory>> t =
      Plan(rq.spec, snap.commanded, rq.limits, rq.geometry, options, nullptr);
  if (!t.ok()) return reply(t.status());
  absl::StatusOr<std::vector<core::OutputEvent>> events =
      ResolveEvents(rq.spec, **t, *backend_);
  if (!events.ok()) return reply(events.status());
  const double cycles =
      std::ceil((*t)->duration_s() / controller_->period_s()) + 16.0;
  const double max = settings_.record_max_samples;
  const int every = static_cast<int>(std::ceil(cycles / max));
  const size_t capacity =
      static_cast<size_t>(std::min(max, std::ceil(cycles / every) + 1));
  op.entry.kind = rq.spec.kind;
  {
    std::lock_guard<std::mutex> rl(registry_mu_);
    op.entry.motion = std::make_shared<core::Motion>(
        ++next_id_, *t, rq.start_deadline_ns, capacity, every, op.stop_epoch,
        op.lease_generation);
    op.entry.motion->SetOutputEvents(*std::move(events));
    registry_.push_back(op.entry);
    // Forget the oldest finished motions beyond records_kept.
    while (static_cast<int>(registry_.size()) > settings_.records_kept &&
           core::IsFinal(registry_.front().motion->outcome())) {
      registry_.pop_front();
    }
  }
  if (absl::Status s = controller_->Submit(op.entry.motion); !s.ok()) {
    // Never handed over: final now, so the registry can forget it.
    op.entry.motion->Finish(core::MotionOutcome::kRejected,
                            core::MotionEndReason::kNotReady, clock_.NowNs(),
                            0);
    return reply(s);
  }
  last_motion_ = op.entry.motion;
  op.wait_until_ns = now_ns + kHandOverWaitNs;
  op.phase = MotionStart::Phase::kAwaitTake;
  return PollMotionStart(op, clock_.NowNs());
}

void MotionRuntime::StartJog(JogRequest request,
                             std::shared_ptr<HandOver> handover,
                             Answer<std::shared_ptr<core::JogSession>> answer) {
  auto op = std::make_shared<JogStart>();
  op->handover = std::move(handover);
  op->answer = std::move(answer);
  hand_overs_->Add([this, op, rq = std::move(request)](int64_t now_ns) {
    if (op->jog != nullptr) return PollJogStart(*op, now_ns);
    auto reply = [&](absl::StatusOr<std::shared_ptr<core::JogSession>> r) {
      op->answer(std::move(r));
      return true;
    };
    if (shutting_down_.load()) return reply(ShuttingDown());
    if (op->handover != nullptr && op->handover->cancelled()) {
      return reply(Cancelled());
    }
    const absl::StatusOr<core::LeaseInfo> lease = HeldLease(rq.lease_id);
    if (!lease.ok()) return reply(lease.status());
    const uint64_t stop_epoch = controller_->stop_epoch();
    const core::ControllerSnapshot snap = controller_->Snapshot();
    if (Unpowered(snap)) {
      return reply(NotPowered(snap));
    }
    if (absl::Status busy = Busy(snap, nullptr, ": wait for it or stop it");
        !busy.ok()) {
      return reply(busy);
    }
    if (!snap.referenced) return reply(NotReferenced("jogging"));
    core::JogOptions options;
    options.mode = rq.mode;
    options.limits = JogLimits(rq.mode);
    options.timeout_ns = settings_.jog_timeout_ns;
    options.geometry = rq.geometry;
    options.margins = rq.margins;
    if (absl::Status s = options.Validate(); !s.ok()) return reply(s);
    auto jog = std::make_shared<core::JogSession>(
        ++next_jog_id_, options, controller_->period_s(), stop_epoch,
        lease->generation);
    jog->Command(rq.fraction1, rq.fraction2, clock_.NowNs());
    if (absl::Status s = controller_->SubmitJog(jog); !s.ok()) return reply(s);
    last_jog_ = jog;
    op->jog = std::move(jog);
    op->holder = lease->holder;
    op->wait_until_ns = now_ns + kHandOverWaitNs;
    return PollJogStart(*op, clock_.NowNs());
  });
}

bool MotionRuntime::PollJogStart(JogStart& op, int64_t now_ns) {
  core::JogSession& jog = *op.jog;
  if (!jog.started() && !jog.finished() && now_ns < op.wait_until_ns) {
    return false;
  }
  if (!jog.started()) {
    jog.End();
    const core::ControllerSnapshot snap = controller_->Snapshot();
    const absl::Status powered = NotPowered(snap);
    op.answer(util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "jog refused: ",
            jog.finished() ? core::ToString(jog.end_reason())
                           : "the control loop did not take it within 0.5 s",
            jog.motion().hold().held
                ? absl::StrCat(" (start is outside: ",
                               jog.motion().hold().constraint, ")")
                : "")),
        Unpowered(snap)    ? util::ErrorReason(powered)
        : !snap.referenced ? util::kReasonNotReferenced
        : jog.finished()   ? util::kReasonInterrupted
                           : util::kReasonStateChangeTimeout,
        {{util::kMetaJogId, absl::StrCat(jog.id())},
         {util::kMetaState, core::ToString(snap.state)}}));
    return true;
  }
  if (op.handover != nullptr && op.handover->cancelled()) {
    jog.End();  // brakes to rest
    op.answer(Cancelled());
    return true;
  }
  log_->Info("jog", absl::StrCat("id=", jog.id(), " mode=",
                                 jog.options().mode == core::JogMode::kJoint
                                     ? "joint"
                                     : "cartesian",
                                 " holder=\"", op.holder, "\""));
  op.answer(op.jog);
  return true;
}

void MotionRuntime::Enable(std::shared_ptr<HandOver> handover,
                           StatusAnswer answer) {
  RequestState(
      [this] { return controller_->Enable(); },
      {ControllerState::kIdle, ControllerState::kMoving},
      util::Error(absl::UnavailableError(
                      "the controller did not become IDLE within 0.5 s"),
                  util::kReasonStateChangeTimeout,
                  {{util::kMetaState, "not IDLE"}}),
      std::move(handover), std::move(answer));
}

void MotionRuntime::ResetFaults(std::shared_ptr<HandOver> handover,
                                StatusAnswer answer) {
  RequestState(
      [this] { return controller_->ResetFaults(); },
      {ControllerState::kDisabled},
      util::WithErrorInfo(absl::FailedPreconditionError("faults did not clear"),
                          util::kReasonFaultPersists),
      std::move(handover), std::move(answer));
}

void MotionRuntime::RequestState(std::function<absl::Status()> request,
                                 std::vector<core::ControllerState> states,
                                 absl::Status on_timeout,
                                 std::shared_ptr<HandOver> handover,
                                 StatusAnswer answer) {
  hand_overs_->Add([this, request = std::move(request),
                    states = std::move(states),
                    on_timeout = std::move(on_timeout),
                    handover = std::move(handover), answer = std::move(answer),
                    until_ns = int64_t{-1}](int64_t now_ns) mutable {
    if (until_ns < 0) {  // the first poll: make the request
      if (shutting_down_.load()) {
        answer(ShuttingDown());
        return true;
      }
      if (absl::Status s = request(); !s.ok()) {
        answer(s);
        return true;
      }
      until_ns = now_ns + kHandOverWaitNs;
    }
    const core::ControllerSnapshot snap = controller_->Snapshot();
    if (std::find(states.begin(), states.end(), snap.state) != states.end()) {
      answer(absl::OkStatus());
    } else if (shutting_down_.load()) {
      answer(ShuttingDown());
    } else if (handover != nullptr && handover->cancelled()) {
      answer(Cancelled());
    } else if (now_ns >= until_ns) {
      answer(util::WithErrorMetadata(
          util::WithMessage(on_timeout,
                            absl::StrCat(on_timeout.message(), " (state ",
                                         core::ToString(snap.state), ", fault ",
                                         core::ToString(snap.fault), ")")),
          util::kMetaState, core::ToString(snap.state)));
    } else {
      return false;
    }
    return true;
  });
}

}  // namespace d2delta::runtime
