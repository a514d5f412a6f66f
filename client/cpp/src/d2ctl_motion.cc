#include "d2ctl_motion.h"

#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <thread>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2ctl_common.h"
#include "d2ctl_interrupt.h"
#include "d2delta/client/record_csv.h"

namespace d2delta::client::cli {

namespace v1 = d2delta::v1;
namespace dc = d2delta::client;

/// SIGINT (Ctrl-C) is blocked in every thread so that OnInterrupt's thread
/// alone takes it. Call before any thread exists (the Client's channel).
void BlockInterrupts() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

std::string DefaultHolder() {
  char host[256] = {};
  if (gethostname(host, sizeof(host) - 1) != 0) return "d2ctl";
  return absl::StrCat("d2ctl@", host);
}

/// The target of `shape`: two numbers, or --point NAME (a taught point).
/// Both given are sent as given (the server refuses them). @return the
/// first number's option.
CLI::Option* TargetOrPoint(CLI::App* shape, MotionArgs& m, const char* first,
                           const char* second, const char* unit) {
  CLI::Option* a = shape->add_option(first, m.a, unit);
  CLI::Option* b = shape->add_option(second, m.b, unit);
  CLI::Option* point =
      shape->add_option("--point", m.point, "instead: a taught point's name");
  const std::string name = shape->get_name();
  shape->callback([=] {
    if (point->count() == 0 && (a->count() == 0 || b->count() == 0)) {
      throw CLI::ValidationError(
          name,
          absl::StrCat("give ", first, " and ", second, ", or --point NAME"));
    }
  });
  return a;
}

ShapeCommands AddShapes(CLI::App* parent, MotionArgs& m) {
  ShapeCommands s;
  s.joints = parent->add_subcommand("joints", "synchronised joint move");
  s.joints_target = TargetOrPoint(s.joints, m, "theta1", "theta4", "rad");
  s.line = parent->add_subcommand(
      "line", "straight line of the tool (TCP target in --frame)");
  s.line_target = TargetOrPoint(s.line, m, "x", "y", "mm (the TCP)");
  s.circle = parent->add_subcommand(
      "circle", "circle or arc about a centre, from where the tool is");
  s.circle->add_option("cx", m.a, "centre, mm")->required();
  s.circle->add_option("cy", m.b, "centre, mm")->required();
  s.circle->add_option("--radius", m.radius_mm,
                       "as specified: the tool must be on it, mm");
  s.circle->add_option("--start-angle", m.start_angle_rad,
                       "of the tool about the centre, rad (default 0)");
  CLI::Option* turns = s.circle->add_option(
      "--turns", m.turns, "full turns, negative clockwise (default 1)");
  s.circle
      ->add_option("--sweep", m.sweep_rad,
                   "signed sweep of an arc, rad (CCW positive)")
      ->excludes(turns);
  s.path = parent->add_subcommand(
      "path", "straight lines through waypoints, corners blended");
  s.path->add_option("points", m.path_mm, "X1 Y1 X2 Y2 ... mm")->required();
  s.path->add_option("--blend", m.blend_mm,
                     "corner blend, mm (0: sharp corners, stops there)");
  for (CLI::App* shape : {s.line, s.circle, s.path}) {
    shape->add_option("--frame", m.frame,
                      "work frame of the TCP coordinates (default: the "
                      "robot frame)");
  }
  for (CLI::App* shape : {s.joints, s.line, s.circle, s.path}) {
    shape->add_option("--speed", m.speed_mm_per_s, "tool speed limit, mm/s");
    shape->add_option("--joint-speed", m.joint_speed_rad_per_s,
                      "joint velocity limit, rad/s");
  }
  parent->require_subcommand(1);
  return s;
}

MotionCommands AddMotionCommands(CLI::App& app, MotionArgs& m) {
  MotionCommands c;
  c.enable = app.add_subcommand("enable", "power the drives (takes the lease)");
  c.disable = app.add_subcommand("disable", "category 1 stop, power off");
  c.reset_faults =
      app.add_subcommand("reset-faults", "clear latched faults (lease)");
  auto add_category = [&m](CLI::App* command) {
    command
        ->add_option("--category", m.category,
                     "0 power off, 1 stop then off, 2 stop (default)")
        ->check(CLI::Range(0, 2));
  };
  c.stop = app.add_subcommand("stop", "stop now (no lease)");
  add_category(c.stop);
  c.cancel = app.add_subcommand(
      "cancel", "stop one motion by id, and no other (no lease)");
  c.cancel->add_option("motion_id", m.motion_id)->required();
  add_category(c.cancel);
  c.motions = app.add_subcommand(
      "motions", "the motions the server remembers, newest first");
  c.watch = app.add_subcommand("watch", "live state, one line per message");
  c.watch->add_option("--interval-ms", m.interval_ms, "between messages")
      ->check(CLI::Range(1, 3600000));
  c.watch->add_option("--count", m.count, "stop after N messages (0: never)")
      ->check(CLI::NonNegativeNumber);
  c.watch->add_option("--frame", m.frame,
                      "also print the TCP in this work frame");
  c.record = app.add_subcommand("record", "execution record of a motion");
  c.record->add_option("motion_id", m.motion_id)->required();
  c.record->add_option("--csv", m.csv, "write the samples to this CSV file");
  c.move = app.add_subcommand("move", "move (takes the lease, waits)");
  c.move_shapes = AddShapes(c.move, m);
  for (CLI::App* shape : {c.move_shapes.joints, c.move_shapes.line,
                          c.move_shapes.circle, c.move_shapes.path}) {
    shape->add_flag("--preempt", m.preempt, "stop a running motion first");
  }
  for (CLI::App* shape :
       {c.move_shapes.line, c.move_shapes.circle, c.move_shapes.path}) {
    shape->add_option("--event", m.events,
                      "OUTPUT=VALUE@S: set a digital output when the path "
                      "passes arc length S mm, or @wpN: waypoint N (path); "
                      "repeatable, e.g. --event 0=1@12.5");
  }
  c.plan = app.add_subcommand("plan", "plan a move without moving");
  c.plan_shapes = AddShapes(c.plan, m);
  for (CLI::App* shape : {c.plan_shapes.joints, c.plan_shapes.line,
                          c.plan_shapes.circle, c.plan_shapes.path}) {
    shape->add_option("--csv", m.csv, "write the samples to this CSV file");
    shape->add_option("--from", m.from_rad, "plan from joints T1 T4, rad")
        ->expected(2);
    shape
        ->add_option("--sample-interval-ms", m.sample_interval_ms,
                     "spacing of the samples")
        ->check(CLI::PositiveNumber);
  }
  return c;
}

v1::MotionLimits Limits(const MotionArgs& m) {
  v1::MotionLimits limits;
  if (m.speed_mm_per_s) limits.set_tool_speed_mm_per_s(*m.speed_mm_per_s);
  if (m.joint_speed_rad_per_s) {
    limits.set_joint_velocity_rad_per_s(*m.joint_speed_rad_per_s);
  }
  return limits;
}

namespace {

/// "0=1@12.5" or "1=0@wp2" -> an OutputEvent. INVALID_ARGUMENT naming the
/// text and the form otherwise.
absl::StatusOr<v1::OutputEvent> ParseEvent(const std::string& text) {
  const auto bad = [&]() {
    return absl::InvalidArgumentError(
        absl::StrCat("--event \"", text,
                     "\" is not OUTPUT=VALUE@S (mm) or OUTPUT=VALUE@wpN"));
  };
  const size_t eq = text.find('='), at = text.find('@');
  if (eq == std::string::npos || at == std::string::npos || at < eq) {
    return bad();
  }
  v1::OutputEvent e;
  int output = 0;
  if (!absl::SimpleAtoi(text.substr(0, eq), &output)) return bad();
  const std::string value = text.substr(eq + 1, at - eq - 1);
  if (value != "0" && value != "1") return bad();
  e.set_output(output);
  e.set_value(value == "1");
  const std::string where = text.substr(at + 1);
  int waypoint = 0;
  double s_mm = 0.0;
  if (where.rfind("wp", 0) == 0 &&
      absl::SimpleAtoi(where.substr(2), &waypoint)) {
    e.set_waypoint(waypoint);
  } else if (absl::SimpleAtod(where, &s_mm)) {
    e.set_arc_length_mm(s_mm);
  } else {
    return bad();
  }
  return e;
}

/// Adds the --event options to a move's events.
absl::Status AddEvents(
    const MotionArgs& m,
    google::protobuf::RepeatedPtrField<v1::OutputEvent>* out) {
  for (const std::string& text : m.events) {
    absl::StatusOr<v1::OutputEvent> e = ParseEvent(text);
    if (!e.ok()) return e.status();
    *out->Add() = *e;
  }
  return absl::OkStatus();
}

}  // namespace

/// Calls `f` with the move the parsed shape command describes.
template <typename F>
int WithShape(const ShapeCommands& s, const MotionArgs& m, F&& f) {
  // The numbers are sent when given (with --point too: the server then
  // refuses the move, naming both).
  if (s.joints->parsed()) {
    v1::JointMove move = s.joints_target->count() != 0
                             ? dc::JointsTo(m.a, m.b)
                             : dc::JointsToPoint(m.point);
    move.set_taught_point(m.point);
    return f(move);
  }
  if (s.line->parsed()) {
    v1::LinearMove move = s.line_target->count() != 0
                              ? dc::LineTo(m.a, m.b)
                              : dc::LineToPoint(m.point);
    move.set_taught_point(m.point);
    move.set_frame(m.frame);
    if (absl::Status e = AddEvents(m, move.mutable_events()); !e.ok()) {
      return Fail(e);
    }
    return f(move);
  }
  if (s.circle->parsed()) {
    v1::ArcMove move = dc::Arc(m.a, m.b, m.sweep_rad.value_or(0.0));
    move.set_frame(m.frame);
    if (!m.sweep_rad) move.set_turns(m.turns.value_or(1.0));
    if (m.radius_mm) {  // a circle as specified (the Python move_circle)
      move.set_radius_mm(*m.radius_mm);
      move.set_start_angle_rad(m.start_angle_rad.value_or(0.0));
    } else if (m.start_angle_rad) {
      move.set_start_angle_rad(*m.start_angle_rad);
    }
    if (absl::Status e = AddEvents(m, move.mutable_events()); !e.ok()) {
      return Fail(e);
    }
    return f(move);
  }
  if (m.path_mm.size() % 2 != 0) {
    return Fail(absl::InvalidArgumentError(absl::StrCat(
        "path: waypoints are X Y pairs; got ", m.path_mm.size(), " numbers")));
  }
  std::vector<std::pair<double, double>> points;
  for (size_t i = 0; i + 1 < m.path_mm.size(); i += 2) {
    points.emplace_back(m.path_mm[i], m.path_mm[i + 1]);
  }
  v1::PathMove move = dc::PathThrough(points, m.blend_mm);
  move.set_frame(m.frame);
  if (absl::Status e = AddEvents(m, move.mutable_events()); !e.ok()) {
    return Fail(e);
  }
  return f(move);
}

double Seconds(const google::protobuf::Duration& d) {
  return static_cast<double>(d.seconds()) + d.nanos() * 1e-9;
}

double SecondsBetween(const google::protobuf::Timestamp& from,
                      const google::protobuf::Timestamp& to) {
  return static_cast<double>(to.seconds() - from.seconds()) +
         (to.nanos() - from.nanos()) * 1e-9;
}

void PrintMotion(const v1::MotionStatus& s) {
  absl::PrintF("motion %d (%s): %s (%s)\n", s.motion_id(), s.kind(),
               dc::ShortName(s.outcome()), s.end_reason());
  const std::string duration =
      s.has_start_time() && s.has_end_time()
          ? absl::StrFormat("%.3f s",
                            SecondsBetween(s.start_time(), s.end_time()))
          : std::string("-");
  absl::PrintF("duration %s (planned %.3f s), max following error %.3g rad\n",
               duration, Seconds(s.planned_duration()),
               s.max_following_error_rad());
  if (s.fault_word() != 0) absl::PrintF("fault word 0x%x\n", s.fault_word());
  for (const v1::OutputEventStatus& e : s.output_events()) {
    absl::PrintF("output %d -> %d at s = %.3f mm: %s\n", e.output(),
                 e.value() ? 1 : 0, e.arc_length_mm(),
                 e.has_fire_offset()
                     ? absl::StrFormat("fired at %.1f ms",
                                       Seconds(e.fire_offset()) * 1e3)
                     : std::string("not fired"));
  }
}

double Ms(const google::protobuf::Duration& d) {
  return static_cast<double>(d.seconds()) * 1e3 + d.nanos() * 1e-6;
}

/// The TCP, when it says more than `tool`: in a work frame, or with a tool
/// offset.
std::string TcpText(const v1::RobotState& s) {
  if (!s.has_tcp()) return "";
  if (s.tcp_frame().empty() && s.tcp().x_mm() == s.tool().x_mm() &&
      s.tcp().y_mm() == s.tool().y_mm()) {
    return "";
  }
  return absl::StrFormat(
      " tcp=(%.3f, %.3f) mm%s", s.tcp().x_mm(), s.tcp().y_mm(),
      s.tcp_frame().empty() ? "" : absl::StrCat(" in ", s.tcp_frame()));
}

// The speed override when not 100 % (and where a running motion's scale
// has got to), and a running jog with the edge it is held at.
std::string OperatingText(const v1::RobotState& s) {
  std::string text;
  if (s.speed_override_percent() != 100.0 ||
      s.effective_speed_override_percent() != 100.0) {
    text = absl::StrFormat(" override=%g%%", s.speed_override_percent());
    if (s.effective_speed_override_percent() != s.speed_override_percent()) {
      absl::StrAppendFormat(&text, " (at %.1f%%)",
                            s.effective_speed_override_percent());
    }
  }
  if (s.active_jog_id() != 0) {
    absl::StrAppend(&text, " jog=", s.active_jog_id());
    if (!s.jog_limit().empty()) {
      absl::StrAppend(&text, " held at \"", s.jog_limit(), "\"");
    }
  }
  return text;
}

void PrintState(const v1::RobotState& s) {
  const absl::Time time = absl::FromUnixSeconds(s.time().seconds()) +
                          absl::Nanoseconds(s.time().nanos());
  std::string fault = s.fault();
  if (s.fault_word() != 0) {  // the backend's words ("none" when 0)
    fault = fault.empty() ? s.fault_word_text()
                          : absl::StrCat(fault, "; ", s.fault_word_text());
  }
  absl::PrintF(
      "%s %s theta=(%.6f, %.6f) rad tool=(%.3f, %.3f) mm%s%s motion=%s "
      "fault=%s lease=%s%s\n",
      absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", time, absl::UTCTimeZone()),
      dc::ShortName(s.controller_state()), s.measured_joints().theta1_rad(),
      s.measured_joints().theta4_rad(), s.tool().x_mm(), s.tool().y_mm(),
      TcpText(s),
      // Lost feedback: the last good values, not the present ones.
      s.feedback_valid() ? "" : " (last good feedback)",
      s.active_motion_id() == 0 ? std::string("-")
                                : absl::StrCat(s.active_motion_id()),
      fault.empty() ? "-" : absl::StrCat("\"", fault, "\""),
      s.lease_holder().empty() ? "-"
                               : absl::StrCat("\"", s.lease_holder(), "\""),
      OperatingText(s));
  if (s.has_bus()) {
    // The field bus (modbus backend): errors, cycle time, drive codes.
    const v1::BusDiagnostics& b = s.bus();
    absl::PrintF(
        "  bus: %d cycles, %d timeouts, %d exceptions, %d crc, %d other, %d "
        "reconnects; cycle %.2f ms mean, %.2f ms max; drive errors "
        "0x%04x 0x%04x%s\n",
        b.cycles(), b.timeouts(), b.exceptions(), b.crc_errors(),
        b.other_errors(), b.reconnects(), Ms(b.cycle_time_mean()),
        Ms(b.cycle_time_max()),
        b.drive_error_codes_size() > 0 ? b.drive_error_codes(0) : 0u,
        b.drive_error_codes_size() > 1 ? b.drive_error_codes(1) : 0u,
        b.last_error().empty() ? "" : absl::StrCat("; last: ", b.last_error()));
  }
  std::fflush(stdout);
}

/// enable / reset-faults: under the lease, which is released after (the
/// robot is idle then, so releasing stops nothing).
int PowerCommand(Client& client, const MotionArgs& m, bool reset) {
  absl::StatusOr<std::unique_ptr<dc::Lease>> lease = client.TakeLease(m.holder);
  if (!lease.ok()) return Fail(lease.status());
  absl::StatusOr<v1::RobotState> state =
      reset ? client.ResetFaults() : client.Enable();
  (*lease)->Release();
  if (!state.ok()) return Fail(state.status());
  if (g_json) {
    PrintJson(*state);
  } else {
    PrintState(*state);
  }
  return 0;
}

template <typename Move>
int RunMove(Client& client, const Move& move, const MotionArgs& m) {
  absl::StatusOr<std::unique_ptr<dc::Lease>> lease = client.TakeLease(m.holder);
  if (!lease.ok()) return Fail(lease.status());
  OnInterrupt stop_on_interrupt([&client] {
    std::fprintf(stderr, "d2ctl: interrupted: stopping (category 2)\n");
    absl::StatusOr<v1::StopResponse> stopped = client.Stop(2);
    if (!stopped.ok()) (void)Fail(stopped.status());
  });
  dc::MoveOptions options;
  options.limits = Limits(m);
  options.preempt = m.preempt;
  options.wait = false;
  absl::StatusOr<v1::MotionStatus> started = client.Move(move, options);
  if (!started.ok()) return Fail(started.status());
  // Ctrl-C before the motion started stopped nothing: stop it now.
  if (stop_on_interrupt.interrupted()) (void)client.Stop(2);
  if (!g_json) {
    absl::PrintF("motion %d (%s) started, planned %.3f s\n",
                 started->motion_id(), started->kind(),
                 Seconds(started->planned_duration()));
    std::fflush(stdout);
  }
  // The motion's time plus the call timeout; when that passes, releasing
  // the lease below stops the motion.
  absl::StatusOr<v1::MotionStatus> ended = client.Wait(
      started->motion_id(),
      absl::Seconds(Seconds(started->planned_duration())) + m.timeout,
      /*check=*/false);
  if (absl::Status beat = (*lease)->heartbeat_status(); !beat.ok()) {
    std::fprintf(stderr, "d2ctl: lease heartbeat stopped: %s\n",
                 beat.ToString().c_str());
  }
  if (!ended.ok()) return Fail(ended.status());
  if (g_json) {
    PrintJson(*ended);
  } else {
    PrintMotion(*ended);
  }
  const absl::Status outcome = dc::OutcomeStatus(*ended);
  return outcome.ok() ? 0 : Fail(outcome);
}

template <typename Move>
int RunPlan(Client& client, const Move& move, const MotionArgs& m,
            const char* length_unit) {
  dc::PlanOptions options;
  options.limits = Limits(m);
  if (!m.from_rad.empty()) {
    v1::JointAngles from;
    from.set_theta1_rad(m.from_rad[0]);
    from.set_theta4_rad(m.from_rad[1]);
    options.start = from;
  }
  // Samples only when they are wanted.
  options.sample_interval = m.csv.empty() && !g_json
                                ? absl::ZeroDuration()
                                : absl::Milliseconds(m.sample_interval_ms);
  absl::StatusOr<v1::PlanMotionResponse> plan = client.Plan(move, options);
  if (!plan.ok()) return Fail(plan.status());
  if (!m.csv.empty()) {
    if (absl::Status s = dc::WritePlanCsv(*plan, m.csv); !s.ok()) {
      return Fail(s);
    }
  }
  if (g_json) {
    PrintJson(*plan);
    return 0;
  }
  const v1::PlanMotionResponse& p = *plan;
  absl::PrintF("duration %.3f s, length %.4f %s\n", Seconds(p.duration()),
               p.length(), length_unit);
  absl::PrintF(
      "peak joint velocity (%.4f, %.4f) rad/s, acceleration (%.3f, %.3f) "
      "rad/s^2\n",
      p.peak_joint_velocity().theta1_rad_per_s(),
      p.peak_joint_velocity().theta4_rad_per_s(),
      p.peak_joint_acceleration().theta1_rad_per_s2(),
      p.peak_joint_acceleration().theta4_rad_per_s2());
  absl::PrintF("peak tool speed %.3f mm/s, acceleration %.3f mm/s^2\n",
               p.peak_tool_speed_mm_per_s(),
               p.peak_tool_acceleration_mm_per_s2());
  absl::PrintF("smallest singularity margins: type1 %.4f rad, type2 %.4f rad\n",
               p.min_type1_margin_rad(), p.min_type2_margin_rad());
  std::string binding;
  for (const std::string& limit : p.binding_limits()) {
    absl::StrAppend(&binding, binding.empty() ? "" : ", ", limit);
  }
  absl::PrintF("binding limits: %s\n", binding.empty() ? "-" : binding);
  if (!m.csv.empty()) {
    absl::PrintF("samples: %d -> %s\n", p.samples_size(), m.csv);
  }
  return 0;
}

int Watch(Client& client, const MotionArgs& m) {
  v1::StreamStateRequest request;
  request.mutable_interval()->set_nanos(
      static_cast<int32_t>(m.interval_ms % 1000) * 1'000'000);
  request.mutable_interval()->set_seconds(m.interval_ms / 1000);
  request.set_frame(m.frame);
  std::unique_ptr<dc::StateStream> stream = client.StreamState(request);
  OnInterrupt cancel_on_interrupt([&stream] { stream->Cancel(); });
  v1::RobotState state;
  int n = 0;
  while ((m.count == 0 || n < m.count) && stream->Read(&state)) {
    ++n;
    if (g_json) {
      PrintJsonLine(state);
    } else {
      PrintState(state);
    }
  }
  if (m.count != 0 && n == m.count) {
    stream->Cancel();
    while (stream->Read(&state)) {
    }
  }
  const absl::Status s = stream->Finish();
  return s.ok() ? 0 : Fail(s);
}

int Record(Client& client, const MotionArgs& m) {
  absl::StatusOr<v1::GetExecutionRecordResponse> record =
      client.Record(m.motion_id);
  if (!record.ok()) return Fail(record.status());
  if (!m.csv.empty()) {
    if (absl::Status s = dc::WriteRecordCsv(*record, m.csv); !s.ok()) {
      return Fail(s);
    }
  }
  if (g_json) {
    PrintJson(*record);
    return 0;
  }
  const v1::MotionStatus& s = record->motion();
  absl::PrintF("motion %d (%s): %s (%s)\n", s.motion_id(), s.kind(),
               dc::ShortName(s.outcome()), s.end_reason());
  absl::PrintF("%d samples every %.3f ms%s%s\n", record->samples_size(),
               Seconds(record->sample_period()) * 1e3,
               record->truncated() ? " (truncated: the record filled up)" : "",
               m.csv.empty() ? "" : absl::StrCat(" -> ", m.csv));
  absl::PrintF("max planned-vs-measured position error %.4f mm\n",
               dc::MaxPositionErrorMm(*record));
  return 0;
}

/// The exit status of the motion command that was parsed, or nullopt.
std::optional<int> RunMotionCommand(Client& client, const MotionCommands& c,
                                    const MotionArgs& m) {
  if (c.enable->parsed()) return PowerCommand(client, m, /*reset=*/false);
  if (c.reset_faults->parsed()) return PowerCommand(client, m, true);
  if (c.disable->parsed()) {
    if (absl::Status s = client.Disable(); !s.ok()) return Fail(s);
    if (g_json) {
      PrintJson(v1::DisableResponse{});
    } else {
      std::printf("disabled\n");
    }
    return 0;
  }
  if (c.stop->parsed()) {
    absl::StatusOr<v1::StopResponse> r = client.Stop(m.category);
    return Show(r, [&m](const v1::StopResponse& s) {
      absl::PrintF("stop (category %d) requested at cycle %d\n", m.category,
                   s.request_cycle());
      return 0;
    });
  }
  if (c.cancel->parsed()) {
    v1::CancelMotionRequest request;
    request.set_motion_id(m.motion_id);
    absl::StatusOr<v1::StopCategory> category = StopCategoryOf(m.category);
    if (!category.ok()) return Fail(category.status());
    request.set_category(*category);
    absl::StatusOr<v1::CancelMotionResponse> r = client.CancelMotion(request);
    return Show(r, [](const v1::CancelMotionResponse& answer) {
      absl::PrintF(answer.cancelled()
                       ? "motion %d cancelled at cycle %d\n"
                       : "motion %d had already ended (%s): nothing done\n",
                   answer.motion().motion_id(),
                   answer.cancelled()
                       ? absl::StrCat(answer.request_cycle())
                       : v1::MotionOutcome_Name(answer.motion().outcome()));
      return 0;
    });
  }
  if (c.motions->parsed()) {
    v1::ListMotionsResponse all;
    v1::ListMotionsRequest request;
    request.set_page_size(100);
    do {
      absl::StatusOr<v1::ListMotionsResponse> page =
          client.ListMotions(request);
      if (!page.ok()) return Fail(page.status());
      for (const v1::MotionStatus& s : page->motions()) *all.add_motions() = s;
      request.set_page_token(page->next_page_token());
    } while (!request.page_token().empty());
    if (g_json) {
      PrintJson(all);
      return 0;
    }
    for (const v1::MotionStatus& s : all.motions()) {
      absl::PrintF("%6d %-7s %-26s %5.1f %% %s\n", s.motion_id(), s.kind(),
                   v1::MotionOutcome_Name(s.outcome()),
                   100.0 * s.progress().fraction(), s.end_reason());
    }
    return 0;
  }
  if (c.watch->parsed()) return Watch(client, m);
  if (c.record->parsed()) return Record(client, m);
  if (c.move->parsed()) {
    return WithShape(c.move_shapes, m, [&](const auto& move) {
      return RunMove(client, move, m);
    });
  }
  if (c.plan->parsed()) {
    const char* unit =
        c.plan_shapes.joints->parsed() ? "rad (largest joint travel)" : "mm";
    return WithShape(c.plan_shapes, m, [&](const auto& move) {
      return RunPlan(client, move, m, unit);
    });
  }
  return std::nullopt;
}

}  // namespace d2delta::client::cli
