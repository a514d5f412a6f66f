#include "drive_channel.h"

namespace d2delta::modbus::internal {
namespace {

// An i8 object in a 16-bit register: sign-extended.
uint16_t FromI8(int8_t v) {
  return static_cast<uint16_t>(static_cast<int16_t>(v));
}

}  // namespace

bool DriveChannel::Check(int errnum, const char* op, const char* object,
                         int address) {
  last_errno_ = errnum;
  if (errnum == 0) return true;
  failed_op_ = op;
  failed_object_ = object;
  failed_address_ = address;
  failed_errno_ = errnum;
  log_->RecordRequestError(name_, op, object, address, errnum);
  return false;
}

std::string DriveChannel::last_error() const {
  if (failed_op_ == nullptr) return "";
  return FormatBusError(name_, failed_op_, failed_object_, failed_address_,
                        failed_errno_);
}

bool DriveChannel::Read16(const char* object, int address, uint16_t* value) {
  return Check(link_->ReadRegisters(unit_, address, 1, value), "read", object,
               address);
}

bool DriveChannel::Read32(const char* object, int address, uint32_t* value) {
  uint16_t words[2] = {0, 0};
  if (!Check(link_->ReadRegisters(unit_, address, 2, words), "read", object,
             address)) {
    return false;
  }
  *value = JoinWords(words, map_.word_order);
  return true;
}

bool DriveChannel::Write16(const char* object, int address, uint16_t value) {
  if (address < 0) return true;
  return Check(link_->WriteRegister(unit_, address, value), "write", object,
               address);
}

bool DriveChannel::Write32(const char* object, int address, uint32_t value) {
  if (address < 0) return true;
  uint16_t words[2];
  SplitWords(value, map_.word_order, words);
  // One request: the drive never sees half a value.
  return Check(link_->WriteRegisters(unit_, address, 2, words), "write", object,
               address);
}

bool DriveChannel::ReadStatusword(uint16_t* value) {
  return Read16("statusword", map_.statusword, value);
}

bool DriveChannel::ReadPositionActual(uint32_t* raw_counts) {
  return Read32("position_actual", map_.position_actual, raw_counts);
}

bool DriveChannel::ReadVelocityActual(int32_t* counts_per_s) {
  uint32_t raw = 0;
  if (!Read32("velocity_actual", map_.velocity_actual, &raw)) return false;
  *counts_per_s = static_cast<int32_t>(raw);
  return true;
}

bool DriveChannel::ReadErrorCode(uint16_t* value) {
  return Read16("error_code", map_.error_code, value);
}

bool DriveChannel::ReadModesDisplay(int8_t* mode) {
  if (map_.modes_display < 0) {
    *mode = -1;
    return true;
  }
  uint16_t raw = 0;
  if (!Read16("modes_display", map_.modes_display, &raw)) return false;
  *mode = static_cast<int8_t>(static_cast<uint8_t>(raw & 0xFF));
  return true;
}

bool DriveChannel::ReadDigitalInputs(uint32_t* bits) {
  return Read32("digital_inputs", map_.digital_inputs, bits);
}

bool DriveChannel::WriteControlword(uint16_t value) {
  return Write16("controlword", map_.controlword, value);
}

bool DriveChannel::WriteTargetPosition(uint32_t raw_counts) {
  return Write32("target_position", map_.target_position, raw_counts);
}

bool DriveChannel::WriteVelocityOffset(int32_t counts_per_s) {
  return Write32("velocity_offset", map_.velocity_offset,
                 static_cast<uint32_t>(counts_per_s));
}

bool DriveChannel::WriteModesOfOperation(int8_t mode) {
  return Write16("modes_of_operation", map_.modes_of_operation, FromI8(mode));
}

bool DriveChannel::WriteHomingMethod(int8_t method) {
  return Write16("homing_method", map_.homing_method, FromI8(method));
}

bool DriveChannel::WriteDigitalOutputs(uint32_t bits) {
  return Write32("digital_outputs", map_.digital_outputs, bits);
}

bool DriveChannel::WriteWatchdogMs(uint16_t ms) {
  return Write16("watchdog_ms", map_.watchdog_ms, ms);
}

}  // namespace d2delta::modbus::internal
