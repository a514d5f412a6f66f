#include "d2delta/server/motion_runtime.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/core/error_info.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/tool_path.h"
#include "d2delta/modbus/modbus_backend.h"
#include "d2delta/server/status_mapping.h"

namespace d2delta::server {
namespace {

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
      return InvalidField(field,
                          "output events need a tool path (linear, "
                          "arc or path move)");
    }
    if (e.output < 0 || e.output >= outputs) {
      return InvalidField(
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
        return InvalidField(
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
        return core::WithErrorInfo(
            absl::OutOfRangeError(absl::StrCat(field, ".arc_length_mm = ", s,
                                               " is outside the path [0, ",
                                               path->length_mm(), "] mm")),
            core::kReasonInvalidValue, field + ".arc_length_mm");
      }
      ev.s = s;
    }
    ev.s = std::min(ev.s, end);
    out.push_back(ev);
  }
  return out;
}

using core::ControllerState;

// An arc's stated radius and start angle must describe the current position
// this closely (mm); the same tolerance as the planner's start check.
constexpr double kArcStartToleranceMm = 1e-3;
// Longest a call waits for the loop to take a motion or change state.
constexpr int64_t kHandOverWaitNs = 500'000'000;
// Longest a preempting call waits for the running motion to stop.
constexpr int64_t kPreemptWaitNs = 10'000'000'000;

std::string Fmt(double v) { return absl::StrFormat("%.6g", v); }

// Why the controller cannot take a motion or a jog in FAULT or DISABLED.
absl::Status NotPowered(const core::ControllerSnapshot& snap) {
  if (snap.state == ControllerState::kFault) {
    return absl::FailedPreconditionError(
        absl::StrCat("controller is in FAULT (", core::ToString(snap.fault),
                     "); reset faults and enable first"));
  }
  return absl::FailedPreconditionError("drives are disabled: enable first");
}

absl::Status FromEndReason(const core::Motion& m) {
  const std::string why = core::ToString(m.end_reason());
  switch (m.end_reason()) {
    case core::MotionEndReason::kDeadlineExceeded:
      return absl::DeadlineExceededError(
          absl::StrCat("motion ", m.id(), " rejected: ", why));
    case core::MotionEndReason::kLeaseLapsed:
      return absl::AbortedError(
          absl::StrCat("motion ", m.id(), " rejected: ", why));
    default:
      return absl::FailedPreconditionError(
          absl::StrCat("motion ", m.id(), " rejected: ", why));
  }
}

}  // namespace

const char* ToString(MoveSpec::Kind kind) {
  switch (kind) {
    case MoveSpec::Kind::kJoints:
      return "joints";
    case MoveSpec::Kind::kLinear:
      return "linear";
    case MoveSpec::Kind::kArc:
      return "arc";
    case MoveSpec::Kind::kPath:
      return "path";
  }
  return "unknown";
}

MotionRuntime::MotionRuntime(const ServerSettings& settings, const Logger* log)
    : settings_(settings.motion),
      log_(log),
      leases_(&clock_, [this](int64_t deadline_ns, uint64_t generation) {
        if (controller_ != nullptr) {
          controller_->SetLeaseGeneration(generation);
          controller_->SetLeaseDeadline(deadline_ns);
        }
      }) {}

