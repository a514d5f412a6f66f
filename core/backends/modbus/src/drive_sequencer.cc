#include "drive_sequencer.h"

namespace d2delta::modbus::internal {

using cia402::State;

const char* ToString(HomingState state) {
  switch (state) {
    case HomingState::kNotNeeded:
      return "not needed";
    case HomingState::kNeeded:
      return "not homed";
    case HomingState::kRunning:
      return "homing";
    case HomingState::kDone:
      return "homed";
    case HomingState::kFailed:
      return "homing failed";
  }
  return "unknown";
}

DriveSequencer::DriveSequencer(bool homing)
    : homing_configured_(homing),
      homing_(homing ? HomingState::kNeeded : HomingState::kNotNeeded) {}

void DriveSequencer::RetryHoming() {
  if (homing_ == HomingState::kFailed || homing_ == HomingState::kRunning) {
    homing_ = HomingState::kNeeded;
  }
}

void DriveSequencer::Reset() {
  homing_ = homing_configured_ ? HomingState::kNeeded : HomingState::kNotNeeded;
  homing_cycles_ = 0;
  reset_phase_ = 0;
}

SequencerOutput DriveSequencer::Step(const SequencerInput& in) {
  const State state = cia402::Decode(in.statusword);
  const bool faulted =
      state == State::kFault || state == State::kFaultReactionActive;
  SequencerOutput out;
  out.mode = homing_ == HomingState::kRunning
                 ? cia402::kModeHoming
                 : cia402::kModeCyclicSynchronousPosition;

  if (in.fault_reset && faulted) {
    // Bit 7 low first, then high: the reset acts on the rising edge.
    out.controlword =
        reset_phase_ == 0 ? cia402::kDisableVoltage : cia402::kFaultReset;
    if (reset_phase_ < 2) ++reset_phase_;
    return out;
  }
  reset_phase_ = 0;

  if (in.goal != Goal::kEnabled && homing_ == HomingState::kRunning) {
    homing_ = HomingState::kNeeded;  // interrupted: home again next time
    out.mode = cia402::kModeCyclicSynchronousPosition;
  }
  switch (in.goal) {
    case Goal::kDisabled:
      out.controlword = cia402::TowardsDisabled();
      return out;
    case Goal::kQuickStop:
      out.controlword =
          state == State::kOperationEnabled || state == State::kQuickStopActive
              ? cia402::kQuickStop
              : cia402::kDisableVoltage;
      return out;
    case Goal::kEnabled:
      break;
  }
  if (faulted) {
    out.controlword = cia402::kDisableVoltage;  // needs an explicit reset
    return out;
  }
  return Enabled(in, state);
}

SequencerOutput DriveSequencer::Enabled(const SequencerInput& in, State state) {
  SequencerOutput out;
  const bool op_enabled = state == State::kOperationEnabled;
  switch (homing_) {
    case HomingState::kFailed:
      out.controlword = cia402::kDisableVoltage;
      return out;
    case HomingState::kNeeded:
      out.mode = cia402::kModeHoming;
      if (!op_enabled) {
        out.controlword = cia402::NextTowardsEnabled(state);
      } else if (in.mode_display == cia402::kModeHoming ||
                 in.mode_display == -1) {
        out.controlword = cia402::kEnableOperation | cia402::kHomingStart;
        homing_ = HomingState::kRunning;
        homing_cycles_ = 0;
      } else {
        out.controlword = cia402::kEnableOperation;  // wait for mode 6
      }
      return out;
    case HomingState::kRunning:
      out.mode = cia402::kModeHoming;
      ++homing_cycles_;
      if (!op_enabled || (in.statusword & cia402::kStatusHomingError) != 0) {
        homing_ = HomingState::kFailed;
        out.controlword = cia402::kDisableVoltage;
        out.mode = cia402::kModeCyclicSynchronousPosition;
      } else if (homing_cycles_ >= 1 &&
                 (in.statusword & cia402::kStatusHomingAttained) != 0) {
        // Homed: back to CSP, holding where homing left the joint.
        homing_ = HomingState::kDone;
        out.homing_finished = true;
        out.mode = cia402::kModeCyclicSynchronousPosition;
        out.controlword = cia402::kEnableOperation;
        out.latch_hold = true;
        out.write_target = true;
      } else {
        out.controlword = cia402::kEnableOperation | cia402::kHomingStart;
      }
      return out;
    case HomingState::kNotNeeded:
    case HomingState::kDone:
      break;
  }
  out.mode = cia402::kModeCyclicSynchronousPosition;
  if (op_enabled) {
    out.controlword = cia402::kEnableOperation;
    out.write_target = true;
    out.ready = in.mode_display == cia402::kModeCyclicSynchronousPosition ||
                in.mode_display == -1;
    return out;
  }
  out.controlword = cia402::NextTowardsEnabled(state);
  if (out.controlword == cia402::kEnableOperation) {
    // The target the drive will follow the moment it enables: where it is.
    out.latch_hold = true;
    out.write_target = true;
  }
  return out;
}

}  // namespace d2delta::modbus::internal
