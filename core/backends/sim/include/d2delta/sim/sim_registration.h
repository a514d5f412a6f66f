#ifndef D2DELTA_SIM_SIM_REGISTRATION_H_
#define D2DELTA_SIM_SIM_REGISTRATION_H_

/// @file
/// The simulated robot as a registered backend: "sim", configured by the
/// top-level `sim:` section (d2delta/config/v1/sim_config.proto). The
/// simulator itself is the core's (d2delta/core/sim_backend.h), so the
/// core's own tests run on it without protobuf.

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/core/sim_backend.h"

namespace d2delta::sim {

/// The simulator's options from `config.section` (unset keys: SimOptions'
/// defaults; the start: the section's initial_position, else
/// config.rest_position, else (0, 0) rad).
/// @return INVALID_ARGUMENT "SOURCE: sim.KEY: RULE" (SOURCE is
///   config.section_source) for an unknown key, a wrong type or a value
///   SimOptions::Validate refuses.
absl::StatusOr<core::SimOptions> SimOptionsFromConfig(
    const core::BackendConfig& config);

/// Registers "sim". @return ALREADY_EXISTS if the name is taken.
absl::Status RegisterSimBackend(core::BackendRegistry* registry);

}  // namespace d2delta::sim

#endif  // D2DELTA_SIM_SIM_REGISTRATION_H_