absl::StatusOr<std::unique_ptr<MotionRuntime>> MotionRuntime::Create(
    const ServerSettings& settings, const Logger* log) {
  std::unique_ptr<MotionRuntime> r(new MotionRuntime(settings, log));
  core::BackendRegistry registry;
  core::RegisterBuiltinBackends(&registry);
  // The real drives live outside the core (d2delta::modbus): registered
  // here, with their options from the server's configuration.
  const modbus::ModbusBackendOptions modbus_options = settings.modbus;
  (void)registry.Register(
      "modbus",
      [modbus_options](const core::BackendConfig& c)
          -> absl::StatusOr<std::unique_ptr<core::Backend>> {
        if (absl::Status s = modbus_options.Validate(); !s.ok()) return s;
        return modbus::NewModbusBackend(modbus_options, c.clock);
      });
  core::BackendConfig config;
  config.name = settings.backend;
  config.clock = &r->clock_;
  config.sim = settings.sim;
  absl::StatusOr<std::unique_ptr<core::Backend>> backend =
      registry.Create(config);
  if (!backend.ok()) return backend.status();
  r->backend_ = std::move(*backend);
  r->sim_ = dynamic_cast<core::SimBackend*>(r->backend_.get());
  if (absl::Status s = r->backend_->Open(); !s.ok()) return s;
  r->controller_ = std::make_unique<core::Controller>(
      settings.motion.controller, r->backend_.get(), &r->clock_);
  r->controller_->Start();
  log->Info("controller",
            absl::StrCat("backend=", r->backend_->name(), " cycle_hz=",
                         settings.motion.controller.cycle_hz, " scheduler=\"",
                         r->controller_->realtime_report(), "\""));
  return r;
}

MotionRuntime::~MotionRuntime() { Shutdown(); }

void MotionRuntime::BeginShutdown() {
  shutting_down_.store(true);
  if (controller_ != nullptr) {
    controller_->RequestStop(core::StopCategory::kCategory1);
  }
}

void MotionRuntime::Shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  shutting_down_.store(true);
  if (controller_ != nullptr) controller_->Shutdown();
  if (backend_ != nullptr) {
    // What the drives were left in: the evidence of a controlled stop.
    core::JointState js;
    const bool read = backend_->ReadState(&js) == absl::StatusCode::kOk;
    if (log_ != nullptr && controller_ != nullptr) {
      log_->Info("shutdown",
                 absl::StrFormat(
                     "controller=%s drives=%s joint_speed_rad_per_s=%.6f",
                     core::ToString(controller_->Snapshot().state),
                     !read        ? "unknown"
                     : js.enabled ? "enabled"
                                  : "disabled",
                     read ? std::max(std::fabs(js.velocity.theta1_rad_per_s),
                                     std::fabs(js.velocity.theta4_rad_per_s))
                          : 0.0));
    }
    backend_->Close();
  }
}

