#include "motion_convert.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/status_mapping.h"

namespace d2delta::server::internal {
namespace {

absl::Status Finite(const char* path, double v) {
  if (std::isfinite(v)) return absl::OkStatus();
  return InvalidField(path, absl::StrCat(path, " = ", v, " must be finite"));
}

}  // namespace

absl::Status FinitePoint(const std::string& path, const v1::ToolPoint& p) {
  if (absl::Status s = Finite((path + ".x_mm").c_str(), p.x_mm()); !s.ok())
    return s;
  return Finite((path + ".y_mm").c_str(), p.y_mm());
}

google::protobuf::Timestamp SteadyToTimestamp(int64_t steady_ns,
                                              const core::Clock& clock) {
  const int64_t wall_now =
      std::chrono::duration_cast<std::chrono::nanoseconds>(
          std::chrono::system_clock::now().time_since_epoch())
          .count();
  const int64_t wall = wall_now - (clock.NowNs() - steady_ns);
  google::protobuf::Timestamp t;
  t.set_seconds(wall / 1'000'000'000);
  t.set_nanos(static_cast<int32_t>(wall % 1'000'000'000));
  return t;
}

google::protobuf::Duration SecondsToDuration(double seconds) {
  const int64_t ns = static_cast<int64_t>(std::llround(seconds * 1e9));
  google::protobuf::Duration d;
  d.set_seconds(ns / 1'000'000'000);
  d.set_nanos(static_cast<int32_t>(ns % 1'000'000'000));
  return d;
}

int64_t DurationToNs(const google::protobuf::Duration& d) {
  // Clamped to +-100 years: no overflow for any value a client can send.
  constexpr int64_t kMaxSeconds = 100LL * 365 * 24 * 3600;
  const int64_t seconds =
      std::clamp<int64_t>(d.seconds(), -kMaxSeconds, kMaxSeconds);
  return seconds * 1'000'000'000 + d.nanos();
}

namespace {

// A move's taught point, given instead of a target.
absl::StatusOr<TaughtPointRecord> TaughtTarget(const std::string& name,
                                               bool has_target,
                                               const std::string& frame,
                                               const CellTargets& cell) {
  if (has_target) {
    return InvalidField("move.taught_point",
                        "give move.target or move.taught_point, not both");
  }
  if (!frame.empty()) {
    return InvalidField("move.frame",
                        "move.frame is not used with move.taught_point (a "
                        "taught point is a pose)");
  }
  return cell.data->Point("move.taught_point", name);
}

}  // namespace

// A move's output events (where they fire is checked against the plan).
absl::Status EventsFromProto(
    const google::protobuf::RepeatedPtrField<v1::OutputEvent>& events,
    MoveSpec* spec) {
  for (int i = 0; i < events.size(); ++i) {
    const v1::OutputEvent& e = events.Get(i);
    MoveSpec::Event ev;
    ev.output = e.output();
    ev.value = e.value();
    switch (e.at_case()) {
      case v1::OutputEvent::kArcLengthMm:
        ev.arc_length_mm = e.arc_length_mm();
        break;
      case v1::OutputEvent::kWaypoint:
        ev.waypoint = e.waypoint();
        break;
      case v1::OutputEvent::AT_NOT_SET:
        return InvalidField(absl::StrCat("move.events[", i, "]"),
                            absl::StrCat("move.events[", i,
                                         "]: give arc_length_mm or waypoint"));
    }
    spec->events.push_back(ev);
  }
  return absl::OkStatus();
}

absl::StatusOr<MoveSpec> FromProto(const v1::JointMove& m,
                                   const CellTargets& cell) {
  MoveSpec spec;
  spec.kind = MoveSpec::Kind::kJoints;
  if (!m.taught_point().empty()) {
    absl::StatusOr<TaughtPointRecord> p =
        TaughtTarget(m.taught_point(), m.has_target(), "", cell);
    if (!p.ok()) return p.status();
    spec.joint_target = p->joints;
    return spec;
  }
  if (!m.has_target())
    return InvalidField("move.target",
                        "move.target (or move.taught_point) is required");
  if (absl::Status s =
          Finite("move.target.theta1_rad", m.target().theta1_rad());
      !s.ok())
    return s;
  if (absl::Status s =
          Finite("move.target.theta4_rad", m.target().theta4_rad());
      !s.ok())
    return s;
  spec.joint_target = server::FromProto(m.target());
  return spec;
}

absl::StatusOr<MoveSpec> FromProto(const v1::LinearMove& m,
                                   const CellTargets& cell) {
  MoveSpec spec;
  spec.kind = MoveSpec::Kind::kLinear;
  if (!m.taught_point().empty()) {
    absl::StatusOr<TaughtPointRecord> p =
        TaughtTarget(m.taught_point(), m.has_target(), m.frame(), cell);
    if (!p.ok()) return p.status();
    // The pose's point o under the geometry in use (a calibration may have
    // moved it since it was taught; the joints are the pose).
    absl::StatusOr<core::Configuration> fk =
        core::ForwardKinematics(*cell.geometry, p->joints);
    if (!fk.ok()) return WithFieldPrefix(fk.status(), "move.taught_point");
    spec.tool_target = fk->tool;
    if (absl::Status s = EventsFromProto(m.events(), &spec); !s.ok()) return s;
    return spec;
  }
  if (!m.has_target())
    return InvalidField("move.target",
                        "move.target (or move.taught_point) is required");
  if (absl::Status s = FinitePoint("move.target", m.target()); !s.ok())
    return s;
  absl::StatusOr<core::WorkFrame> frame =
      cell.data->Frame("move.frame", m.frame());
  if (!frame.ok()) return frame.status();
  spec.tool_target = core::ToolPointForTcp(*frame, cell.data->tool_offset,
                                           server::FromProto(m.target()));
  if (absl::Status s = EventsFromProto(m.events(), &spec); !s.ok()) return s;
  return spec;
}

absl::StatusOr<MoveSpec> FromProto(const v1::ArcMove& m,
                                   const CellTargets& cell) {
  if (!m.has_center())
    return InvalidField("move.center", "move.center is required");
  if (absl::Status s = FinitePoint("move.center", m.center()); !s.ok())
    return s;
  if (absl::Status s = Finite("move.sweep_rad", m.sweep_rad()); !s.ok())
    return s;
  if (absl::Status s = Finite("move.turns", m.turns()); !s.ok()) return s;
  if (m.sweep_rad() != 0.0 && m.turns() != 0.0) {
    return InvalidField("move.turns",
                        "give either move.sweep_rad or move.turns, not both");
  }
  absl::StatusOr<core::WorkFrame> frame =
      cell.data->Frame("move.frame", m.frame());
  if (!frame.ok()) return frame.status();
  MoveSpec spec;
  spec.kind = MoveSpec::Kind::kArc;
  // A TCP arc is the same arc of o, shifted by the tool offset; a frame
  // rotates it (counter-clockwise stays counter-clockwise).
  spec.center = core::ToolPointForTcp(*frame, cell.data->tool_offset,
                                      server::FromProto(m.center()));
  spec.sweep_rad =
      m.sweep_rad() != 0.0 ? m.sweep_rad() : 2.0 * M_PI * m.turns();
  if (spec.sweep_rad == 0.0) {
    return InvalidField("move.sweep_rad",
                        "move.sweep_rad or move.turns must be non-zero");
  }
  if (m.has_radius_mm()) {
    if (absl::Status s = Finite("move.radius_mm", m.radius_mm()); !s.ok())
      return s;
    spec.radius_mm = m.radius_mm();
  }
  if (m.has_start_angle_rad()) {
    if (absl::Status s = Finite("move.start_angle_rad", m.start_angle_rad());
        !s.ok())
      return s;
    spec.start_angle_rad = m.start_angle_rad() + frame->rotation_rad;
  }
  if (absl::Status s = EventsFromProto(m.events(), &spec); !s.ok()) return s;
  return spec;
}

absl::StatusOr<MoveSpec> FromProto(const v1::PathMove& m, int max_points,
                                   const CellTargets& cell) {
  if (m.waypoints_size() == 0) {
    return InvalidField("move.waypoints", "move.waypoints is empty");
  }
  if (m.waypoints_size() > max_points) {
    return InvalidField("move.waypoints",
                        absl::StrCat("move.waypoints has ", m.waypoints_size(),
                                     " points, more than the limit of ",
                                     max_points, " (limits.max_batch_points)"));
  }
  absl::StatusOr<core::WorkFrame> frame =
      cell.data->Frame("move.frame", m.frame());
  if (!frame.ok()) return frame.status();
  MoveSpec spec;
  spec.kind = MoveSpec::Kind::kPath;
  for (int i = 0; i < m.waypoints_size(); ++i) {
    if (absl::Status s = FinitePoint(absl::StrCat("move.waypoints[", i, "]"),
                                     m.waypoints(i));
        !s.ok())
      return s;
    spec.waypoints.push_back(core::ToolPointForTcp(
        *frame, cell.data->tool_offset, server::FromProto(m.waypoints(i))));
  }
  if (!std::isfinite(m.blend_mm()) || m.blend_mm() < 0.0) {
    return InvalidField("move.blend_mm",
                        absl::StrCat("move.blend_mm = ", m.blend_mm(),
                                     " must be finite and >= 0"));
  }
  spec.blend_mm = m.blend_mm();
  if (absl::Status s = EventsFromProto(m.events(), &spec); !s.ok()) return s;
  return spec;
}

v1::ControllerState ToProto(core::ControllerState s) {
  switch (s) {
    case core::ControllerState::kDisabled:
      return v1::CONTROLLER_STATE_DISABLED;
    case core::ControllerState::kIdle:
      return v1::CONTROLLER_STATE_IDLE;
    case core::ControllerState::kMoving:
      return v1::CONTROLLER_STATE_MOVING;
    case core::ControllerState::kStopping:
      return v1::CONTROLLER_STATE_STOPPING;
    case core::ControllerState::kFault:
      return v1::CONTROLLER_STATE_FAULT;
  }
  return v1::CONTROLLER_STATE_UNSPECIFIED;
}

v1::MotionOutcome ToProto(core::MotionOutcome o) {
  switch (o) {
    case core::MotionOutcome::kQueued:
      return v1::MOTION_OUTCOME_QUEUED;
    case core::MotionOutcome::kRunning:
      return v1::MOTION_OUTCOME_RUNNING;
    case core::MotionOutcome::kSucceeded:
      return v1::MOTION_OUTCOME_SUCCEEDED;
    case core::MotionOutcome::kStopped:
      return v1::MOTION_OUTCOME_STOPPED;
    case core::MotionOutcome::kPreempted:
      return v1::MOTION_OUTCOME_PREEMPTED;
    case core::MotionOutcome::kAborted:
      return v1::MOTION_OUTCOME_ABORTED;
    case core::MotionOutcome::kRejected:
      return v1::MOTION_OUTCOME_REJECTED;
  }
  return v1::MOTION_OUTCOME_UNSPECIFIED;
}

v1::Lease ToProto(const core::LeaseInfo& lease, const core::Clock& clock) {
  v1::Lease out;
  out.set_lease_id(lease.lease_id);
  out.set_holder(lease.holder);
  *out.mutable_ttl() =
      SecondsToDuration(static_cast<double>(lease.ttl_ns) * 1e-9);
  *out.mutable_expire_time() = SteadyToTimestamp(lease.expires_ns, clock);
  return out;
}

v1::MotionStatus ToProto(const MotionEntry& entry, const core::Clock& clock) {
  const core::Motion& m = *entry.motion;
  v1::MotionStatus out;
  out.set_motion_id(m.id());
  out.set_kind(ToString(entry.kind));
  const core::MotionOutcome outcome = m.outcome();  // read first: then final
  out.set_outcome(ToProto(outcome));
  if (core::IsFinal(outcome)) {
    std::string why = core::ToString(m.end_reason());
    if (m.end_reason() == core::MotionEndReason::kFault &&
        m.fault_word() != 0) {
      why = absl::StrCat(why, ": ", core::FaultWordToString(m.fault_word()));
    }
    out.set_end_reason(why);
    *out.mutable_end_time() = SteadyToTimestamp(m.ended_ns(), clock);
  }
  *out.mutable_planned_duration() =
      SecondsToDuration(m.trajectory().duration_s());
  if (m.started_ns() != 0) {
    *out.mutable_start_time() = SteadyToTimestamp(m.started_ns(), clock);
  }
  out.set_max_following_error_rad(m.max_following_error_rad());
  out.set_fault_word(m.fault_word());
  out.set_stop_cycle(m.stop_cycle());
  const absl::Span<const core::OutputEvent> events = m.output_events();
  for (size_t i = 0; i < events.size(); ++i) {
    v1::OutputEventStatus* e = out.add_output_events();
    e->set_output(events[i].output);
    e->set_value(events[i].value);
    e->set_arc_length_mm(events[i].s);
    if (const int64_t ns = m.event_fired_ns(i); ns >= 0) {
      e->mutable_fire_offset()->set_seconds(ns / 1'000'000'000);
      e->mutable_fire_offset()->set_nanos(
          static_cast<int32_t>(ns % 1'000'000'000));
    }
  }
  *out.mutable_progress() = ProgressOf(m, outcome);
  return out;
}

core::StopCategory FromProto(v1::StopCategory category) {
  switch (category) {
    case v1::STOP_CATEGORY_IMMEDIATE_POWER_OFF:
      return core::StopCategory::kCategory0;
    case v1::STOP_CATEGORY_CONTROLLED_POWER_OFF:
      return core::StopCategory::kCategory1;
    default:
      return core::StopCategory::kCategory2;
  }
}

absl::StatusOr<int64_t> IntervalNs(bool has,
                                   const google::protobuf::Duration& interval,
                                   int64_t default_ns, int64_t min_ns,
                                   const char* field, const char* min_text) {
  const int64_t ns = has ? DurationToNs(interval) : default_ns;
  if (ns < min_ns || ns > 60'000'000'000) {
    return InvalidField(
        field, absl::StrCat(field, " = ", static_cast<double>(ns) * 1e-9,
                            " s is outside [", min_text, ", 60 s]"));
  }
  return ns;
}

v1::MotionProgress ProgressOf(const core::Motion& m,
                              core::MotionOutcome outcome) {
  v1::MotionProgress p;
  const core::Trajectory& t = m.trajectory();
  const double total = t.length();
  double done = m.progress_s();
  double elapsed_s = m.progress_time_s();
  if (outcome == core::MotionOutcome::kSucceeded) {
    done = total;  // also a motion of length 0
    elapsed_s = t.duration_s();
  }
  p.set_length_done(done);
  p.set_length_total(total);
  p.set_fraction(total > 0.0 ? std::clamp(done / total, 0.0, 1.0)
                 : outcome == core::MotionOutcome::kSucceeded ? 1.0
                                                              : 0.0);
  *p.mutable_elapsed() = SecondsToDuration(elapsed_s);
  *p.mutable_time_remaining() = SecondsToDuration(
      core::IsFinal(outcome) ? 0.0 : std::max(0.0, t.duration_s() - elapsed_s));
  if (core::IsFinal(outcome)) {
    p.set_phase(v1::MOTION_PHASE_ENDED);
  } else if (outcome == core::MotionOutcome::kQueued) {
    p.set_phase(v1::MOTION_PHASE_QUEUED);
  } else if (m.stop_cycle() != 0) {
    p.set_phase(v1::MOTION_PHASE_STOPPING);
  } else {
    p.set_phase(m.held() ? v1::MOTION_PHASE_HELD : v1::MOTION_PHASE_MOVING);
  }
  return p;
}

v1::RobotState ToProto(const core::ControllerSnapshot& s,
                       const core::RobotGeometry& geometry,
                       const core::LeaseManager& leases,
                       const core::Clock& clock, const CellData& cell,
                       const std::string& tcp_frame_id,
                       const core::WorkFrame& tcp_frame) {
  v1::RobotState out;
  *out.mutable_time() = SteadyToTimestamp(s.time_ns, clock);
  out.set_cycle(s.cycle);
  out.set_controller_state(ToProto(s.state));
  out.set_enabled(s.enabled);
  out.set_referenced(s.referenced);
  out.set_feedback_valid(s.feedback_valid);
  if (s.measured_time_ns != 0) {
    *out.mutable_measured_time() = SteadyToTimestamp(s.measured_time_ns, clock);
  }
  *out.mutable_measured_joints() = server::ToProto(s.measured);
  out.mutable_measured_joint_velocity()->set_theta1_rad_per_s(
      s.measured_velocity.theta1_rad_per_s);
  out.mutable_measured_joint_velocity()->set_theta4_rad_per_s(
      s.measured_velocity.theta4_rad_per_s);
  *out.mutable_commanded_joints() = server::ToProto(s.commanded);
  absl::StatusOr<core::ToolMotion> tool = core::ForwardMotion(
      geometry, {s.measured, s.measured_velocity, {0.0, 0.0}});
  if (tool.ok()) {
    *out.mutable_tool() = server::ToProto(tool->position);
    *out.mutable_tcp() = server::ToProto(
        core::TcpInFrame(tcp_frame, cell.tool_offset, tool->position));
    out.set_tcp_frame(tcp_frame_id);
    out.mutable_tool_velocity()->set_vx_mm_per_s(tool->velocity.vx_mm_per_s);
    out.mutable_tool_velocity()->set_vy_mm_per_s(tool->velocity.vy_mm_per_s);
  }
  out.set_active_motion_id(s.active_motion_id);
  out.set_last_motion_id(s.last_motion_id);
  if (s.fault != core::ControllerFault::kNone)
    out.set_fault(core::ToString(s.fault));
  out.set_fault_word(s.fault_word);
  out.set_fault_word_text(core::FaultWordToString(s.fault_word));
  if (auto lease = leases.Current()) out.set_lease_holder(lease->holder);
  out.set_following_error_rad(s.following_error_rad);
  out.set_speed_override_percent(s.speed_override * 100.0);
  out.set_effective_speed_override_percent(s.effective_speed_override * 100.0);
  out.set_active_jog_id(s.active_jog_id);
  out.set_jog_limit(s.jog_hold);
  return out;
}

void FillBusDiagnostics(const core::Backend& backend, v1::RobotState* state) {
  const core::BusDiagnosticsSource* source = backend.diagnostics();
  if (source == nullptr) return;
  const core::BusDiagnostics d = source->ReadBusDiagnostics();
  v1::BusDiagnostics* out = state->mutable_bus();
  out->set_cycles(d.cycles);
  out->set_timeouts(d.timeouts);
  out->set_exceptions(d.exceptions);
  out->set_crc_errors(d.crc_errors);
  out->set_other_errors(d.other_errors);
  out->set_reconnects(d.reconnects);
  *out->mutable_cycle_time_mean() = SecondsToDuration(d.cycle_time_mean_s);
  *out->mutable_cycle_time_max() = SecondsToDuration(d.cycle_time_max_s);
  out->set_last_error(d.last_error);
  for (const uint16_t code : d.drive_error_code)
    out->add_drive_error_codes(code);
}

v1::TrajectorySample ToProto(const core::TrajectorySample& s) {
  v1::TrajectorySample out;
  out.set_time_s(s.t_s);
  *out.mutable_joints() = server::ToProto(
      core::JointMotion{s.joints, s.joint_velocity, s.joint_acceleration});
  *out.mutable_tool() = server::ToProto(
      core::ToolMotion{s.tool, s.tool_velocity, s.tool_acceleration});
  return out;
}

void FillRecord(const MotionEntry& entry, double period_s,
                const core::Clock& clock,
                v1::GetExecutionRecordResponse* response) {
  const core::Motion& m = *entry.motion;
  *response->mutable_motion() = ToProto(entry, clock);
  const double dt = period_s * m.record_every();
  *response->mutable_sample_period() = SecondsToDuration(dt);
  response->set_truncated(m.record_truncated());
  const auto record = m.record();
  const core::Trajectory& traj = m.trajectory();
  const core::RobotGeometry& g = traj.geometry();
  const size_t n = record.size();
  response->mutable_samples()->Reserve(static_cast<int>(n));
  for (size_t i = 0; i < n; ++i) {
    const core::RecordSample& r = record[i];
    v1::RecordSample* out = response->add_samples();
    out->set_time_s(static_cast<double>(r.t_ns) * 1e-9);
    out->set_braking(r.braking != 0);
    core::TrajectorySample planned;
    if (traj.Evaluate(r.path, true, &planned)) {
      *out->mutable_planned_tool() = server::ToProto(core::ToolMotion{
          planned.tool, planned.tool_velocity, planned.tool_acceleration});
      *out->mutable_planned_joints() = server::ToProto(core::JointMotion{
          planned.joints, planned.joint_velocity, planned.joint_acceleration});
    }
    *out->mutable_commanded() = server::ToProto(r.commanded);
    // Measured joint acceleration: central difference of the measured rates
    // over +-2 samples (one-sided at the ends).
    const size_t lo = i >= 2 ? i - 2 : 0, hi = std::min(n - 1, i + 2);
    core::JointAccelerations qdd;
    if (hi > lo) {
      const double span =
          static_cast<double>(record[hi].t_ns - record[lo].t_ns) * 1e-9;
      qdd = {(record[hi].measured_velocity.theta1_rad_per_s -
              record[lo].measured_velocity.theta1_rad_per_s) /
                 span,
             (record[hi].measured_velocity.theta4_rad_per_s -
              record[lo].measured_velocity.theta4_rad_per_s) /
                 span};
    }
    const core::JointMotion measured{r.measured, r.measured_velocity, qdd};
    *out->mutable_measured_joints() = server::ToProto(measured);
    absl::StatusOr<core::ToolMotion> tool = core::ForwardMotion(g, measured);
    if (tool.ok()) *out->mutable_measured_tool() = server::ToProto(*tool);
  }
}

}  // namespace d2delta::server::internal
