#ifndef D2DELTA_SERVER_SRC_MODBUS_CONFIG_H_
#define D2DELTA_SERVER_SRC_MODBUS_CONFIG_H_

// Internal: the `modbus` section of the configuration (docs/backends.md).

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/server/config.h"

namespace d2delta::server {

/// Fills settings->modbus from the config (defaults for unset keys) and
/// validates it when the backend is "modbus" or the section is present.
/// @return INVALID_ARGUMENT naming the key ("modbus.theta4.unit_id").
absl::Status ResolveModbusSettings(const config::v1::ServerConfig& config,
                                   absl::string_view source,
                                   ServerSettings* settings);

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_SRC_MODBUS_CONFIG_H_
