#ifndef D2DELTA_CORE_SRC_CONSTRAINT_MODEL_H_
#define D2DELTA_CORE_SRC_CONSTRAINT_MODEL_H_

// Internal: the workspace as a set of scalar constraints g_k(o) >= 0 on the
// tool point, each with a provable bound on how fast it can change along a
// unit-speed path. Reachability and the certified path checks are built on it.
//
// Constraints, for the configured modes and margins (docs/kinematics.md):
//  - reach annuli: r_L = |E - A| in [r_min(m1), r_max(m1)], same for r_R =
//    |D - B|. The interior elbow angle gamma follows from r by the law of
//    cosines, and the Type-1 distance is min(gamma, pi - gamma), so "Type-1
//    distance >= m1" is exactly this annulus. Distances: 1-Lipschitz in o.
//  - joint limits on theta1(o), theta4(o) in the configured working mode:
//    |d theta1 / d o| = 1 / (L1 sin psi_L), psi_L the left Type-1 angle.
//  - Type 2 and assembly mode: phi = s_asm * signed angle from (o - F') to
//    (o - C') must lie in [m2, pi - m2]; its sign is the assembly mode, and
//    |d phi / d o| <= (1 + 1/sin psi_L)/L2 + (1 + 1/sin psi_R)/L3.

#include <array>

#include "d2delta/core/geometry.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/types.h"

namespace d2delta::core::internal {

enum Constraint {
  kLeftReachOuter = 0,  // mm
  kLeftReachInner,      // mm
  kRightReachOuter,     // mm
  kRightReachInner,     // mm
  kTheta1Min,           // rad
  kTheta1Max,           // rad
  kTheta4Min,           // rad
  kTheta4Max,           // rad
  kType2,               // rad (also the assembly mode)
  kNumConstraints
};

/// The state of one tool point with respect to all constraints.
struct PointState {
  ToolPoint tool;
  double r_left_mm = 0.0;   // |E - A|
  double r_right_mm = 0.0;  // |D - B|
  bool arms_reach = false;  // IK exists in the configured working mode
  JointAngles joints;       // valid when arms_reach
  double phi_rad = 0.0;     // s_asm * signed angle (o - F') -> (o - C')
  std::array<double, kNumConstraints> g{};  // margins, >= 0 when satisfied
};

class ConstraintModel {
 public:
  /// @pre margins.Validate().ok().
  ConstraintModel(const RobotGeometry& geometry,
                  const SingularityMargins& margins);

  PointState Evaluate(ToolPoint tool) const;

  /// Lower bound of sin(Type-1 angle) of one arm over every point whose reach
  /// distance lies in [r_lo, r_hi] (clipped to the margin annulus).
  /// `slack_mm` widens the annulus (a path may run that far beyond it).
  double MinSinType1Left(double r_lo, double r_hi, double slack_mm = 0.0) const;
  double MinSinType1Right(double r_lo, double r_hi,
                          double slack_mm = 0.0) const;

  /// Lipschitz constants (per mm of path) of each constraint over a stretch of
  /// path on which the reach annuli hold and the arms' reach distances stay in
  /// the given ranges. Annuli: 1.
  std::array<double, kNumConstraints> Lipschitz(double sin_left,
                                                double sin_right) const;

  const RobotGeometry& geometry() const { return geometry_; }
  const SingularityMargins& margins() const { return margins_; }
  double left_r_min_mm() const { return left_r_min_; }
  double left_r_max_mm() const { return left_r_max_; }
  double right_r_min_mm() const { return right_r_min_; }
  double right_r_max_mm() const { return right_r_max_; }

 private:
  RobotGeometry geometry_;
  SingularityMargins margins_;
  double left_r_min_, left_r_max_, right_r_min_, right_r_max_;
};

/// Field-style name of a constraint ("left reach (outer)", "theta1 lower
/// limit", ...) and the unit of its margin ("mm" or "rad").
const char* ConstraintName(Constraint c);
const char* ConstraintUnit(Constraint c);

/// The edge distances of d2delta/core/edges.h in the unit of `c`.
double EdgeHoldMargin(Constraint c);
double EdgeZone(Constraint c);
double EdgePathTolerance(Constraint c);

/// Unit vector of the tool's motion that increases g_c fastest at `tool`
/// (central differences), robot frame; (0, 0) where g_c is not defined
/// around `tool`.
Point2Mm InwardDirection(const ConstraintModel& model, Constraint c,
                         ToolPoint tool);

/// What moving inward from edge `c` means for the joints ("theta1
/// increasing"), or "" where no single joint says it.
const char* InwardJointHint(Constraint c);

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_CONSTRAINT_MODEL_H_
