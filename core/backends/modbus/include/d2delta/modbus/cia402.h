#ifndef D2DELTA_MODBUS_CIA402_H_
#define D2DELTA_MODBUS_CIA402_H_

/// @file
/// The CiA 402 (IEC 61800-7-201) power state machine as pure functions:
/// decoding the statusword, and the controlword that moves a drive one step
/// towards a goal. Used by the Modbus backend and by the fake drive.

#include <cstdint>

namespace d2delta::modbus::cia402 {

enum class State {
  kNotReadyToSwitchOn,   ///< xxxx xxxx x0xx 0000
  kSwitchOnDisabled,     ///< xxxx xxxx x1xx 0000
  kReadyToSwitchOn,      ///< xxxx xxxx x01x 0001
  kSwitchedOn,           ///< xxxx xxxx x01x 0011
  kOperationEnabled,     ///< xxxx xxxx x01x 0111
  kQuickStopActive,      ///< xxxx xxxx x00x 0111
  kFaultReactionActive,  ///< xxxx xxxx x0xx 1111
  kFault,                ///< xxxx xxxx x0xx 1000
  kUnknown,              ///< Any other pattern.
};
const char* ToString(State state);  ///< "operation enabled", ...

/// The state a statusword reports.
State Decode(uint16_t statusword);

/// Statusword bits beyond the state.
inline constexpr uint16_t kStatusVoltageEnabled = 1u << 4;
inline constexpr uint16_t kStatusWarning = 1u << 7;
inline constexpr uint16_t kStatusRemote = 1u << 9;
inline constexpr uint16_t kStatusTargetReached = 1u << 10;
/// In homing mode: homing attained / homing error.
inline constexpr uint16_t kStatusHomingAttained = 1u << 12;
inline constexpr uint16_t kStatusHomingError = 1u << 13;

/// Controlword commands (bits 0..3 and 7).
inline constexpr uint16_t kShutdown = 0x0006;
inline constexpr uint16_t kSwitchOn = 0x0007;
inline constexpr uint16_t kEnableOperation = 0x000F;
inline constexpr uint16_t kDisableVoltage = 0x0000;
inline constexpr uint16_t kQuickStop = 0x0002;
inline constexpr uint16_t kDisableOperation = 0x0007;
inline constexpr uint16_t kFaultReset = 0x0080;  ///< On its rising edge.
/// In homing mode, with kEnableOperation: start homing.
inline constexpr uint16_t kHomingStart = 1u << 4;

/// Modes of operation.
inline constexpr int8_t kModeHoming = 6;
inline constexpr int8_t kModeCyclicSynchronousPosition = 8;

/// The controlword that moves a drive in `state` one step towards
/// operation enabled: shutdown, switch on, enable operation. In kFault and
/// kFaultReactionActive it returns kDisableVoltage (a fault needs an explicit
/// reset: kFaultReset on a rising edge of bit 7); in kQuickStopActive
/// kDisableVoltage (re-enabling after a quick stop goes through switch on
/// disabled).
uint16_t NextTowardsEnabled(State state);

/// The controlword that takes a drive towards switch on disabled (power
/// off) from any state.
inline uint16_t TowardsDisabled() { return kDisableVoltage; }

/// True for the states in which the drive holds or moves under power.
inline bool PowerOn(State s) {
  return s == State::kOperationEnabled || s == State::kQuickStopActive ||
         s == State::kFaultReactionActive;
}

}  // namespace d2delta::modbus::cia402

#endif  // D2DELTA_MODBUS_CIA402_H_
