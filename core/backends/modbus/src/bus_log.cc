#include "bus_log.h"

#include <modbus/modbus.h>

#include <algorithm>
#include <cerrno>

#include "absl/strings/str_format.h"

namespace d2delta::modbus::internal {

BusErrorKind ClassifyBusError(int errnum) {
  if (errnum == ETIMEDOUT) return BusErrorKind::kTimeout;
  if (errnum >= EMBXILFUN && errnum <= EMBXGTAR) {
    return BusErrorKind::kException;
  }
  if (errnum == EMBBADCRC) return BusErrorKind::kCrc;
  return BusErrorKind::kOther;
}

bool IsConnectionLost(int errnum) {
  switch (errnum) {
    case ECONNRESET:
    case ECONNREFUSED:
    case ECONNABORTED:
    case EPIPE:
    case ENOTCONN:
    case EBADF:
    case EIO:
    case ENETDOWN:
    case ENETUNREACH:
    case EHOSTUNREACH:
      return true;
    default:
      return false;
  }
}

std::string FormatBusError(const char* drive, const char* op,
                           const char* register_name, int address, int errnum) {
  return absl::StrFormat("%s %s %s (0x%04X): %s", drive, op, register_name,
                         address, modbus_strerror(errnum));
}

void BusLog::RecordRequestError(const char* drive, const char* op,
                                const char* register_name, int address,
                                int errnum) {
  std::string message =
      FormatBusError(drive, op, register_name, address, errnum);
  std::lock_guard<std::mutex> lock(mu_);
  switch (ClassifyBusError(errnum)) {
    case BusErrorKind::kTimeout:
      ++d_.timeouts;
      break;
    case BusErrorKind::kException:
      ++d_.exceptions;
      break;
    case BusErrorKind::kCrc:
      ++d_.crc_errors;
      break;
    case BusErrorKind::kOther:
      ++d_.other_errors;
      break;
  }
  d_.last_error = std::move(message);
}

void BusLog::RecordOtherError(const std::string& message) {
  std::lock_guard<std::mutex> lock(mu_);
  ++d_.other_errors;
  d_.last_error = message;
}

void BusLog::RecordCycle(double seconds) {
  std::lock_guard<std::mutex> lock(mu_);
  ++d_.cycles;
  cycle_time_sum_s_ += seconds;
  d_.cycle_time_mean_s = cycle_time_sum_s_ / static_cast<double>(d_.cycles);
  d_.cycle_time_max_s = std::max(d_.cycle_time_max_s, seconds);
}

void BusLog::RecordReconnect() {
  std::lock_guard<std::mutex> lock(mu_);
  ++d_.reconnects;
}

void BusLog::SetDriveErrorCode(int drive, uint16_t code) {
  std::lock_guard<std::mutex> lock(mu_);
  d_.drive_error_code[drive] = code;
}

void BusLog::Clear() {
  std::lock_guard<std::mutex> lock(mu_);
  d_ = BusDiagnostics{};
  cycle_time_sum_s_ = 0.0;
}

BusDiagnostics BusLog::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return d_;
}

}  // namespace d2delta::modbus::internal
