#ifndef D2DELTA_CORE_GEOMETRY_H_
#define D2DELTA_CORE_GEOMETRY_H_

/// @file
/// The robot's geometry as a validated value type: link lengths, joint limits,
/// calibrated joint zero offsets and the assembly/working mode in use.

#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// Joint limits in joint coordinates (theta_joint, as the backend reports
/// them), because the mechanical stops are fixed with respect to the drive, not
/// with respect to our calibrated model. Inclusive intervals.
struct JointLimits {
  double theta1_min_rad = 0.0;
  double theta1_max_rad = 0.0;
  double theta4_min_rad = 0.0;
  double theta4_max_rad = 0.0;
};

/// Everything that describes one robot, unvalidated. Defaults are the paper's
/// fitted geometry (docs/kinematics.md): L1 = L4 = 57.927, L2 = L3 = 151.744,
/// L5 = 71.112, L6 = 40 mm; theta1 in [-pi/2, pi/4], theta4 in [-pi/4, pi/2];
/// assembly mode down; both elbows out.
struct GeometrySpec {
  double l1_mm = 57.927;   ///< Left active arm AF.
  double l2_mm = 151.744;  ///< Left distal link FE.
  double l3_mm = 151.744;  ///< Right distal link CD.
  double l4_mm = 57.927;   ///< Right active arm BC.
  double l5_mm = 71.112;   ///< Base bar AB.
  double l6_mm = 40.0;  ///< End-effector bar ED (only L5 - L6 is observable).
  JointLimits limits = {-1.5707963267948966, 0.7853981633974483,
                        -0.7853981633974483, 1.5707963267948966};
  /// Calibrated zero offsets: theta = theta_joint + offset.
  double theta1_offset_rad = 0.0;
  double theta4_offset_rad = 0.0;
  AssemblyMode assembly_mode = AssemblyMode::kDown;
  WorkingMode working_mode = {ElbowMode::kOut, ElbowMode::kOut};
};

/// A validated robot geometry. Instances only come from Create() or Default(),
/// so every RobotGeometry satisfies the invariants listed at Create().
/// Cheap to copy (plain doubles); derived constants are cached.
class RobotGeometry {
 public:
  /// Validates `spec` and builds the geometry.
  /// Rules (each violation names field, value and rule):
  ///  - every length is finite and > 0;
  ///  - every limit and offset is finite; min < max for each joint; a joint's
  ///    range spans less than one turn (2 pi); |offset| <= pi;
  ///  - the mechanism assembles, in the configured assembly and working modes,
  ///    somewhere inside the joint limits (checked on a 65 x 65 joint grid).
  /// @return the geometry, or INVALID_ARGUMENT naming the first broken rule.
  static absl::StatusOr<RobotGeometry> Create(const GeometrySpec& spec);

  /// The paper's fitted geometry (GeometrySpec's defaults). Never fails.
  static RobotGeometry Default();

  const GeometrySpec& spec() const { return spec_; }
  double l1_mm() const { return spec_.l1_mm; }
  double l2_mm() const { return spec_.l2_mm; }
  double l3_mm() const { return spec_.l3_mm; }
  double l4_mm() const { return spec_.l4_mm; }
  double l5_mm() const { return spec_.l5_mm; }
  double l6_mm() const { return spec_.l6_mm; }
  const JointLimits& limits() const { return spec_.limits; }
  AssemblyMode assembly_mode() const { return spec_.assembly_mode; }
  WorkingMode working_mode() const { return spec_.working_mode; }

  /// Base pivots A = (-L5/2, 0) and B = (L5/2, 0).
  Point2Mm a() const { return {-0.5 * spec_.l5_mm, 0.0}; }
  Point2Mm b() const { return {0.5 * spec_.l5_mm, 0.0}; }

  /// Kinematic angle of a joint coordinate: theta = theta_joint + offset.
  double Theta1FromJoint(double theta1_joint_rad) const {
    return theta1_joint_rad + spec_.theta1_offset_rad;
  }
  double Theta4FromJoint(double theta4_joint_rad) const {
    return theta4_joint_rad + spec_.theta4_offset_rad;
  }

  /// Centre of each joint's range; IK reports angles in [mid - pi, mid + pi).
  double theta1_mid_rad() const { return theta1_mid_rad_; }
  double theta4_mid_rad() const { return theta4_mid_rad_; }

  /// A copy with other modes. The copy is re-validated (a mode may not
  /// assemble inside the limits). @return INVALID_ARGUMENT as for Create().
  absl::StatusOr<RobotGeometry> WithModes(AssemblyMode assembly,
                                          WorkingMode working) const;

  /// One line such as "L1=57.927 L2=151.744 ... assembly=down working=out/out".
  std::string DebugString() const;

 private:
  explicit RobotGeometry(const GeometrySpec& spec);

  GeometrySpec spec_;
  double theta1_mid_rad_ = 0.0;
  double theta4_mid_rad_ = 0.0;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_GEOMETRY_H_
