#include "server_metrics.h"

#include <cctype>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/controller.h"
#include "version.h"

namespace d2delta::server::internal {
namespace {

void Family(std::string* out, absl::string_view name, absl::string_view type,
            absl::string_view help) {
  absl::StrAppend(out, "# HELP ", name, " ", help, "\n# TYPE ", name, " ", type,
                  "\n");
}

template <typename T>
void Sample(std::string* out, absl::string_view name, absl::string_view labels,
            T value) {
  absl::StrAppend(out, name, labels.empty() ? "" : "{", labels,
                  labels.empty() ? "" : "}", " ", value, "\n");
}

// "following error" -> "following_error": label values stay simple.
std::string Snake(absl::string_view text) {
  std::string out;
  for (char c : text) {
    out.push_back(std::isalnum(static_cast<unsigned char>(c))
                      ? static_cast<char>(std::tolower(c))
                      : '_');
  }
  return out;
}

constexpr core::ControllerFault kFaults[] = {
    core::ControllerFault::kBackendFault,
    core::ControllerFault::kFeedbackLost,
    core::ControllerFault::kWriteFailed,
    core::ControllerFault::kDrivesDropped,
    core::ControllerFault::kFollowingError,
    core::ControllerFault::kEmergencyStop,
    core::ControllerFault::kTrajectoryFailed};

constexpr core::ControllerState kStates[] = {
    core::ControllerState::kDisabled, core::ControllerState::kIdle,
    core::ControllerState::kMoving, core::ControllerState::kStopping,
    core::ControllerState::kFault};

}  // namespace

std::string RenderMetrics(const MetricsSources& s) {
  std::string out;
  Family(&out, "d2delta_build_info", "gauge", "The server's build.");
  Sample(&out, "d2delta_build_info",
         absl::StrCat("version=\"", kVersion, "\",commit=\"", kGitCommit,
                      "\",build_type=\"", kBuildType, "\""),
         1);
  if (s.rpc != nullptr) s.rpc->AppendExposition(&out);

  core::Controller& c = s.motion->controller();
  const core::LoopTiming t = c.loop_timing();
  Family(&out, "d2delta_control_loop_cycles_total", "counter",
         "Control cycles run.");
  Sample(&out, "d2delta_control_loop_cycles_total", "", t.cycles);
  Family(&out, "d2delta_control_loop_late_cycles_total", "counter",
         "Cycles that woke more than one period late (missed cycles).");
  Sample(&out, "d2delta_control_loop_late_cycles_total", "", t.late_cycles);
  Family(&out, "d2delta_control_loop_lateness_seconds", "gauge",
         "Wake-up lateness of the control loop since start: median, 99th "
         "percentile and maximum.");
  Sample(&out, "d2delta_control_loop_lateness_seconds", "quantile=\"0.5\"",
         absl::StrFormat("%.9g", t.p50_lateness_us * 1e-6));
  Sample(&out, "d2delta_control_loop_lateness_seconds", "quantile=\"0.99\"",
         absl::StrFormat("%.9g", t.p99_lateness_us * 1e-6));
  Sample(&out, "d2delta_control_loop_lateness_seconds", "quantile=\"1\"",
         absl::StrFormat("%.9g", t.max_lateness_us * 1e-6));
  Family(&out, "d2delta_control_loop_realtime", "gauge",
         "1 when the control loop runs under SCHED_FIFO.");
  Sample(&out, "d2delta_control_loop_realtime", "", c.realtime() ? 1 : 0);

  const core::ControllerSnapshot snap = c.Snapshot();
  Family(&out, "d2delta_controller_state", "gauge",
         "1 for the controller's current state.");
  for (core::ControllerState st : kStates) {
    Sample(&out, "d2delta_controller_state",
           absl::StrCat("state=\"", core::ToString(st), "\""),
           snap.state == st ? 1 : 0);
  }
  Family(&out, "d2delta_faults_total", "counter",
         "Entries into FAULT, by cause.");
  for (core::ControllerFault f : kFaults) {
    Sample(&out, "d2delta_faults_total",
           absl::StrCat("cause=\"", Snake(core::ToString(f)), "\""),
           c.fault_count(f));
  }
  Family(&out, "d2delta_speed_override_ratio", "gauge",
         "The speed override as set (1 = 100 %).");
  Sample(&out, "d2delta_speed_override_ratio", "",
         absl::StrFormat("%.6g", c.speed_override()));

  Family(&out, "d2delta_lease_changes_total", "counter",
         "Leases acquired plus leases released.");
  Sample(&out, "d2delta_lease_changes_total", "",
         s.motion->leases().generation());
  Family(&out, "d2delta_lease_held", "gauge", "1 while a lease is live.");
  Sample(&out, "d2delta_lease_held", "",
         s.motion->leases().Current().has_value() ? 1 : 0);

  if (const core::BusDiagnosticsSource* source =
          s.motion->backend().diagnostics();
      source != nullptr) {
    const core::BusDiagnostics bus = source->ReadBusDiagnostics();
    Family(&out, "d2delta_bus_cycles_total", "counter",
           "Bus I/O cycles of the backend's field bus.");
    Sample(&out, "d2delta_bus_cycles_total", "", bus.cycles);
    Family(&out, "d2delta_bus_errors_total", "counter",
           "Bus errors of the backend's field bus, by kind.");
    Sample(&out, "d2delta_bus_errors_total", "kind=\"timeout\"", bus.timeouts);
    Sample(&out, "d2delta_bus_errors_total", "kind=\"exception\"",
           bus.exceptions);
    Sample(&out, "d2delta_bus_errors_total", "kind=\"crc\"", bus.crc_errors);
    Sample(&out, "d2delta_bus_errors_total", "kind=\"other\"",
           bus.other_errors);
    Family(&out, "d2delta_bus_reconnects_total", "counter",
           "Reconnections of the field-bus link.");
    Sample(&out, "d2delta_bus_reconnects_total", "", bus.reconnects);
  }
  if (s.streams != nullptr) {
    Family(&out, "d2delta_streams_open", "gauge", "Streaming calls open now.");
    Sample(&out, "d2delta_streams_open", "", s.streams->open());
  }
  if (s.audit != nullptr) {
    Family(&out, "d2delta_audit_lines_total", "counter",
           "Lines written to the audit trail.");
    Sample(&out, "d2delta_audit_lines_total", "", s.audit->lines_written());
    Family(&out, "d2delta_audit_write_errors_total", "counter",
           "Audit lines that could not be written.");
    Sample(&out, "d2delta_audit_write_errors_total", "",
           s.audit->write_errors());
  }
  return out;
}

}  // namespace d2delta::server::internal
