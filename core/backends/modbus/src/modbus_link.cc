#include "modbus_link.h"

#include <modbus/modbus.h>

#include <algorithm>
#include <cerrno>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"

namespace d2delta::modbus::internal {
namespace {

absl::Status Configure(modbus_t* ctx, int64_t response_timeout_ns) {
  const int64_t us = std::max<int64_t>(1, response_timeout_ns / 1000);
  // The whole response must arrive within the response timeout (a zero
  // byte timeout leaves only that one).
  if (modbus_set_response_timeout(ctx, static_cast<uint32_t>(us / 1'000'000),
                                  static_cast<uint32_t>(us % 1'000'000)) != 0 ||
      modbus_set_byte_timeout(ctx, 0, 0) != 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cannot set the response timeout: ", modbus_strerror(errno)));
  }
  return absl::OkStatus();
}

}  // namespace

ModbusLink::ModbusLink(modbus_t* ctx, std::string endpoint, bool rtu)
    : ctx_(ctx), endpoint_(std::move(endpoint)), rtu_(rtu) {}

ModbusLink::~ModbusLink() {
  Disconnect();
  modbus_free(ctx_);
}

absl::StatusOr<std::unique_ptr<ModbusLink>> ModbusLink::Tcp(
    const std::string& host, int port, int64_t response_timeout_ns) {
  const std::string service = std::to_string(port);
  modbus_t* ctx = modbus_new_tcp_pi(host.c_str(), service.c_str());
  if (ctx == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot create a Modbus TCP context for ", host, ":", port,
                     ": ", modbus_strerror(errno)));
  }
  std::unique_ptr<ModbusLink> link(
      new ModbusLink(ctx, absl::StrCat(host, ":", port), false));
  if (absl::Status s = Configure(ctx, response_timeout_ns); !s.ok()) return s;
  return link;
}

absl::StatusOr<std::unique_ptr<ModbusLink>> ModbusLink::Rtu(
    const std::string& device, int baud, char parity, int data_bits,
    int stop_bits, int64_t response_timeout_ns) {
  modbus_t* ctx =
      modbus_new_rtu(device.c_str(), baud, parity, data_bits, stop_bits);
  if (ctx == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot create a Modbus RTU context for ", device, ": ",
                     modbus_strerror(errno)));
  }
  std::unique_ptr<ModbusLink> link(new ModbusLink(ctx, device, true));
  if (absl::Status s = Configure(ctx, response_timeout_ns); !s.ok()) return s;
  return link;
}

const char* ModbusLink::transport() const {
  return rtu_ ? "Modbus RTU" : "Modbus TCP";
}

int ModbusLink::Connect() {
  if (connected_) return 0;
  if (modbus_connect(ctx_) != 0) return errno;
  connected_ = true;
  unit_ = -1;
  return 0;
}

void ModbusLink::Disconnect() {
  if (!connected_) return;
  modbus_close(ctx_);
  connected_ = false;
}

int ModbusLink::SelectUnit(int unit) {
  if (unit == unit_) return 0;
  if (modbus_set_slave(ctx_, unit) != 0) return errno;
  unit_ = unit;
  return 0;
}

int ModbusLink::Failed() {
  const int e = errno;
  if (connected_) modbus_flush(ctx_);
  return e == 0 ? EIO : e;
}

int ModbusLink::ReadRegisters(int unit, int address, int count,
                              uint16_t* dest) {
  if (!connected_) return ENOTCONN;
  if (int e = SelectUnit(unit); e != 0) return e;
  errno = 0;
  const int n = modbus_read_registers(ctx_, address, count, dest);
  if (n == count) return 0;
  if (n >= 0) errno = EMBBADDATA;
  return Failed();
}

int ModbusLink::WriteRegister(int unit, int address, uint16_t value) {
  if (!connected_) return ENOTCONN;
  if (int e = SelectUnit(unit); e != 0) return e;
  errno = 0;
  if (modbus_write_register(ctx_, address, value) == 1) return 0;
  return Failed();
}

int ModbusLink::WriteRegisters(int unit, int address, int count,
                               const uint16_t* src) {
  if (!connected_) return ENOTCONN;
  if (int e = SelectUnit(unit); e != 0) return e;
  errno = 0;
  if (modbus_write_registers(ctx_, address, count, src) == count) return 0;
  return Failed();
}

}  // namespace d2delta::modbus::internal
