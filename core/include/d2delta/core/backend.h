#ifndef D2DELTA_CORE_BACKEND_H_
#define D2DELTA_CORE_BACKEND_H_

/// @file
/// The one interface every hardware backend implements (the simulated robot,
/// servo drives over Modbus, ...). Angles are joint coordinates (the
/// backend's scaling and drive zero applied; calibrated offsets are the
/// kinematics'). Every method is thread-safe. ReadState, WriteSetpoint and
/// Disable are the control loop's: they never block for long, never
/// allocate, and report problems as bare codes (the fault word says more):
/// UNAVAILABLE (bus/communication, encoder dropout), FAILED_PRECONDITION
/// (not open, not enabled, faulted, emergency stop), INVALID_ARGUMENT (bad
/// setpoint). The others (Open, Enable, ResetFaults, ...) are called from
/// service threads and return full messages.

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

struct JointLimits;  // geometry.h

/// Bits of JointState::fault_word.
enum FaultBit : uint32_t {
  kFaultDriveTheta1 = 1u << 0,     ///< Drive of joint 1 reports a fault.
  kFaultDriveTheta4 = 1u << 1,     ///< Drive of joint 4 reports a fault.
  kFaultEncoderDropout = 1u << 2,  ///< Position feedback lost.
  kFaultCommTimeout = 1u << 3,     ///< No communication with the drives.
  kFaultEmergencyStop = 1u << 4,   ///< Emergency-stop input active.
};

/// "drive theta1, encoder dropout" for a fault word; "none" for 0.
std::string FaultWordToString(uint32_t fault_word);

/// What the backend measured, with the time it was measured.
struct JointState {
  JointAngles position;
  JointRates velocity;
  int64_t timestamp_ns = 0;
  uint32_t fault_word = 0;
  bool enabled = false;
};

/// A position setpoint with velocity feed-forward.
struct JointSetpoint {
  JointAngles position;
  JointRates velocity_feedforward;
};

/// What a backend can do.
struct BackendCapabilities {
  double max_cycle_hz = 1000.0;              ///< Fastest useful setpoint rate.
  double max_velocity_rad_per_s = 0.0;       ///< Per joint (drive limit).
  double max_acceleration_rad_per_s2 = 0.0;  ///< Per joint (torque limit).
  int digital_outputs = 0;
};

/// Figures of a backend's field bus (optional capability: a backend with a
/// bus returns them from Backend::diagnostics()).
struct BusDiagnostics {
  uint64_t cycles = 0;
  uint64_t timeouts = 0;
  uint64_t exceptions = 0;    ///< Protocol exception responses.
  uint64_t crc_errors = 0;    ///< Serial lines.
  uint64_t other_errors = 0;  ///< Connection lost, ...
  uint64_t reconnects = 0;
  double cycle_time_mean_s = 0.0;  ///< Of the bus I/O thread's cycles.
  double cycle_time_max_s = 0.0;
  std::string last_error;  ///< "theta4 read position_actual (0x6064): ..."
  uint16_t drive_error_code[2] = {0, 0};  ///< The drives' own error codes.
};

/// Optional capability of a backend that has a field bus.
class BusDiagnosticsSource {
 public:
  virtual ~BusDiagnosticsSource() = default;
  /// A consistent snapshot; thread-safe.
  virtual BusDiagnostics ReadBusDiagnostics() const = 0;
};

/// Faults a simulating backend can be told to show (the debug service's
/// InjectFault, tests).
enum class InjectedFault {
  kDriveTheta1,     ///< Latched until ResetFaults.
  kDriveTheta4,     ///< Latched until ResetFaults.
  kEncoderDropout,  ///< Active until cleared; latched bit until reset.
  kCommTimeout,     ///< Active until cleared; drives stop by themselves.
  kEmergencyStop,   ///< The emergency-stop input, until cleared.
};

/// Optional capability of a backend that can simulate faults.
class FaultInjector {
 public:
  virtual ~FaultInjector() = default;
  /// Starts (`active`) or ends `fault`; thread-safe.
  virtual void SetFault(InjectedFault fault, bool active) = 0;
};

/// What a backend that checks every setpoint like a careful drive has seen
/// (optional capability; the RPC fuzzer asserts `violations` stays 0).
struct SetpointAudit {
  uint64_t checked = 0;  ///< Setpoints received, violations included.
  uint64_t moving = 0;   ///< Of them, with a velocity feed-forward.
  uint64_t violations = 0;
  std::string first_violation;  ///< Described; "" if none.
};

/// Optional capability of a backend that audits setpoints.
class SetpointAuditor {
 public:
  virtual ~SetpointAuditor() = default;
  /// Positions outside `limits` (+1e-6 rad) count as violations from now.
  virtual void SetPositionLimits(const JointLimits& limits) = 0;
  virtual SetpointAudit setpoint_audit() const = 0;
};

class Backend {
 public:
  virtual ~Backend() = default;

  /// Human-readable name ("sim", "modbus").
  virtual std::string name() const = 0;
  virtual BackendCapabilities capabilities() const = 0;

  /// Connects to the hardware. Idempotent.
  virtual absl::Status Open() = 0;
  virtual void Close() = 0;

  /// Powers the drives (position held where it is). FAILED_PRECONDITION while
  /// a fault or the emergency stop is active.
  virtual absl::Status Enable() = 0;
  /// Removes power; the joints coast. Always succeeds.
  virtual void Disable() = 0;
  /// The drives' own quick stop: each joint brakes to rest on the drive's
  /// quick-stop ramp (whatever the setpoints say from now on), then power
  /// is removed; IEC 60204-1 stop category 1 done by the drives. For the
  /// emergency stop and for stops the controller cannot brake on the path
  /// itself. While it brakes, JointState::enabled is false and setpoints
  /// are refused. Enable ends it; Disable turns it into a coast. Always
  /// succeeds, never blocks, no allocation. The default (a backend without
  /// a drive-side ramp) is Disable().
  virtual void QuickStop() { Disable(); }

  /// Fills `state` with the latest feedback. UNAVAILABLE when there is none
  /// to trust (never stale data presented as fresh); only
  /// `state->fault_word` is then set (it says why), the rest is
  /// unspecified. No allocation.
  virtual absl::StatusCode ReadState(JointState* state) = 0;
  /// Sends a setpoint. INVALID_ARGUMENT for a non-finite value;
  /// FAILED_PRECONDITION when disabled or faulted; UNAVAILABLE on a bus
  /// failure. No allocation.
  virtual absl::StatusCode WriteSetpoint(const JointSetpoint& setpoint) = 0;

  /// Clears latched faults whose cause is gone. FAILED_PRECONDITION if one
  /// persists (the message says which).
  virtual absl::Status ResetFaults() = 0;

  /// Whether the joints' zero is known (homed); motion needs it.
  virtual bool referenced() const = 0;
  /// Whether the emergency-stop input is active.
  virtual bool emergency_stop_active() const = 0;

  /// Sets digital output `index` (0-based). INVALID_ARGUMENT for an index
  /// outside [0, capabilities().digital_outputs).
  virtual absl::Status SetDigitalOutput(int index, bool value) = 0;

  /// Optional capabilities: null when the backend has none. The pointer is
  /// the backend itself (or a part of it) and lives as long as it. The
  /// server reaches backends only through these, never by their type.
  virtual const BusDiagnosticsSource* diagnostics() const { return nullptr; }
  virtual FaultInjector* fault_injector() { return nullptr; }
  virtual SetpointAuditor* setpoint_auditor() { return nullptr; }
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_BACKEND_H_
