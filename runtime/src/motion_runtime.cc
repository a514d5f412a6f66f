#include "d2delta/runtime/motion_runtime.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/backends/builtin_backends.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/tool_path.h"
#include "d2delta/util/error_info.h"
#include "hand_overs.h"

namespace d2delta::runtime {
namespace {

using core::ControllerState;

// An arc's stated radius and start angle must describe the current position
// this closely (mm); the same tolerance as the planner's start check.
constexpr double kArcStartToleranceMm = 1e-3;
std::string Fmt(double v) { return absl::StrFormat("%.6g", v); }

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
    const ServerSettings& settings, const Logger* log,
    const BackendRegistration& more_backends) {
  std::unique_ptr<MotionRuntime> r(new MotionRuntime(settings, log));
  core::BackendRegistry registry;
  backends::RegisterBuiltinBackends(&registry);
  if (more_backends) more_backends(&registry);
  absl::StatusOr<std::unique_ptr<core::Backend>> backend =
      registry.Create(BackendConfigFor(settings, settings.backend, &r->clock_));
  if (!backend.ok()) return backend.status();
  r->backend_ = std::move(*backend);
  if (absl::Status s = r->backend_->Open(); !s.ok()) return s;
  r->controller_ = std::make_unique<core::Controller>(
      settings.motion.controller, r->backend_.get(), &r->clock_);
  r->controller_->Start();
  r->hand_overs_ = std::make_unique<internal::HandOvers>(&r->clock_);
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
  // Every waiting call answers (UNAVAILABLE, or with the motion the loop
  // took) before the loop stops; later calls are answered UNAVAILABLE.
  if (hand_overs_ != nullptr) hand_overs_->AwaitIdle();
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
  // Going where the tool already is (within the planner's start tolerance)
  // is a motion of length 0 that succeeds at once, with its record: a loop
  // "go to P" needs no special case when it is at P already. A full circle
  // still runs.
  auto at_tool = [&](const core::ToolPoint& q) {
    return std::isfinite(q.x_mm) && std::isfinite(q.y_mm) &&
           std::hypot(q.x_mm - p.x_mm, q.y_mm - p.y_mm) <=
               options.start_tolerance_mm;
  };
  // (Output events need a tool path: a move of length 0 with events is
  // planned as a path and refused like one.)
  const bool stays =
      spec.events.empty() &&
      ((spec.kind == MoveSpec::Kind::kLinear && at_tool(spec.tool_target)) ||
       (spec.kind == MoveSpec::Kind::kPath && !spec.waypoints.empty() &&
        std::all_of(spec.waypoints.begin(), spec.waypoints.end(), at_tool)));
  if (stays) {
    return core::Trajectory::PlanJointMove(std::move(geometry), from, from,
                                           limits, options, report);
  }
  absl::StatusOr<core::ToolPath> path = absl::InvalidArgumentError("no path");
  switch (spec.kind) {
    case MoveSpec::Kind::kLinear:
      path = core::ToolPath::Line(p, spec.tool_target);
      if (!path.ok()) {
        return util::WithErrorInfo(
            absl::InvalidArgumentError(absl::StrCat(
                "target (", Fmt(spec.tool_target.x_mm), ", ",
                Fmt(spec.tool_target.y_mm),
                ") must be finite and differ from the tool's position (",
                Fmt(p.x_mm), ", ", Fmt(p.y_mm), ")")),
            util::kReasonInvalidValue, "target");
      }
      break;
    case MoveSpec::Kind::kArc: {
      const double dx = p.x_mm - spec.center.x_mm,
                   dy = p.y_mm - spec.center.y_mm;
      const double r = std::hypot(dx, dy);
      const double a = std::atan2(dy, dx);
      if (spec.radius_mm &&
          std::fabs(*spec.radius_mm - r) > kArcStartToleranceMm) {
        return util::Error(
            absl::FailedPreconditionError(absl::StrCat(
                "radius_mm = ", Fmt(*spec.radius_mm), " but the tool is ",
                Fmt(r),
                " mm from the centre: move to the circle's start first")),
            util::kReasonNotAtPathStart,
            {{util::kMetaValue, Fmt(*spec.radius_mm)}}, "radius_mm");
      }
      if (spec.start_angle_rad) {
        const double d = std::remainder(*spec.start_angle_rad - a, 2 * M_PI);
        if (std::fabs(d) * r > kArcStartToleranceMm) {
          return util::Error(
              absl::FailedPreconditionError(absl::StrCat(
                  "start_angle_rad = ", Fmt(*spec.start_angle_rad),
                  " but the tool is at angle ", Fmt(a),
                  " rad about the centre: move to the circle's start first")),
              util::kReasonNotAtPathStart,
              {{util::kMetaValue, Fmt(*spec.start_angle_rad)}},
              "start_angle_rad");
        }
      }
      if (!std::isfinite(spec.sweep_rad) || spec.sweep_rad == 0.0) {
        return util::WithErrorInfo(
            absl::InvalidArgumentError(
                absl::StrCat("sweep_rad = ", Fmt(spec.sweep_rad),
                             " (or turns) must be finite and non-zero")),
            util::kReasonInvalidValue, "sweep_rad");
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

absl::StatusOr<core::LeaseInfo> MotionRuntime::HeldLease(
    const std::string& lease_id) const {
  if (absl::Status s = leases_.Check(lease_id); !s.ok()) return s;
  const std::optional<core::LeaseInfo> lease = leases_.Current();
  if (!lease || lease->lease_id != lease_id) {
    return util::WithErrorInfo(
        absl::FailedPreconditionError("the lease lapsed"),
        util::kReasonLeaseExpired);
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

absl::StatusOr<core::LeaseInfo> MotionRuntime::TakeOverLease(
    const std::string& holder, int64_t ttl_ns, std::string* previous_holder) {
  // A bad request stops nothing.
  if (absl::Status s = core::LeaseManager::CheckRequest(holder, ttl_ns);
      !s.ok()) {
    return s;
  }
  // First the stop, named: the new generation would stop the old holder's
  // motion too, but as "lease lapsed". (A lease taken meanwhile by someone
  // else is taken over all the same; its motion then reports the lapse.)
  if (leases_.Current().has_value()) {
    controller_->RequestStop(core::StopCategory::kCategory2,
                             core::MotionEndReason::kLeaseTaken);
  }
  absl::StatusOr<core::LeaseInfo> lease =
      leases_.TakeOver(holder, ttl_ns, previous_holder);
  if (lease.ok()) {
    log_->Warning("lease", absl::StrCat("taken over by \"", holder,
                                        "\" from \"", *previous_holder, "\""));
  }
  return lease;
}

std::vector<MotionEntry> MotionRuntime::Motions() const {
  std::lock_guard<std::mutex> lock(registry_mu_);
  return std::vector<MotionEntry>(registry_.rbegin(), registry_.rend());
}

absl::StatusOr<MotionEntry> MotionRuntime::Cancel(uint64_t motion_id,
                                                  core::StopCategory category,
                                                  bool* cancelled) {
  absl::StatusOr<MotionEntry> e = Get(motion_id);
  if (!e.ok()) return e.status();
  *cancelled = !core::IsFinal(e->motion->outcome());
  if (*cancelled) {
    e->motion->RequestCancel(category);
    log_->Info("cancel", absl::StrCat("motion=", motion_id, " category=",
                                      static_cast<int>(category)));
  }
  return *e;
}

absl::StatusOr<MotionEntry> MotionRuntime::Get(uint64_t motion_id) const {
  std::optional<MotionEntry> e = Find(motion_id);
  if (!e) {
    return util::Error(absl::NotFoundError(absl::StrCat(
                           "motion_id ", motion_id,
                           " is not known (the server keeps the last ",
                           settings_.records_kept, " motions)")),
                       util::kReasonUnknownId,
                       {{util::kMetaValue, absl::StrCat(motion_id)}},
                       "motion_id");
  }
  return *e;
}

std::optional<MotionEntry> MotionRuntime::Find(uint64_t motion_id) const {
  std::lock_guard<std::mutex> lock(registry_mu_);
  for (const MotionEntry& e : registry_) {
    if (e.motion->id() == motion_id) return e;
  }
  return std::nullopt;
}

}  // namespace d2delta::runtime
