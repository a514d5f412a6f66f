#ifndef D2DELTA_CORE_SRC_MOTION_MATH_H_
#define D2DELTA_CORE_SRC_MOTION_MATH_H_

// Internal: velocity maps for the control loop (no status, no allocation)
// and the joint-path derivatives the time parameterisation needs.

#include "absl/status/statusor.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/tool_path.h"
#include "d2delta/core/types.h"

namespace d2delta::core::internal {

/// q_dot from o_dot through J_o o_dot = J_q q_dot (J_q is diagonal).
/// @return false within 1e-7 (relative) of a Type-1 singularity.
bool JointVelocityOf(const RobotGeometry& geometry, const Configuration& pose,
                     ToolVelocity tool_velocity, JointRates* out);

/// o_dot from q_dot. @return false within 1e-7 (relative) of a Type-2
/// singularity.
bool ToolVelocityOf(const RobotGeometry& geometry, const Configuration& pose,
                    JointRates joint_velocity, ToolVelocity* out);

/// dq/ds and d2q/ds2 of the joints along a tool path at one point (unit
/// speed, no path acceleration), and the path's curvature there.
struct PathDerivatives {
  double q1[2] = {0.0, 0.0};  // rad/mm
  double q2[2] = {0.0, 0.0};  // rad/mm^2
  double curvature_per_mm = 0.0;
};
absl::StatusOr<PathDerivatives> JointPathDerivatives(
    const RobotGeometry& geometry, const PathPoint& point);

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_MOTION_MATH_H_
