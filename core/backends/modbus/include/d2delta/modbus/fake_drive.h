#ifndef D2DELTA_MODBUS_FAKE_DRIVE_H_
#define D2DELTA_MODBUS_FAKE_DRIVE_H_

/// @file
/// A fake CiA 402 servo drive on the server side of libmodbus, for running
/// the whole stack without hardware (tests, `d2fakedrive`,
/// deploy/modbus-fake.yaml). It serves the same RegisterMap, runs the CiA 402
/// power state machine (controlword -> statusword, fault reset on a rising
/// edge, quick stop, homing mode 6 with "homing attained"), cyclic
/// synchronous position with second-order servo dynamics and a velocity
/// limit, a communication watchdog (no request within watchdog_ms: quick
/// stop and a fault with error code 0x8130), and fault injection. Its own
/// threads serve the bus and integrate the dynamics in real time.
///
/// Behaviour worth knowing when testing a client against it:
/// - Only the map's registers exist: reading or writing any other address
///   (e.g. a block read spanning a gap), or writing a read-only object, is
///   answered with exception 0x02 (illegal data address); function codes
///   other than 0x03, 0x06, 0x10, 0x16, 0x17 with 0x01 (illegal function).
/// - Writes take effect as they are answered (a read right after writing
///   the controlword shows the new state); time-driven changes (the
///   automatic "not ready" -> "switch on disabled" at start, deceleration,
///   the watchdog) happen on the dynamics thread's steps.
/// - In CSP (mode 8) with operation enabled it moves towards whatever
///   target_position holds, like a real drive: write position_actual there
///   before enabling (and after homing). At start target_position holds
///   initial_position_counts. Statusword in CSP: bit 12 (follows the
///   target) while enabled, bit 10 (target reached) within 10 counts of the
///   target and below 100 counts/s.
/// - Homing (mode 6, rising edge of controlword bit 4 with operation
///   enabled) supports methods 35 and 37 (current position): the position
///   becomes 0 at once and statusword bits 10 and 12 are set; any other
///   method sets bit 13 (homing error). Without a homing_method register
///   it uses 35.
/// - Quick stop decelerates (max velocity in 50 ms) and stays in quick stop
///   active (option code 6: enable operation returns to operation enabled,
///   disable voltage to switch on disabled). A fault while powered goes
///   through fault reaction active (the same deceleration) to fault.
/// - TCP: one client at a time (a new connection replaces the old one);
///   requests whose unit id is neither unit_id nor 0xFF get exception 0x0B
///   (gateway target failed). RTU: requests for other unit ids and
///   broadcasts are ignored.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/modbus/register_map.h"

namespace d2delta::modbus {

struct FakeDriveOptions {
  RegisterMap registers;
  int unit_id = 1;
  /// TCP: listen on 127.0.0.1:port (0: any free port, see port()).
  std::string listen_host = "127.0.0.1";
  int port = 0;
  /// RTU instead of TCP when not empty: the serial device (e.g. one end of a
  /// socat pty pair).
  std::string serial_device;
  int baud = 115200;
  /// Servo: position loop natural frequency and damping, velocity limit
  /// (counts/s).
  double natural_frequency_hz = 30.0;
  double damping_ratio = 0.9;
  double max_velocity_counts_per_s = 131072.0 * 8;
  int64_t initial_position_counts = 0;
  /// The digital inputs register (registers.digital_inputs) at start. Bit
  /// 16 high: the default emergency-stop input (active low) is released.
  uint32_t initial_digital_inputs = 1u << 16;
  /// Integration step of the dynamics thread.
  int64_t step_ns = 500'000;
};

/// Faults the fake can be told to show.
enum class FakeFault {
  kNone,  ///< As an InjectFault argument: the same as ClearFault.
  /// Answer every request with exception 0x04 (writes are not applied).
  kExceptionResponses,
  /// Ignore requests (the client times out).
  kNoResponse,
  /// Close the TCP connection at the next request, once, without answering
  /// it (RTU: leave that one request unanswered).
  kDropConnection,
  /// Enter FAULT (through fault reaction active if powered) with
  /// `error_code`; cleared by the controlword's fault reset.
  kDriveFault,
};
// Requests met by kExceptionResponses, kNoResponse or kDropConnection do
// not feed the watchdog (the drive did not take them); they do count in
// requests().

class FakeDrive {
 public:
  /// Starts serving. @return UNAVAILABLE if it cannot listen / open the
  ///   device, INVALID_ARGUMENT for invalid options.
  static absl::StatusOr<std::unique_ptr<FakeDrive>> Start(
      const FakeDriveOptions& options);
  /// Several drives on one RTU line (multi-drop), as Transport::kRtu
  /// expects: all elements name the same serial_device and baud, their
  /// unit ids differ. The drives come back in the order given and share the
  /// line, which closes when the last of them is destroyed.
  static absl::StatusOr<std::vector<std::unique_ptr<FakeDrive>>> StartRtuLine(
      const std::vector<FakeDriveOptions>& drives);
  virtual ~FakeDrive() = default;

  /// The TCP port it listens on (RTU: 0).
  virtual int port() const = 0;
  virtual void InjectFault(FakeFault fault, uint16_t error_code = 0x5530) = 0;
  /// Clears kExceptionResponses / kNoResponse (a drive fault needs the
  /// controlword's fault reset).
  virtual void ClearFault() = 0;
  /// What the digital inputs register shows from now on (e.g. an
  /// emergency-stop button wired to an input).
  virtual void SetDigitalInputs(uint32_t bits) = 0;

  /// What the drive shows now.
  virtual uint16_t statusword() const = 0;
  virtual int64_t position_counts() const = 0;
  /// target_position as the drive follows it: its 32 bits unwrapped to the
  /// value nearest the position.
  virtual int64_t target_counts() const = 0;
  /// The mode the drive is in (modes_display).
  virtual int8_t mode_of_operation() const = 0;
  virtual double velocity_counts_per_s() const = 0;
  virtual uint16_t error_code() const = 0;
  /// The digital outputs register as the client last wrote it.
  virtual uint32_t digital_outputs() const = 0;
  /// The watchdog value the client configured (ms; 0 = off).
  virtual int watchdog_ms() const = 0;
  /// Requests addressed to this drive since start, answered or not.
  virtual uint64_t requests() const = 0;
};

}  // namespace d2delta::modbus

#endif  // D2DELTA_MODBUS_FAKE_DRIVE_H_
