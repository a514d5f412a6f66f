#include "motion_math.h"

#include <cmath>

namespace d2delta::core::internal {
namespace {
// Same relative threshold as the Jacobian functions' "on a singularity".
constexpr double kSingularRelative = 1e-7;
}  // namespace

bool JointVelocityOf(const RobotGeometry& geometry, const Configuration& pose,
                     ToolVelocity v, JointRates* out) {
  const ConstraintJacobians j = ComputeConstraintJacobians(geometry, pose);
  const double s1 = kSingularRelative * geometry.l1_mm() * geometry.l2_mm();
  const double s4 = kSingularRelative * geometry.l4_mm() * geometry.l3_mm();
  if (!(std::fabs(j.j_q_mm2_per_rad.m00) > s1) ||
      !(std::fabs(j.j_q_mm2_per_rad.m11) > s4)) {
    return false;
  }
  out->theta1_rad_per_s =
      (j.j_o_mm.m00 * v.vx_mm_per_s + j.j_o_mm.m01 * v.vy_mm_per_s) /
      j.j_q_mm2_per_rad.m00;
  out->theta4_rad_per_s =
      (j.j_o_mm.m10 * v.vx_mm_per_s + j.j_o_mm.m11 * v.vy_mm_per_s) /
      j.j_q_mm2_per_rad.m11;
  return true;
}

bool ToolVelocityOf(const RobotGeometry& geometry, const Configuration& pose,
                    JointRates q, ToolVelocity* out) {
  const ConstraintJacobians j = ComputeConstraintJacobians(geometry, pose);
  const double det = j.j_o_mm.Determinant();
  if (!(std::fabs(det) >
        kSingularRelative * geometry.l2_mm() * geometry.l3_mm())) {
    return false;
  }
  const double r0 = j.j_q_mm2_per_rad.m00 * q.theta1_rad_per_s;
  const double r1 = j.j_q_mm2_per_rad.m11 * q.theta4_rad_per_s;
  out->vx_mm_per_s = (j.j_o_mm.m11 * r0 - j.j_o_mm.m01 * r1) / det;
  out->vy_mm_per_s = (-j.j_o_mm.m10 * r0 + j.j_o_mm.m00 * r1) / det;
  return true;
}

absl::StatusOr<PathDerivatives> JointPathDerivatives(
    const RobotGeometry& geometry, const PathPoint& point) {
  const Point2Mm n{-point.tangent.y_mm, point.tangent.x_mm};
  const double k = point.curvature_per_mm;
  // With s_dot = 1 and s_ddot = 0 the joint rate is q' and the joint
  // acceleration is q''.
  absl::StatusOr<JointMotion> m =
      InverseMotion(geometry, {point.position,
                               {point.tangent.x_mm, point.tangent.y_mm},
                               {k * n.x_mm, k * n.y_mm}});
  if (!m.ok()) return m.status();
  PathDerivatives d;
  d.q1[0] = m->velocity.theta1_rad_per_s;
  d.q1[1] = m->velocity.theta4_rad_per_s;
  d.q2[0] = m->acceleration.theta1_rad_per_s2;
  d.q2[1] = m->acceleration.theta4_rad_per_s2;
  d.curvature_per_mm = k;
  return d;
}

}  // namespace d2delta::core::internal
