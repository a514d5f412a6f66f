#ifndef D2DELTA_MODBUS_FAKE_DRIVE_MODEL_H_
#define D2DELTA_MODBUS_FAKE_DRIVE_MODEL_H_

/// @file
/// Internal to the fake drive: one drive's registers, CiA 402 state
/// machine, servo dynamics, watchdog and injected faults, without threads
/// or sockets. The bus server hands it the requests addressed to it and
/// steps its dynamics; every member is thread-safe.

#include <modbus/modbus.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/modbus/cia402.h"
#include "d2delta/modbus/fake_drive.h"
#include "d2delta/modbus/register_map.h"

namespace d2delta::modbus::fake_internal {

using SteadyTime = std::chrono::steady_clock::time_point;

/// What the server is to do after handing a request to a drive.
enum class RequestAction {
  kDone,            ///< Answered (or deliberately ignored).
  kDropConnection,  ///< Close the client's connection.
};

class DriveModel {
 public:
  /// @pre options valid (FakeDrive::Start checks them). @return
  ///   RESOURCE_EXHAUSTED if the register mapping cannot be allocated.
  static absl::StatusOr<std::unique_ptr<DriveModel>> Create(
      const FakeDriveOptions& options, SteadyTime now);
  ~DriveModel();
  DriveModel(const DriveModel&) = delete;
  DriveModel& operator=(const DriveModel&) = delete;

  int unit_id() const { return options_.unit_id; }
  int64_t step_ns() const { return options_.step_ns; }

  /// Handles one request ADU (`header_length` bytes before the function
  /// code; RTU frames with their CRC) and sends the answer through `ctx`.
  RequestAction Handle(modbus_t* ctx, const uint8_t* req, int length,
                       int header_length, SteadyTime now);
  /// Integrates the dynamics in steps of step_ns up to `now`, checks the
  /// watchdog and publishes the read-only registers.
  void AdvanceTo(SteadyTime now);

  void InjectFault(FakeFault fault, uint16_t error_code);
  void ClearFault();
  void SetDigitalInputs(uint32_t bits);

  uint16_t statusword() const;
  int64_t position_counts() const;
  int64_t target_counts() const;
  int8_t mode_display() const;
  double velocity_counts_per_s() const;
  uint16_t error_code() const;
  uint32_t digital_outputs() const;
  int watchdog_ms() const;
  uint64_t requests() const;

 private:
  using State = cia402::State;

  DriveModel(const FakeDriveOptions& options, modbus_mapping_t* mapping,
             SteadyTime now);

  // All below: mu_ held.
  uint16_t& Reg(int address);
  uint16_t Reg(int address) const;
  uint32_t Read32(int address) const;
  void Write32(int address, uint32_t value);
  // 0, or the Modbus exception code for a request touching registers the
  // drive does not have (or writing read-only ones).
  int CheckAccess(const uint8_t* pdu, int length) const;
  // Edges (fault reset, homing start), mode changes and controlword-driven
  // transitions, applied until nothing changes.
  void Evaluate();
  void StartHoming();
  void EnterFault(uint16_t code);
  void Substep(double dt_s);
  int64_t TargetLocked() const;
  uint16_t StatuswordLocked() const;
  void Publish();

  const FakeDriveOptions options_;
  const RegisterMap& map_;
  modbus_mapping_t* const mapping_;
  // Per mapped register: 0 absent, 1 read-only, 2 read-write.
  std::vector<uint8_t> access_;

  mutable std::mutex mu_;
  State state_ = State::kNotReadyToSwitchOn;
  uint16_t last_controlword_ = 0;
  int8_t mode_ = 0;  // modes_display
  bool homed_ = false;
  bool homing_error_ = false;
  double position_ = 0.0;  // counts
  double velocity_ = 0.0;  // counts/s
  uint16_t error_code_ = 0;
  uint32_t digital_inputs_ = 0;
  FakeFault injected_ = FakeFault::kNone;  // exceptions / no response
  bool drop_pending_ = false;
  uint64_t requests_ = 0;
  SteadyTime last_request_;
  SteadyTime last_step_;
};

}  // namespace d2delta::modbus::fake_internal

#endif  // D2DELTA_MODBUS_FAKE_DRIVE_MODEL_H_
