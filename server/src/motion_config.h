#ifndef D2DELTA_SERVER_SRC_MOTION_CONFIG_H_
#define D2DELTA_SERVER_SRC_MOTION_CONFIG_H_

// Internal: the `motion` and `sim` sections of the configuration, and the
// helpers every section uses.

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/config/v1/server_config.pb.h"
#include "d2delta/server/config.h"

namespace d2delta::server {

/// INVALID_ARGUMENT "source: section.field: message" with the key as the
/// error's field, from a core status naming `field`.
absl::Status KeyError(absl::string_view source, absl::string_view section,
                      const absl::Status& status);
int64_t DurationNs(const google::protobuf::Duration& d);

/// Fills settings->motion and settings->sim from the config (defaults for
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

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_SRC_MOTION_CONFIG_H_