bool MotionRuntime::WaitForState(
    std::initializer_list<core::ControllerState> states,
    int64_t deadline_ns) const {
  while (true) {
    const ControllerState s = controller_->Snapshot().state;
    if (std::find(states.begin(), states.end(), s) != states.end()) return true;
    if (clock_.NowNs() >= deadline_ns) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

absl::Status MotionRuntime::Enable() {
  if (shutting_down_.load()) {
    return absl::UnavailableError("the server is shutting down");
  }
  if (absl::Status s = controller_->Enable(); !s.ok()) return s;
  if (!WaitForState({ControllerState::kIdle, ControllerState::kMoving},
                    clock_.NowNs() + kHandOverWaitNs)) {
    return absl::UnavailableError(
        absl::StrCat("the controller did not become IDLE within 0.5 s (state ",
                     core::ToString(controller_->Snapshot().state), ")"));
  }
  return absl::OkStatus();
}

absl::Status MotionRuntime::ResetFaults() {
  if (absl::Status s = controller_->ResetFaults(); !s.ok()) return s;
  if (!WaitForState({ControllerState::kDisabled},
                    clock_.NowNs() + kHandOverWaitNs)) {
    return absl::FailedPreconditionError(
        absl::StrCat("faults did not clear (state ",
                     core::ToString(controller_->Snapshot().state), ", fault ",
                     core::ToString(controller_->Snapshot().fault), ")"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const core::Trajectory>> MotionRuntime::Plan(
    const MoveSpec& spec, core::JointAngles from,
    const core::MotionLimits& limits,
    std::shared_ptr<const core::RobotGeometry> geometry,
    const core::PlanOptions& options, core::PlanReport* report) const {
  if (spec.kind == MoveSpec::Kind::kJoints) {
    return core::Trajectory::PlanJointMove(
        std::move(geometry), from, spec.joint_target, limits, options, report);
  }
  absl::StatusOr<core::Configuration> here =
      core::ForwardKinematics(*geometry, from);
  if (!here.ok()) return here.status();
  const core::ToolPoint p = here->tool;
  absl::StatusOr<core::ToolPath> path = absl::InvalidArgumentError("no path");
  switch (spec.kind) {
    case MoveSpec::Kind::kLinear:
      path = core::ToolPath::Line(p, spec.tool_target);
      if (!path.ok()) {
        return core::WithErrorInfo(
            absl::InvalidArgumentError(absl::StrCat(
                "target (", Fmt(spec.tool_target.x_mm), ", ",
                Fmt(spec.tool_target.y_mm),
                ") must be finite and differ from the tool's position (",
                Fmt(p.x_mm), ", ", Fmt(p.y_mm), ")")),
            core::kReasonInvalidValue, "target");
      }
      break;
    case MoveSpec::Kind::kArc: {
      const double dx = p.x_mm - spec.center.x_mm,
                   dy = p.y_mm - spec.center.y_mm;
      const double r = std::hypot(dx, dy);
      const double a = std::atan2(dy, dx);
      if (spec.radius_mm &&
          std::fabs(*spec.radius_mm - r) > kArcStartToleranceMm) {
        return absl::FailedPreconditionError(absl::StrCat(
            "radius_mm = ", Fmt(*spec.radius_mm), " but the tool is ", Fmt(r),
            " mm from the centre: move to the "
            "circle's start first"));
      }
      if (spec.start_angle_rad) {
        const double d = std::remainder(*spec.start_angle_rad - a, 2 * M_PI);
        if (std::fabs(d) * r > kArcStartToleranceMm) {
          return absl::FailedPreconditionError(absl::StrCat(
              "start_angle_rad = ", Fmt(*spec.start_angle_rad),
              " but the tool is at angle ", Fmt(a),
              " rad about the centre: move to the circle's start first"));
        }
      }
      if (!std::isfinite(spec.sweep_rad) || spec.sweep_rad == 0.0) {
        return core::WithErrorInfo(
            absl::InvalidArgumentError(
                absl::StrCat("sweep_rad = ", Fmt(spec.sweep_rad),
                             " (or turns) must be finite and non-zero")),
            core::kReasonInvalidValue, "sweep_rad");
      }
      path = core::ToolPath::Arc({spec.center, r, a, spec.sweep_rad});
      if (!path.ok()) return path.status();
      break;
    }
    case MoveSpec::Kind::kPath: {
      std::vector<core::ToolPoint> points;
      points.reserve(spec.waypoints.size() + 1);
      points.push_back(p);
      points.insert(points.end(), spec.waypoints.begin(), spec.waypoints.end());
      path = core::ToolPath::Waypoints(points, spec.blend_mm);
      if (!path.ok()) return path.status();
      break;
    }
    case MoveSpec::Kind::kJoints:
      break;
  }
  return core::Trajectory::PlanToolPath(std::move(geometry), from, *path,
                                        limits, options, report);
}

absl::StatusOr<MotionEntry> MotionRuntime::StartMotion(
    const MoveSpec& spec, const core::MotionLimits& limits,
    std::shared_ptr<const core::RobotGeometry> geometry,
    const core::SingularityMargins& margins, bool preempt,
    int64_t start_deadline_ns, const std::string& lease_id) {
  std::lock_guard<std::mutex> lock(start_mu_);
  if (shutting_down_.load()) {
    return absl::UnavailableError("the server is shutting down");
  }
  // Checked again here (the caller checked before waiting for start_mu_):
  // the motion runs under this lease generation and no other.
  const absl::StatusOr<core::LeaseInfo> lease = HeldLease(lease_id);
  if (!lease.ok()) return lease.status();
  // A stop after this point cancels the motion (the loop compares epochs).
  uint64_t stop_epoch = controller_->stop_epoch();
  core::PlanOptions options;
  options.margins = margins;
  options.period_s = controller_->period_s();
  core::ControllerSnapshot snap = controller_->Snapshot();
  switch (snap.state) {
    case ControllerState::kFault:
    case ControllerState::kDisabled:
      return NotPowered(snap);
    case ControllerState::kMoving:
    case ControllerState::kStopping:
      if (!preempt) {
        return absl::FailedPreconditionError(
            absl::StrCat("motion ", snap.active_motion_id,
                         " is running: wait for it, stop it, or set preempt"));
      }
      if (clock_.NowNs() > start_deadline_ns) {
        return absl::DeadlineExceededError("the call's deadline passed");
      }
      // A request that cannot be planned must not stop the running motion:
      // plan it from here first (the real plan starts where the robot stops).
      if (absl::StatusOr<std::shared_ptr<const core::Trajectory>> trial =
              Plan(spec, snap.commanded, limits, geometry, options, nullptr);
          !trial.ok() &&
          (trial.status().code() == absl::StatusCode::kInvalidArgument ||
           trial.status().code() == absl::StatusCode::kOutOfRange)) {
        return trial.status();
      }
      stop_epoch = controller_->RequestStop(core::StopCategory::kCategory2,
                                            core::MotionEndReason::kPreempted);
      if (!WaitForState(
              {ControllerState::kIdle, ControllerState::kDisabled,
               ControllerState::kFault},
              std::min(start_deadline_ns, clock_.NowNs() + kPreemptWaitNs))) {
        return absl::DeadlineExceededError(
            "the preempted motion did not stop before the call's deadline");
      }
      snap = controller_->Snapshot();
      if (snap.state != ControllerState::kIdle) {
        return absl::FailedPreconditionError(
            absl::StrCat("after preempting, the controller is ",
                         core::ToString(snap.state)));
      }
      break;
    case ControllerState::kIdle:
      break;
  }
  if (!snap.referenced) {
    return absl::FailedPreconditionError(
        "the joints are not referenced (homed): motion is refused");
  }
  absl::StatusOr<std::shared_ptr<const core::Trajectory>> t =
      Plan(spec, snap.commanded, limits, std::move(geometry), options, nullptr);
  if (!t.ok()) return t.status();
  absl::StatusOr<std::vector<core::OutputEvent>> events =
      ResolveEvents(spec, **t, *backend_);
  if (!events.ok()) return events.status();
  const double cycles =
      std::ceil((*t)->duration_s() / controller_->period_s()) + 16.0;
  const double max = settings_.record_max_samples;
  const int every = static_cast<int>(std::ceil(cycles / max));
  const size_t capacity =
      static_cast<size_t>(std::min(max, std::ceil(cycles / every) + 1));
  MotionEntry entry;
  entry.kind = spec.kind;
  {
    std::lock_guard<std::mutex> rl(registry_mu_);
    entry.motion = std::make_shared<core::Motion>(
        ++next_id_, *t, start_deadline_ns, capacity, every, stop_epoch,
        lease->generation);
    entry.motion->SetOutputEvents(*std::move(events));
    registry_.push_back(entry);
    // Forget the oldest finished motions beyond records_kept.
    while (static_cast<int>(registry_.size()) > settings_.records_kept &&
           core::IsFinal(registry_.front().motion->outcome())) {
      registry_.pop_front();
    }
  }
  if (absl::Status s = controller_->Submit(entry.motion); !s.ok()) {
    // Never handed over: final now, so the registry can forget it.
    entry.motion->Finish(core::MotionOutcome::kRejected,
                         core::MotionEndReason::kNotReady, clock_.NowNs(), 0);
    return s;
  }
  const int64_t wait_until = clock_.NowNs() + kHandOverWaitNs;
  while (entry.motion->outcome() == core::MotionOutcome::kQueued &&
         clock_.NowNs() < wait_until) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  if (entry.motion->outcome() == core::MotionOutcome::kRejected) {
    return FromEndReason(*entry.motion);
  }
  log_->Info("motion", absl::StrCat("id=", entry.motion->id(),
                                    " kind=", ToString(spec.kind),
                                    " duration_s=", Fmt((*t)->duration_s())));
  return entry;
}

absl::StatusOr<core::LeaseInfo> MotionRuntime::HeldLease(
    const std::string& lease_id) const {
  if (absl::Status s = leases_.Check(lease_id); !s.ok()) return s;
  const std::optional<core::LeaseInfo> lease = leases_.Current();
  if (!lease || lease->lease_id != lease_id) {
    return absl::FailedPreconditionError("the lease lapsed");
  }
  return *lease;
}

core::AxisLimits MotionRuntime::JogLimits(core::JogMode mode) const {
  const double f = settings_.jog_speed_fraction;
  const core::MotionLimits& l = settings_.limits;
  if (mode == core::JogMode::kJoint) {
    return {f * l.joint_velocity_rad_per_s, f * l.joint_acceleration_rad_per_s2,
            f * l.joint_jerk_rad_per_s3};
  }
  return {f * l.tool_speed_mm_per_s, f * l.tool_acceleration_mm_per_s2,
          f * l.tool_jerk_mm_per_s3};
}

absl::StatusOr<std::shared_ptr<core::JogSession>> MotionRuntime::StartJog(
    core::JogMode mode, double fraction1, double fraction2,
    std::shared_ptr<const core::RobotGeometry> geometry,
    const core::SingularityMargins& margins, const std::string& lease_id) {
  std::lock_guard<std::mutex> lock(start_mu_);
  if (shutting_down_.load()) {
    return absl::UnavailableError("the server is shutting down");
  }
  const absl::StatusOr<core::LeaseInfo> lease = HeldLease(lease_id);
  if (!lease.ok()) return lease.status();
  const uint64_t stop_epoch = controller_->stop_epoch();
  const core::ControllerSnapshot snap = controller_->Snapshot();
  switch (snap.state) {
    case ControllerState::kFault:
    case ControllerState::kDisabled:
      return NotPowered(snap);
    case ControllerState::kMoving:
    case ControllerState::kStopping:
      return absl::FailedPreconditionError(absl::StrCat(
          snap.active_jog_id != 0 ? "jog " : "motion ",
          snap.active_jog_id != 0 ? snap.active_jog_id : snap.active_motion_id,
          " is running: wait for it or stop it"));
    case ControllerState::kIdle:
      break;
  }
  if (!snap.referenced) {
    return absl::FailedPreconditionError(
        "the joints are not referenced (homed): jogging is refused");
  }
  core::JogOptions options;
  options.mode = mode;
  options.limits = JogLimits(mode);
  options.timeout_ns = settings_.jog_timeout_ns;
  options.geometry = std::move(geometry);
  options.margins = margins;
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  auto jog = std::make_shared<core::JogSession>(++next_jog_id_, options,
                                                controller_->period_s(),
                                                stop_epoch, lease->generation);
  jog->Command(fraction1, fraction2, clock_.NowNs());
  if (absl::Status s = controller_->SubmitJog(jog); !s.ok()) return s;
  const int64_t wait_until = clock_.NowNs() + kHandOverWaitNs;
  while (!jog->started() && !jog->finished() && clock_.NowNs() < wait_until) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  if (!jog->started()) {
    jog->End();
    return absl::FailedPreconditionError(absl::StrCat(
        "jog refused: ",
        jog->finished() ? core::ToString(jog->end_reason())
                        : "the control loop did not take it within 0.5 s",
        jog->motion().hold().held
            ? absl::StrCat(
                  " (start is outside: ", jog->motion().hold().constraint, ")")
            : ""));
  }
  log_->Info("jog",
             absl::StrCat("id=", jog->id(), " mode=",
                          mode == core::JogMode::kJoint ? "joint" : "cartesian",
                          " holder=\"", lease->holder, "\""));
  return jog;
}

std::optional<MotionEntry> MotionRuntime::Find(uint64_t motion_id) const {
  std::lock_guard<std::mutex> lock(registry_mu_);
  for (const MotionEntry& e : registry_) {
    if (e.motion->id() == motion_id) return e;
  }
  return std::nullopt;
}

}  // namespace d2delta::server
