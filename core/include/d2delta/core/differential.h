#ifndef D2DELTA_CORE_DIFFERENTIAL_H_
#define D2DELTA_CORE_DIFFERENTIAL_H_

/// @file
/// Differential kinematics: Jacobians and the velocity/acceleration maps
/// between joint and tool space, both ways (the paper's "motion parameters:
/// displacement, speed, acceleration").
///
/// Differentiating the two distal-link constraints |o - F'|^2 = L2^2 and
/// |o - C'|^2 = L3^2 gives J_o * o_dot = J_q * theta_dot with
///   J_o = [ (o - F')^T ; (o - C')^T ]                      (mm)
///   J_q = diag((o - F') . dF/dtheta1, (o - C') . dC/dtheta4) (mm^2/rad)
/// and the tool Jacobian J = J_o^-1 J_q (mm/rad): o_dot = J theta_dot.
/// det J_q = 0 is a Type-1 (serial) singularity, det J_o = 0 a Type-2
/// (parallel) one.

#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// A 2x2 matrix, row-major: [m00 m01; m10 m11].
struct Matrix2 {
  double m00 = 0.0, m01 = 0.0, m10 = 0.0, m11 = 0.0;

  double Determinant() const { return m00 * m11 - m01 * m10; }
  friend Matrix2 operator*(const Matrix2& a, const Matrix2& b) {
    return {a.m00 * b.m00 + a.m01 * b.m10, a.m00 * b.m01 + a.m01 * b.m11,
            a.m10 * b.m00 + a.m11 * b.m10, a.m10 * b.m01 + a.m11 * b.m11};
  }
};

/// Ratio of the largest to the smallest singular value; +inf when singular.
double ConditionNumber(const Matrix2& m);

/// The constraint Jacobians of one configuration (see the file comment).
struct ConstraintJacobians {
  Matrix2 j_o_mm;           ///< Rows (o - F')^T and (o - C')^T.
  Matrix2 j_q_mm2_per_rad;  ///< Diagonal.
};

/// J_o and J_q of `pose`. Always defined (no inverse is taken).
ConstraintJacobians ComputeConstraintJacobians(const RobotGeometry& geometry,
                                               const Configuration& pose);

/// The tool Jacobian d o / d theta (mm/rad) of `pose`.
/// @return OUT_OF_RANGE at a Type-2 singularity (det J_o = 0 relative to the
///   link lengths, i.e. within 1e-7 rad of collinear distal links), where the
///   tool velocity is not determined by the joints.
absl::StatusOr<Matrix2> ToolJacobian(const RobotGeometry& geometry,
                                     const Configuration& pose);

/// FK followed by ToolJacobian. @return as ForwardKinematics, then as above.
absl::StatusOr<Matrix2> ToolJacobian(const RobotGeometry& geometry,
                                     JointAngles joints);

/// Condition number of the tool Jacobian, computed from adj(J_o) J_q so it is
/// finite everywhere except exactly on a singularity (+inf there).
double ToolJacobianConditionNumber(const RobotGeometry& geometry,
                                   const Configuration& pose);

/// Joint-space motion: position, rate and acceleration of both joints.
struct JointMotion {
  JointAngles position;
  JointRates velocity;
  JointAccelerations acceleration;
};

/// Tool-space motion: position, velocity and acceleration of o.
struct ToolMotion {
  ToolPoint position;
  ToolVelocity velocity;
  ToolAcceleration acceleration;
};

/// Joint motion -> tool motion, in the geometry's assembly mode.
/// a = J q_ddot + J_dot q_dot, evaluated from the second derivative of the
/// constraints (no finite differences).
/// @return as ForwardKinematics; OUT_OF_RANGE at a Type-2 singularity;
///   INVALID_ARGUMENT for non-finite rates or accelerations.
absl::StatusOr<ToolMotion> ForwardMotion(const RobotGeometry& geometry,
                                         const JointMotion& joint_motion);

/// Tool motion -> joint motion, in the geometry's working mode. Reach is
/// checked; joint limits are not (CheckJointLimits).
/// @return as InverseKinematics(geometry, tool, mode); OUT_OF_RANGE at a
///   Type-1 singularity (within 1e-7 rad), where joint rates are unbounded.
absl::StatusOr<JointMotion> InverseMotion(const RobotGeometry& geometry,
                                          const ToolMotion& tool_motion);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_DIFFERENTIAL_H_
