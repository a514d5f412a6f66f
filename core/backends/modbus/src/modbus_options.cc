// ModbusBackendOptions::Validate: every rule names its field.

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/modbus/modbus_backend.h"
#include "d2delta/util/error_info.h"

namespace d2delta::modbus {
namespace {

using util::kReasonInvalidValue;
using util::WithErrorInfo;

std::string Num(double v) { return absl::StrFormat("%.6g", v); }

absl::Status Invalid(const std::string& field, const std::string& message) {
  return util::WithErrorInfo(absl::InvalidArgumentError(message),
                             util::kReasonInvalidValue, field);
}

absl::Status IntIn(const std::string& field, int64_t value, int64_t lo,
                   int64_t hi) {
  if (value >= lo && value <= hi) return absl::OkStatus();
  return Invalid(field, absl::StrCat(field, " = ", value, " must be in [", lo,
                                     ", ", hi, "]"));
}

absl::Status PositiveNs(const std::string& field, int64_t value) {
  if (value > 0) return absl::OkStatus();
  return Invalid(field, absl::StrCat(field, " = ", value, " must be > 0"));
}

absl::Status PositiveFinite(const std::string& field, double value) {
  if (std::isfinite(value) && value > 0.0) return absl::OkStatus();
  return Invalid(
      field, absl::StrCat(field, " = ", Num(value), " must be finite and > 0"));
}

/// `status` (from a nested Validate) with its message and field prefixed.
absl::Status Prefixed(const std::string& prefix, const absl::Status& status) {
  if (status.ok()) return status;
  const std::string field = util::ErrorField(status);
  const std::string reason = util::ErrorReason(status);
  return util::WithErrorInfo(
      absl::Status(status.code(), absl::StrCat(prefix, status.message())),
      reason.empty() ? util::kReasonInvalidValue : reason,
      field.empty() ? "" : prefix + field);
}

absl::Status ValidateDrive(const std::string& name, const DriveOptions& d,
                           Transport transport) {
  if (transport == Transport::kTcp) {
    if (d.host.empty()) {
      return Invalid(name + ".host",
                     name + ".host must not be empty (Modbus TCP)");
    }
    if (absl::Status s = IntIn(name + ".port", d.port, 1, 65535); !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = IntIn(name + ".unit_id", d.unit_id, 1, 247); !s.ok()) {
    return s;
  }
  if (d.referencing == Referencing::kHoming) {
    // An i8 object.
    if (absl::Status s =
            IntIn(name + ".homing_method", d.homing_method, -128, 127);
        !s.ok()) {
      return s;
    }
  }
  return Prefixed(name + ".scaling.", d.scaling.Validate());
}

}  // namespace

absl::Status ModbusBackendOptions::Validate() const {
  if (transport == Transport::kRtu) {
    if (serial_device.empty()) {
      return Invalid("serial_device",
                     "serial_device must not be empty (Modbus RTU)");
    }
    if (absl::Status s = IntIn("baud", baud, 1, 10'000'000); !s.ok()) return s;
    if (parity != 'N' && parity != 'E' && parity != 'O') {
      return Invalid("parity",
                     absl::StrCat("parity = '", std::string(1, parity),
                                  "' must be 'N', 'E' or 'O'"));
    }
    if (absl::Status s = IntIn("data_bits", data_bits, 5, 8); !s.ok()) {
      return s;
    }
    if (absl::Status s = IntIn("stop_bits", stop_bits, 1, 2); !s.ok()) {
      return s;
    }
  }
  if (absl::Status s = ValidateDrive("theta1", theta1, transport); !s.ok()) {
    return s;
  }
  if (absl::Status s = ValidateDrive("theta4", theta4, transport); !s.ok()) {
    return s;
  }
  if (transport == Transport::kRtu && theta1.unit_id == theta4.unit_id) {
    return Invalid("theta4.unit_id",
                   absl::StrCat("theta4.unit_id = ", theta4.unit_id,
                                " must differ from theta1.unit_id on one RTU "
                                "line"));
  }
  if (transport == Transport::kTcp && theta1.host == theta4.host &&
      theta1.port == theta4.port && theta1.unit_id == theta4.unit_id) {
    return Invalid(
        "theta4.unit_id",
        absl::StrCat("theta4 is the same drive as theta1 (", theta4.host, ":",
                     theta4.port, ", unit ", theta4.unit_id, ")"));
  }
  if (absl::Status s = registers.Validate(); !s.ok()) return s;
  if (!std::isfinite(bus_cycle_hz) || !(bus_cycle_hz > 0.0) ||
      bus_cycle_hz > 1000.0) {
    return Invalid("bus_cycle_hz",
                   absl::StrCat("bus_cycle_hz = ", Num(bus_cycle_hz),
                                " must be in (0, 1000]"));
  }
  for (const auto& [field, value] :
       {std::pair<const char*, int64_t>{"response_timeout_ns",
                                        response_timeout_ns},
        {"stale_feedback_ns", stale_feedback_ns},
        {"enable_timeout_ns", enable_timeout_ns},
        {"homing_timeout_ns", homing_timeout_ns}}) {
    if (absl::Status s = PositiveNs(field, value); !s.ok()) return s;
  }
  const double period_ns = 1e9 / bus_cycle_hz;
  if (static_cast<double>(stale_feedback_ns) < 2.0 * period_ns) {
    return Invalid(
        "stale_feedback_ns",
        absl::StrCat("stale_feedback_ns = ", stale_feedback_ns,
                     " must be at least two bus cycles (",
                     Num(2.0 * period_ns * 1e-6),
                     " ms at bus_cycle_hz = ", Num(bus_cycle_hz), ")"));
  }
  if (absl::Status s = IntIn("watchdog_ms", watchdog_ms, 0, 65535); !s.ok()) {
    return s;
  }
  if (watchdog_ms != 0 &&
      static_cast<double>(watchdog_ms) * 1e6 < 2.0 * period_ns) {
    return Invalid(
        "watchdog_ms",
        absl::StrCat("watchdog_ms = ", watchdog_ms,
                     " must be 0 (off) or at least two bus cycles (",
                     Num(2.0 * period_ns * 1e-6),
                     " ms at bus_cycle_hz = ", Num(bus_cycle_hz), ")"));
  }
  if (absl::Status s =
          PositiveFinite("max_velocity_rad_per_s", max_velocity_rad_per_s);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = PositiveFinite("max_acceleration_rad_per_s2",
                                      max_acceleration_rad_per_s2);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          IntIn("digital_outputs.drive", digital_outputs.drive, 0, 1);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          IntIn("digital_outputs.count", digital_outputs.count, 0, 32);
      !s.ok()) {
    return s;
  }
  if (digital_outputs.count > 0 && registers.digital_outputs < 0) {
    return Invalid("registers.digital_outputs",
                   "registers.digital_outputs = -1: digital_outputs.count > 0 "
                   "needs the drive's digital outputs register");
  }
  if (emergency_stop_input.has_value()) {
    const EmergencyStopInput& e = *emergency_stop_input;
    if (absl::Status s = IntIn("emergency_stop_input.drive", e.drive, 0, 1);
        !s.ok()) {
      return s;
    }
    if (absl::Status s = IntIn("emergency_stop_input.bit", e.bit, 0, 31);
        !s.ok()) {
      return s;
    }
    if (registers.digital_inputs < 0) {
      return Invalid("registers.digital_inputs",
                     "registers.digital_inputs = -1: an emergency_stop_input "
                     "needs the drive's digital inputs register");
    }
  }
  return absl::OkStatus();
}

}  // namespace d2delta::modbus
