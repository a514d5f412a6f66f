#ifndef D2DELTA_MODBUS_MODBUS_BACKEND_H_
#define D2DELTA_MODBUS_MODBUS_BACKEND_H_

/// @file
/// The real-hardware backend: two servo drives (theta1, theta4) with CiA 402
/// semantics over Modbus TCP or RTU (libmodbus). Its own I/O thread runs
/// the bus at `bus_cycle_hz` (far below the 1 kHz control loop on most
/// buses): it sends the latest setpoint (latest wins) and reads the
/// feedback; the control loop's ReadState/WriteSetpoint only exchange data
/// with that thread under a short lock. docs/backends.md.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/modbus/register_map.h"

namespace d2delta::modbus {

enum class Transport {
  kTcp,  ///< Modbus TCP: one connection per drive (host:port, unit id).
  kRtu,  ///< Modbus RTU: both drives on one serial line (unit ids differ).
};

/// How a drive finds its zero.
enum class Referencing {
  kAbsolute,  ///< Absolute encoder: zero_offset_counts is the zero.
  kHoming,    ///< CiA 402 homing mode with `homing_method` at Enable.
};

struct DriveOptions {
  /// TCP: the drive's address. RTU: unused (the line is shared).
  std::string host = "127.0.0.1";
  int port = 502;
  int unit_id = 1;  ///< Modbus slave id, 1..247.
  AxisScaling scaling;
  Referencing referencing = Referencing::kAbsolute;
  int homing_method = 35;  ///< CiA 402 method (35: current position).
};

/// An emergency-stop input wired to one drive's digital inputs
/// (RegisterMap::digital_inputs, CiA 402 0x60FD), read every bus cycle.
/// Active: the backend quick-stops the drives in that cycle (without
/// waiting for the control loop), reports kFaultEmergencyStop and refuses
/// Enable and the fault reset until the input is released.
struct EmergencyStopInput {
  int drive = 0;  ///< 0: theta1's drive, 1: theta4's.
  int bit = 16;   ///< 0..31 (16..31 are manufacturer-specific in CiA 402).
  /// The usual safety wiring: the input is energised while all is well, so
  /// a broken wire stops the robot too.
  bool active_low = true;
};

/// The backend's digital outputs (path-synchronised outputs, grippers):
/// bits 0..count-1 of one drive's digital outputs register
/// (RegisterMap::digital_outputs, CiA 402 0x60FE), written by the I/O
/// thread in the cycle after a change (the latest state wins).
struct DigitalOutputs {
  int drive = 0;  ///< 0: theta1's drive, 1: theta4's.
  int count = 0;  ///< 0..32; 0: no outputs.
};

struct ModbusBackendOptions {
  Transport transport = Transport::kTcp;
  /// RTU line.
  std::string serial_device = "/dev/ttyUSB0";
  int baud = 115200;
  char parity = 'N';  ///< 'N', 'E' or 'O'.
  int data_bits = 8;
  int stop_bits = 1;

  DriveOptions theta1;
  DriveOptions theta4;
  RegisterMap registers;

  double bus_cycle_hz = 200.0;  ///< I/O thread rate; (0, 1000].
  /// Per request (libmodbus response timeout).
  int64_t response_timeout_ns = 20'000'000;
  /// No successful read for this long: feedback is stale, a fault.
  int64_t stale_feedback_ns = 50'000'000;
  /// Written to the drives' watchdog register at open: they stop by
  /// themselves after this long without a request.
  int watchdog_ms = 100;
  /// Enable waits this long for "operation enabled" on both drives.
  int64_t enable_timeout_ns = 2'000'000'000;
  /// Homing (Referencing::kHoming) waits this long.
  int64_t homing_timeout_ns = 30'000'000'000;
  double max_velocity_rad_per_s = 6.0;
  double max_acceleration_rad_per_s2 = 60.0;
  /// None: the drives' own safety wiring (STO) is outside this backend.
  std::optional<EmergencyStopInput> emergency_stop_input;
  DigitalOutputs digital_outputs;

  /// @return INVALID_ARGUMENT naming the field ("theta4.unit_id = 0 must be
  ///   in [1, 247]"), the register map's and scalings' rules included.
  absl::Status Validate() const;
};

/// Counters of the bus (surfaced in the robot state and by d2ctl): the
/// core's capability type; drive_error_code holds the drives' 0x603F.
using BusDiagnostics = core::BusDiagnostics;

/// Creates the backend (not opened). @pre options.Validate().ok(), clock
/// outlives it.
std::unique_ptr<core::Backend> NewModbusBackend(
    const ModbusBackendOptions& options, const core::Clock* clock);

/// The diagnostics of `backend` through its Backend::diagnostics()
/// capability (false for a backend without a bus, e.g. the simulator).
bool GetBusDiagnostics(const core::Backend& backend, BusDiagnostics* out);

}  // namespace d2delta::modbus

#endif  // D2DELTA_MODBUS_MODBUS_BACKEND_H_
