#include "d2delta/modbus/cia402.h"

#include <cstdint>

namespace d2delta::modbus::cia402 {
namespace {

// The bits that tell the states apart: 0x4F for the states in which the
// quick stop bit (5) does not matter, 0x6F for the others.
constexpr uint16_t kMaskWithoutQuickStop = 0x004F;
constexpr uint16_t kMaskWithQuickStop = 0x006F;

}  // namespace

const char* ToString(State state) {
  switch (state) {
    case State::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case State::kSwitchOnDisabled:
      return "switch on disabled";
    case State::kReadyToSwitchOn:
      return "ready to switch on";
    case State::kSwitchedOn:
      return "switched on";
    case State::kOperationEnabled:
      return "operation enabled";
    case State::kQuickStopActive:
      return "quick stop active";
    case State::kFaultReactionActive:
      return "fault reaction active";
    case State::kFault:
      return "fault";
    case State::kUnknown:
      return "unknown";
  }
  return "unknown";
}

State Decode(uint16_t statusword) {
  switch (statusword & kMaskWithoutQuickStop) {
    case 0x0000:
      return State::kNotReadyToSwitchOn;
    case 0x0040:
      return State::kSwitchOnDisabled;
    case 0x000F:
      return State::kFaultReactionActive;
    case 0x0008:
      return State::kFault;
    default:
      break;
  }
  switch (statusword & kMaskWithQuickStop) {
    case 0x0021:
      return State::kReadyToSwitchOn;
    case 0x0023:
      return State::kSwitchedOn;
    case 0x0027:
      return State::kOperationEnabled;
    case 0x0007:
      return State::kQuickStopActive;
    default:
      return State::kUnknown;
  }
}

uint16_t NextTowardsEnabled(State state) {
  switch (state) {
    case State::kSwitchOnDisabled:
      return kShutdown;
    case State::kReadyToSwitchOn:
      return kSwitchOn;
    case State::kSwitchedOn:
    case State::kOperationEnabled:
      return kEnableOperation;
    case State::kNotReadyToSwitchOn:  // Leaves by itself (transition 1).
    case State::kQuickStopActive:     // Back through switch on disabled.
    case State::kFaultReactionActive:
    case State::kFault:
    case State::kUnknown:
      return kDisableVoltage;
  }
  return kDisableVoltage;
}

}  // namespace d2delta::modbus::cia402
