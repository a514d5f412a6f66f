#ifndef D2DELTA_MODBUS_SRC_DRIVE_CHANNEL_H_
#define D2DELTA_MODBUS_SRC_DRIVE_CHANNEL_H_

/// @file
/// Internal: one drive's CiA 402 objects as typed reads and writes on its
/// link (register addresses and word order from the RegisterMap). Every
/// failed request is recorded in the BusLog naming the drive and register;
/// the call then returns false and last_errno() tells why. Objects the map
/// leaves out (-1) read as absent and write as no-ops.

#include <cstdint>
#include <string>

#include "bus_log.h"
#include "d2delta/modbus/register_map.h"
#include "modbus_link.h"

namespace d2delta::modbus::internal {

class DriveChannel {
 public:
  /// `name` ("theta1") must outlive the channel; so must `link` and `log`.
  DriveChannel(const char* name, int unit_id, const RegisterMap& map,
               ModbusLink* link, BusLog* log)
      : name_(name), unit_(unit_id), map_(map), link_(link), log_(log) {}

  const char* name() const { return name_; }
  ModbusLink* link() const { return link_; }
  const RegisterMap& map() const { return map_; }
  int last_errno() const { return last_errno_; }
  /// The last failed request as text ("theta1 write watchdog_ms (0x2010):
  /// Connection timed out"); "" if none failed yet.
  std::string last_error() const;

  bool ReadStatusword(uint16_t* value);
  bool ReadPositionActual(uint32_t* raw_counts);
  bool ReadVelocityActual(int32_t* counts_per_s);
  bool ReadErrorCode(uint16_t* value);
  /// -1 in `*mode` when the map has no modes_display.
  bool ReadModesDisplay(int8_t* mode);
  bool ReadDigitalInputs(uint32_t* bits);

  bool WriteControlword(uint16_t value);
  bool WriteTargetPosition(uint32_t raw_counts);
  bool WriteVelocityOffset(int32_t counts_per_s);
  bool WriteModesOfOperation(int8_t mode);
  bool WriteHomingMethod(int8_t method);
  bool WriteWatchdogMs(uint16_t ms);
  bool WriteDigitalOutputs(uint32_t bits);

 private:
  bool Read16(const char* object, int address, uint16_t* value);
  bool Read32(const char* object, int address, uint32_t* value);
  bool Write16(const char* object, int address, uint16_t value);
  bool Write32(const char* object, int address, uint32_t value);
  bool Check(int errnum, const char* op, const char* object, int address);

  const char* name_;
  int unit_;
  RegisterMap map_;
  ModbusLink* link_;
  BusLog* log_;
  int last_errno_ = 0;
  const char* failed_op_ = nullptr;
  const char* failed_object_ = nullptr;
  int failed_address_ = 0;
  int failed_errno_ = 0;
};

}  // namespace d2delta::modbus::internal

#endif  // D2DELTA_MODBUS_SRC_DRIVE_CHANNEL_H_
