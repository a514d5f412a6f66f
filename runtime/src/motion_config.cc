#include "d2delta/runtime/motion_config.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"

namespace d2delta::runtime {

absl::StatusOr<core::MotionLimits> MergeLimits(
    const v1::MotionLimits& r, const core::MotionLimits& ceiling) {
  core::MotionLimits l = ceiling;
  if (r.has_tool_speed_mm_per_s())
    l.tool_speed_mm_per_s = r.tool_speed_mm_per_s();
  if (r.has_tool_acceleration_mm_per_s2())
    l.tool_acceleration_mm_per_s2 = r.tool_acceleration_mm_per_s2();
  if (r.has_tool_jerk_mm_per_s3())
    l.tool_jerk_mm_per_s3 = r.tool_jerk_mm_per_s3();
  if (r.has_joint_velocity_rad_per_s())
    l.joint_velocity_rad_per_s = r.joint_velocity_rad_per_s();
  if (r.has_joint_acceleration_rad_per_s2())
    l.joint_acceleration_rad_per_s2 = r.joint_acceleration_rad_per_s2();
  if (r.has_joint_jerk_rad_per_s3())
    l.joint_jerk_rad_per_s3 = r.joint_jerk_rad_per_s3();
  if (absl::Status s = ceiling.Contains(l); !s.ok()) return s;
  return l;
}

absl::Status ResolveMotionSettings(const config::v1::ServerConfig& config,
                                   absl::string_view source,
                                   ServerSettings* settings) {
  MotionSettings& m = settings->motion;
  const config::v1::Motion& c = config.motion();
  if (c.has_cycle_hz()) m.controller.cycle_hz = c.cycle_hz();
  if (c.has_following_error_rad())
    m.controller.following_error_rad = c.following_error_rad();
  if (c.has_realtime_priority())
    m.controller.realtime_priority = c.realtime_priority();
  if (c.has_speed_override_max_rate_per_s()) {
    m.controller.speed_override.max_rate_per_s =
        c.speed_override_max_rate_per_s();
  }
  if (c.has_speed_override_max_rate_change_per_s2()) {
    m.controller.speed_override.max_rate_change_per_s2 =
        c.speed_override_max_rate_change_per_s2();
  }
  if (absl::Status s = m.controller.Validate(); !s.ok()) {
    return KeyError(source, "motion", s);
  }
  if (c.has_lease_ttl()) {
    m.lease_ttl_ns = DurationNs(c.lease_ttl());
    if (m.lease_ttl_ns <= 0) {
      return KeyError(
          source, "motion",
          util::WithErrorInfo(absl::InvalidArgumentError("must be > 0"),
                              util::kReasonInvalidValue, "lease_ttl"));
    }
  }
  // Unset limit fields keep the built-in defaults; set ones are the new
  // ceiling (validated, no ceiling above them).
  core::MotionLimits big;
  big.tool_speed_mm_per_s = big.tool_acceleration_mm_per_s2 =
      big.tool_jerk_mm_per_s3 = big.joint_velocity_rad_per_s =
          big.joint_acceleration_rad_per_s2 = big.joint_jerk_rad_per_s3 = 1e300;
  v1::MotionLimits requested = c.limits();
  absl::StatusOr<core::MotionLimits> merged = MergeLimits(requested, big);
  if (!merged.ok()) return KeyError(source, "motion.limits", merged.status());
  const core::MotionLimits defaults;
  m.limits = *merged;
  if (!requested.has_tool_speed_mm_per_s())
    m.limits.tool_speed_mm_per_s = defaults.tool_speed_mm_per_s;
  if (!requested.has_tool_acceleration_mm_per_s2())
    m.limits.tool_acceleration_mm_per_s2 = defaults.tool_acceleration_mm_per_s2;
  if (!requested.has_tool_jerk_mm_per_s3())
    m.limits.tool_jerk_mm_per_s3 = defaults.tool_jerk_mm_per_s3;
  if (!requested.has_joint_velocity_rad_per_s())
    m.limits.joint_velocity_rad_per_s = defaults.joint_velocity_rad_per_s;
  if (!requested.has_joint_acceleration_rad_per_s2())
    m.limits.joint_acceleration_rad_per_s2 =
        defaults.joint_acceleration_rad_per_s2;
  if (!requested.has_joint_jerk_rad_per_s3())
    m.limits.joint_jerk_rad_per_s3 = defaults.joint_jerk_rad_per_s3;
  if (c.has_records_kept()) m.records_kept = c.records_kept();
  if (c.has_record_max_samples()) m.record_max_samples = c.record_max_samples();
  if (m.records_kept < 1 || m.records_kept > 1000) {
    return KeyError(
        source, "motion",
        util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                m.records_kept, " must be in [1, 1000]")),
                            util::kReasonInvalidValue, "records_kept"));
  }
  if (m.record_max_samples < 100 || m.record_max_samples > 10'000'000) {
    return KeyError(source, "motion",
                    util::WithErrorInfo(
                        absl::InvalidArgumentError(absl::StrCat(
                            m.record_max_samples, " must be in [100, 1e7]")),
                        util::kReasonInvalidValue, "record_max_samples"));
  }
  if (c.jog().has_timeout()) {
    m.jog_timeout_ns = DurationNs(c.jog().timeout());
    if (m.jog_timeout_ns < 10'000'000 || m.jog_timeout_ns > 5'000'000'000) {
      return KeyError(
          source, "motion.jog",
          util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                  static_cast<double>(m.jog_timeout_ns) * 1e-9,
                                  " s must be in [0.01 s, 5 s]")),
                              util::kReasonInvalidValue, "timeout"));
    }
  }
  if (c.jog().has_speed_fraction()) {
    m.jog_speed_fraction = c.jog().speed_fraction();
    if (!(m.jog_speed_fraction > 0.0 && m.jog_speed_fraction <= 1.0)) {
      return KeyError(
          source, "motion.jog",
          util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                  m.jog_speed_fraction, " must be in (0, 1]")),
                              util::kReasonInvalidValue, "speed_fraction"));
    }
  }
  // Unset: on when the backend injects faults (decided when it exists).
  if (c.has_debug_service()) m.debug_service = c.debug_service();

  return absl::OkStatus();
}

}  // namespace d2delta::runtime
