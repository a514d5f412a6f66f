#ifndef D2DELTA_MODBUS_MODBUS_REGISTRATION_H_
#define D2DELTA_MODBUS_MODBUS_REGISTRATION_H_

/// @file
/// The servo drives over Modbus as a registered backend: "modbus",
/// configured by the top-level `modbus:` section
/// (d2delta/config/v1/modbus_config.proto; docs/backends.md).

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/modbus/modbus_backend.h"

namespace d2delta::modbus {

/// The backend's options from `config.section` (unset keys: the defaults
/// of docs/backends.md; theta4's unit id 2), validated.
/// @return INVALID_ARGUMENT "SOURCE: modbus.KEY: RULE" (SOURCE is
///   config.section_source), e.g. "modbus.theta4.unit_id".
absl::StatusOr<ModbusBackendOptions> ModbusOptionsFromConfig(
    const core::BackendConfig& config);

/// Registers "modbus". @return ALREADY_EXISTS if the name is taken.
absl::Status RegisterModbusBackend(core::BackendRegistry* registry);

}  // namespace d2delta::modbus

#endif  // D2DELTA_MODBUS_MODBUS_REGISTRATION_H_
