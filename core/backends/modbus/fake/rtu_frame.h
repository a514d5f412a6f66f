#ifndef D2DELTA_MODBUS_FAKE_RTU_FRAME_H_
#define D2DELTA_MODBUS_FAKE_RTU_FRAME_H_

/// @file
/// Internal to the fake drive: framing of Modbus RTU requests read off a
/// serial line. libmodbus 3.1.6 only lets a server context receive for one
/// unit id, so a line with several fake drives reads its frames itself and
/// lets modbus_reply answer them.

#include <cstddef>
#include <cstdint>

namespace d2delta::modbus::fake_internal {

/// The Modbus CRC-16 (polynomial 0xA001 reflected, initial 0xFFFF); on the
/// wire its low byte comes first.
uint16_t Crc16(const uint8_t* data, size_t length);

/// True if the frame's last two bytes are the CRC of the others.
bool RtuCrcOk(const uint8_t* frame, size_t length);

/// The length (CRC included) of the request frame that starts at `frame`
/// (unit id, function code, ...), given `available` bytes of it: 0 if more
/// bytes are needed to tell, -1 for a function code whose request length
/// this does not know.
int RtuRequestLength(const uint8_t* frame, size_t available);

}  // namespace d2delta::modbus::fake_internal

#endif  // D2DELTA_MODBUS_FAKE_RTU_FRAME_H_
