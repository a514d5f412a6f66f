#ifndef D2DELTA_CORE_KINEMATICS_H_
#define D2DELTA_CORE_KINEMATICS_H_

/// @file
/// Position kinematics of the D2: forward (joint angles -> tool point, both
/// assembly modes) and inverse (tool point -> joint angles, four working
/// modes). Pure functions of (geometry, input). Conventions:
/// docs/kinematics.md.

#include <array>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// The whole mechanism in one pose (robot frame, mm; angles in rad).
struct Configuration {
  JointAngles joints;    ///< theta_joint, as given or as solved.
  ToolPoint tool;        ///< o, midpoint of ED.
  Point2Mm elbow_left;   ///< F.
  Point2Mm elbow_right;  ///< C.
  Point2Mm end_left;     ///< E = o - (L6/2, 0).
  Point2Mm end_right;    ///< D = o + (L6/2, 0).
  /// Passive angles as in the paper's eq. (2)/(3) with the corrected signs:
  /// E - F = L2 (cos theta2, -sin theta2), D - C = L3 (-cos theta3, -sin
  /// theta3).
  double theta2_rad = 0.0;
  double theta3_rad = 0.0;
  /// Modes of this configuration, from the cross-product signs.
  AssemblyMode assembly_mode = AssemblyMode::kDown;
  WorkingMode working_mode;
};

/// Forward kinematics in the geometry's assembly mode.
/// @return OUT_OF_RANGE when the distal circles do not meet (the message says
///   by how many mm), INVALID_ARGUMENT for a non-finite angle. Never NaN.
absl::StatusOr<Configuration> ForwardKinematics(const RobotGeometry& geometry,
                                                JointAngles joints);

/// Forward kinematics in a chosen assembly mode. Joint limits are not checked
/// (see CheckJointLimits); FK of any finite angle pair is defined.
absl::StatusOr<Configuration> ForwardKinematics(const RobotGeometry& geometry,
                                                JointAngles joints,
                                                AssemblyMode assembly_mode);

/// The mechanism for joint angles `joints` whose tool point is `tool`
/// (e.g. from IK): fills elbows, passive angles and modes. No checks.
Configuration ConfigurationOf(const RobotGeometry& geometry, JointAngles joints,
                              ToolPoint tool);

/// Checks the joint limits. @return OUT_OF_RANGE naming the joint, the value,
/// the limit and the excess ("theta1_rad = 1.2 exceeds upper limit 0.785398
/// by 0.414602"), INVALID_ARGUMENT for a non-finite angle.
absl::Status CheckJointLimits(const RobotGeometry& geometry,
                              JointAngles joints);

/// Inverse kinematics in the geometry's working mode, checked: the point must
/// be reachable by both arms, the solution inside the joint limits and in the
/// geometry's assembly mode (else reaching it would need a mode change).
/// Angles are reported in [mid - pi, mid + pi) of each joint's range.
/// @return INVALID_ARGUMENT for non-finite input; OUT_OF_RANGE with the reason
///   (which arm cannot reach and by how many mm; which joint limit and by how
///   much; wrong assembly mode) otherwise.
absl::StatusOr<JointAngles> InverseKinematics(const RobotGeometry& geometry,
                                              ToolPoint tool);

/// Inverse kinematics in a chosen working mode. Only reach is checked: neither
/// joint limits nor assembly mode (use CheckJointLimits / ConfigurationOf).
absl::StatusOr<JointAngles> InverseKinematics(const RobotGeometry& geometry,
                                              ToolPoint tool,
                                              WorkingMode working_mode);

/// One inverse-kinematics solution with its checks.
struct IkSolution {
  WorkingMode working_mode;
  JointAngles joints;
  AssemblyMode assembly_mode = AssemblyMode::kDown;  ///< Of the resulting pose.
  bool within_limits = false;
};

/// All solutions: one per working mode (a point on a Type-1 boundary yields
/// coincident solutions, still listed per mode), in kAllWorkingModes order.
struct AllIkSolutions {
  int count = 0;
  std::array<IkSolution, 4> solutions;
};

/// All inverse-kinematics solutions. @return OUT_OF_RANGE when an arm cannot
/// reach the point at all (then no mode has a solution), INVALID_ARGUMENT for
/// non-finite input.
absl::StatusOr<AllIkSolutions> InverseKinematicsAll(
    const RobotGeometry& geometry, ToolPoint tool);

/// Validates that a value is finite; `field` names it in the message.
absl::Status CheckFinite(const char* field, double value);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_KINEMATICS_H_
