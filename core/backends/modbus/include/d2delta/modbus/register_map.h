#ifndef D2DELTA_MODBUS_REGISTER_MAP_H_
#define D2DELTA_MODBUS_REGISTER_MAP_H_

/// @file
/// Where a servo drive keeps its CiA 402 objects in its Modbus holding
/// registers, how 32-bit values are split over two registers, and how drive
/// counts become joint radians. docs/backends.md documents the default map
/// (register address = CiA 402 object index, which many drives use) and how
/// to describe another drive.

#include <cstdint>

#include "absl/status/status.h"

namespace d2delta::modbus {

/// Order of the two 16-bit registers of a 32-bit value.
enum class WordOrder {
  kHighWordFirst,  ///< Register n holds bits 31..16 (Modbus' usual order).
  kLowWordFirst,   ///< Register n holds bits 15..0.
};
const char* ToString(WordOrder order);  ///< "high_word_first", ...

/// Holding-register addresses (0-based, as on the wire) of one drive's
/// objects. 32-bit objects occupy two consecutive registers. -1: the drive
/// does not have it (only where documented as optional).
struct RegisterMap {
  int controlword = 0x6040;         ///< u16, written.
  int statusword = 0x6041;          ///< u16, read.
  int modes_of_operation = 0x6060;  ///< i8 in a register, written.
  int modes_display = 0x6061;       ///< i8 in a register, read.
  int target_position = 0x607A;     ///< i32 counts, written (CSP).
  int velocity_offset = 0x60B1;     ///< i32 counts/s feed-forward; optional.
  int position_actual = 0x6064;     ///< i32 counts, read.
  int velocity_actual = 0x606C;     ///< i32 counts/s, read.
  int error_code = 0x603F;          ///< u16, read.
  int homing_method = 0x6098;       ///< i8, written; optional.
  /// u32 digital inputs, read when an emergency-stop input is configured
  /// (ModbusBackendOptions::emergency_stop_input); optional.
  int digital_inputs = 0x60FD;
  /// u32 digital outputs (CiA 402 0x60FE sub 1, physical outputs), written
  /// when the backend has outputs (ModbusBackendOptions::digital_outputs).
  /// No default: with "address = object index" the 32-bit 0x60FD already
  /// takes 0x60FE, so drives map this object elsewhere; give its address.
  int digital_outputs = -1;
  /// The drive's communication watchdog in ms (vendor-specific; the drive
  /// stops by itself when no request arrives within it). Written at open.
  int watchdog_ms = 0x2010;
  WordOrder word_order = WordOrder::kHighWordFirst;

  /// Every address in [0, 65535] (optional ones may be -1), 32-bit objects
  /// with room for their second register, and no two objects overlapping.
  /// @return INVALID_ARGUMENT naming the fields, e.g. "register_map:
  ///   position_actual (0x6064..0x6065) overlaps statusword (0x6064)".
  absl::Status Validate() const;
};

/// Splits a 32-bit value into two registers in `order`.
void SplitWords(uint32_t value, WordOrder order, uint16_t words[2]);
/// Joins two registers read in `order`.
uint32_t JoinWords(const uint16_t words[2], WordOrder order);

/// Drive counts <-> joint radians (joint coordinates: the backend's zero
/// and direction applied; calibrated offsets are the kinematics').
///   theta_joint = direction * (counts - zero_offset_counts) * 2 pi /
///                 (counts_per_revolution * gear_ratio)
struct AxisScaling {
  int64_t counts_per_revolution = 131072;  ///< Of the motor encoder; > 0.
  double gear_ratio = 1.0;  ///< Motor revolutions per joint revolution; > 0.
  int direction = 1;        ///< +1 or -1.
  int64_t zero_offset_counts = 0;  ///< Counts at theta_joint = 0.

  /// @return INVALID_ARGUMENT naming the field and rule.
  absl::Status Validate() const;
  double CountsToRad(int64_t counts) const;
  /// Rounded to the nearest count.
  int64_t RadToCounts(double rad) const;
  double CountsPerSecondToRadPerSecond(double counts_per_s) const;
  double RadPerSecondToCountsPerSecond(double rad_per_s) const;
};

/// Unwraps a drive's 32-bit position counter into 64 bits: each reading is
/// taken as the nearest value to the previous one (so the joint must move
/// less than 2^31 counts between two readings).
class CountUnwrapper {
 public:
  /// The first reading is taken as it is (sign-extended).
  int64_t Update(uint32_t raw);
  void Reset() { has_last_ = false; }

 private:
  bool has_last_ = false;
  uint32_t last_raw_ = 0;
  int64_t value_ = 0;
};

/// The 32-bit register value of a 64-bit target (wraps like the drive's
/// counter does).
inline uint32_t WrapCounts(int64_t counts) {
  return static_cast<uint32_t>(static_cast<uint64_t>(counts));
}

}  // namespace d2delta::modbus

#endif  // D2DELTA_MODBUS_REGISTER_MAP_H_
