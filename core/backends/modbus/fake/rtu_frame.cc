#include "rtu_frame.h"

#include <cstddef>
#include <cstdint>

namespace d2delta::modbus::fake_internal {

uint16_t Crc16(const uint8_t* data, size_t length) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < length; ++i) {
    crc = static_cast<uint16_t>(crc ^ data[i]);
    for (int bit = 0; bit < 8; ++bit) {
      const bool lsb = (crc & 1u) != 0;
      crc = static_cast<uint16_t>(crc >> 1);
      if (lsb) crc = static_cast<uint16_t>(crc ^ 0xA001u);
    }
  }
  return crc;
}

bool RtuCrcOk(const uint8_t* frame, size_t length) {
  if (length < 4) return false;
  const uint16_t crc = Crc16(frame, length - 2);
  return frame[length - 2] == (crc & 0xFFu) && frame[length - 1] == (crc >> 8);
}

int RtuRequestLength(const uint8_t* frame, size_t available) {
  constexpr int kCrc = 2;
  if (available < 2) return 0;
  switch (frame[1]) {
    case 0x01:  // Read coils ... write single register: fixed 4 data bytes.
    case 0x02:
    case 0x03:
    case 0x04:
    case 0x05:
    case 0x06:
      return 6 + kCrc;
    case 0x0F:  // Write multiple coils / registers: byte count at 6.
    case 0x10:
      if (available < 7) return 0;
      return 7 + frame[6] + kCrc;
    case 0x16:  // Mask write register.
      return 8 + kCrc;
    case 0x17:  // Read/write multiple registers: byte count at 10.
      if (available < 11) return 0;
      return 11 + frame[10] + kCrc;
    default:
      return -1;
  }
}

}  // namespace d2delta::modbus::fake_internal
