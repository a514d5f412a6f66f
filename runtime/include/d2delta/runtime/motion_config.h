#ifndef D2DELTA_RUNTIME_MOTION_CONFIG_H_
#define D2DELTA_RUNTIME_MOTION_CONFIG_H_

// Internal: the `motion` section of the configuration.

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/config_yaml/yaml_message.h"
#include "d2delta/runtime/config.h"

namespace d2delta::runtime {

using config_yaml::DurationNs;
using config_yaml::KeyError;

/// Fills settings->motion from the config (defaults for
/// unset keys; settings->geometry must be resolved already). @return
/// INVALID_ARGUMENT naming the key ("motion.cycle_hz") and the rule.
absl::Status ResolveMotionSettings(const config::v1::ServerConfig& config,
                                   absl::string_view source,
                                   ServerSettings* settings);

/// The request's limits over the configured ceiling: unset fields take the
/// ceiling. @return OUT_OF_RANGE naming the field above the ceiling,
/// INVALID_ARGUMENT for a non-finite or non-positive one.
absl::StatusOr<core::MotionLimits> MergeLimits(
    const v1::MotionLimits& request, const core::MotionLimits& ceiling);

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_MOTION_CONFIG_H_
