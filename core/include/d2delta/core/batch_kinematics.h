#ifndef D2DELTA_CORE_BATCH_KINEMATICS_H_
#define D2DELTA_CORE_BATCH_KINEMATICS_H_

/// @file
/// Forward and inverse kinematics for many points in one call, with the same
/// checks as the scalar functions but a compact status per point instead of a
/// message (the scalar call on that point gives the full message). The IK
/// kernel is written so the compiler vectorises it with portable flags.

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// Per-point outcome of a batch call.
enum class BatchStatus : uint8_t {
  kOk = 0,
  kNotFinite,     ///< An input coordinate is NaN or infinite.
  kUnreachable,   ///< An arm cannot reach (IK) / circles do not meet (FK).
  kJointLimit,    ///< IK solution beyond a joint limit.
  kAssemblyMode,  ///< IK solution only in the other assembly mode.
};
const char* ToString(BatchStatus s);

/// Checked IK in the geometry's modes for every point, like
/// InverseKinematics(geometry, tool). `joints[i]` is meaningful when
/// `status[i]` is kOk, kJointLimit or kAssemblyMode (the solution found), and
/// zero otherwise. Results agree with the scalar call to 1e-12 rad.
/// @return INVALID_ARGUMENT if the spans' sizes differ; per-point problems
///   are reported in `status`, never as an error of the call.
absl::Status InverseKinematicsBatch(const RobotGeometry& geometry,
                                    absl::Span<const ToolPoint> tools,
                                    absl::Span<JointAngles> joints,
                                    absl::Span<BatchStatus> status);

/// The same on columns (structure of arrays), e.g. straight from a request's
/// packed arrays into a response's: all spans of equal length.
/// @return INVALID_ARGUMENT if the sizes differ.
absl::Status InverseKinematicsBatch(const RobotGeometry& geometry,
                                    absl::Span<const double> x_mm,
                                    absl::Span<const double> y_mm,
                                    absl::Span<double> theta1_rad,
                                    absl::Span<double> theta4_rad,
                                    absl::Span<BatchStatus> status);

/// FK in the geometry's assembly mode for every joint pair. kUnreachable when
/// the distal circles do not meet. Joint limits are not checked.
absl::Status ForwardKinematicsBatch(const RobotGeometry& geometry,
                                    absl::Span<const JointAngles> joints,
                                    absl::Span<ToolPoint> tools,
                                    absl::Span<BatchStatus> status);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_BATCH_KINEMATICS_H_
