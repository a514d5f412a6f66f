#ifndef D2DELTA_MODBUS_SRC_MODBUS_LINK_H_
#define D2DELTA_MODBUS_SRC_MODBUS_LINK_H_

/// @file
/// Internal: one libmodbus client context (a TCP connection to one drive,
/// or the RTU serial line both drives share), with the response timeout
/// set, the slave id switched per request, and input flushed after a failed
/// request so a late answer cannot be taken for the next one. Not
/// thread-safe: one thread at a time (Open, then the I/O thread).

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"

typedef struct _modbus modbus_t;

namespace d2delta::modbus::internal {

class ModbusLink {
 public:
  /// Modbus TCP to host:port (host may be a name).
  static absl::StatusOr<std::unique_ptr<ModbusLink>> Tcp(
      const std::string& host, int port, int64_t response_timeout_ns);
  /// Modbus RTU on a serial device.
  static absl::StatusOr<std::unique_ptr<ModbusLink>> Rtu(
      const std::string& device, int baud, char parity, int data_bits,
      int stop_bits, int64_t response_timeout_ns);
  ~ModbusLink();
  ModbusLink(const ModbusLink&) = delete;
  ModbusLink& operator=(const ModbusLink&) = delete;

  /// Connects (TCP: within the response timeout). @return 0 or the errno.
  int Connect();
  void Disconnect();
  bool connected() const { return connected_; }
  /// "127.0.0.1:502" or "/dev/ttyUSB0".
  const std::string& endpoint() const { return endpoint_; }
  /// "Modbus TCP" or "Modbus RTU".
  const char* transport() const;

  /// Each returns 0 or the errno (libmodbus' EMB* codes included).
  int ReadRegisters(int unit, int address, int count, uint16_t* dest);
  int WriteRegister(int unit, int address, uint16_t value);
  int WriteRegisters(int unit, int address, int count, const uint16_t* src);

 private:
  ModbusLink(modbus_t* ctx, std::string endpoint, bool rtu);
  int SelectUnit(int unit);
  int Failed();  // reads errno, flushes, returns the errno

  modbus_t* ctx_;
  std::string endpoint_;
  bool rtu_;
  bool connected_ = false;
  int unit_ = -1;
};

}  // namespace d2delta::modbus::internal

#endif  // D2DELTA_MODBUS_SRC_MODBUS_LINK_H_
