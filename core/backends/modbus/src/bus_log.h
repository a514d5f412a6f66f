#ifndef D2DELTA_MODBUS_SRC_BUS_LOG_H_
#define D2DELTA_MODBUS_SRC_BUS_LOG_H_

/// @file
/// Internal: the backend's BusDiagnostics, written by the I/O thread (and by
/// Open), read by any thread. Classifies each failed request by its errno
/// (timeout, Modbus exception, CRC, other) and keeps the last one as text
/// naming the drive and register.

#include <cstdint>
#include <mutex>
#include <string>

#include "d2delta/modbus/modbus_backend.h"

namespace d2delta::modbus::internal {

/// What kind of failure an errno from libmodbus is.
enum class BusErrorKind { kTimeout, kException, kCrc, kOther };
BusErrorKind ClassifyBusError(int errnum);

/// True for the errnos after which the connection is gone (TCP peer closed,
/// broken pipe, device gone): the link must be reconnected.
bool IsConnectionLost(int errnum);

/// "theta4 read position_actual (0x6064): Connection timed out".
std::string FormatBusError(const char* drive, const char* op,
                           const char* register_name, int address, int errnum);

/// Thread-safe BusDiagnostics.
class BusLog {
 public:
  /// Counts a failed request and makes it the last error.
  void RecordRequestError(const char* drive, const char* op,
                          const char* register_name, int address, int errnum);
  /// Counts a failure that is not a request (connect) as "other".
  void RecordOtherError(const std::string& message);
  /// One I/O cycle that took `seconds` of work.
  void RecordCycle(double seconds);
  void RecordReconnect();
  void SetDriveErrorCode(int drive, uint16_t code);
  /// Back to zero (Open).
  void Clear();

  BusDiagnostics Snapshot() const;

 private:
  mutable std::mutex mu_;
  BusDiagnostics d_;
  double cycle_time_sum_s_ = 0.0;
};

}  // namespace d2delta::modbus::internal

#endif  // D2DELTA_MODBUS_SRC_BUS_LOG_H_
