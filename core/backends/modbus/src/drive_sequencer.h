#ifndef D2DELTA_MODBUS_SRC_DRIVE_SEQUENCER_H_
#define D2DELTA_MODBUS_SRC_DRIVE_SEQUENCER_H_

/// @file
/// Internal: what the backend wants from one drive, cycle by cycle, as pure
/// logic (no I/O): the controlword and mode of operation that take the drive
/// from the statusword just read towards the backend's goal, homing
/// (CiA 402 mode 6) before cyclic synchronous position (mode 8), the fault
/// reset's rising edge, and when the CSP target must be latched to the
/// actual position so the drive enables without a jump.

#include <cstdint>

#include "d2delta/modbus/cia402.h"

namespace d2delta::modbus::internal {

/// What the backend asks of all drives.
enum class Goal {
  kDisabled,   ///< Disable voltage: power off, the joint coasts.
  kEnabled,    ///< Operation enabled in CSP (homed first if needed).
  kQuickStop,  ///< Brake on the drive's quick-stop ramp, then power off.
};

enum class HomingState {
  kNotNeeded,  ///< Absolute encoder.
  kNeeded,     ///< Homes at the next Enable.
  kRunning,
  kDone,
  kFailed,  ///< Homing error or interrupted; RetryHoming() re-arms.
};
const char* ToString(HomingState state);

struct SequencerInput {
  Goal goal = Goal::kDisabled;
  uint16_t statusword = 0;
  /// modes_display as read this cycle; -1 if unknown (not read or absent).
  int8_t mode_display = -1;
  /// A fault reset is under way: a faulted drive gets the rising edge.
  bool fault_reset = false;
};

struct SequencerOutput {
  uint16_t controlword = cia402::kDisableVoltage;
  int8_t mode = cia402::kModeCyclicSynchronousPosition;
  /// The CSP target (the setpoint, or the held position) goes out now.
  bool write_target = false;
  /// Before that: hold := the actual position (bumpless enable).
  bool latch_hold = false;
  /// Homing finished in this cycle (the position counter was re-zeroed).
  bool homing_finished = false;
  /// Operation enabled in CSP and referenced: setpoints may flow.
  bool ready = false;
};

class DriveSequencer {
 public:
  explicit DriveSequencer(bool homing);

  SequencerOutput Step(const SequencerInput& in);

  HomingState homing() const { return homing_; }
  /// After a failed homing: home again at the next Enable.
  void RetryHoming();
  /// Whether the drive's zero is known from homing (absolute encoders:
  /// always true here; the backend also waits for a first reading).
  bool homed() const {
    return homing_ == HomingState::kNotNeeded || homing_ == HomingState::kDone;
  }
  /// Forget the homing (Close).
  void Reset();

 private:
  SequencerOutput Enabled(const SequencerInput& in, cia402::State state);

  bool homing_configured_;
  HomingState homing_;
  int homing_cycles_ = 0;  // cycles since the homing start was sent
  int reset_phase_ = 0;    // 0: write 0, 1: rising edge, 2: hold
};

}  // namespace d2delta::modbus::internal

#endif  // D2DELTA_MODBUS_SRC_DRIVE_SEQUENCER_H_
