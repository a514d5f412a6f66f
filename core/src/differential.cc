#include "d2delta/core/differential.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

// sin(angle from collinearity) below which a pose counts as exactly on a
// singularity. Next to a tangency the closed forms resolve angles only to
// about sqrt(machine epsilon) ~ 1e-8 rad, so nothing finer is meaningful.
constexpr double kSingularRelative = 1e-7;

// First and second derivatives of the elbows with respect to the kinematic
// angles: F = A + L1 (-cos t1, sin t1), C = B + L4 (cos t4, -sin t4).
struct ElbowDerivatives {
  Point2Mm f_t, f_tt;  // dF/dt1, d2F/dt1^2
  Point2Mm c_t, c_tt;  // dC/dt4, d2C/dt4^2
};

ElbowDerivatives Derivatives(const RobotGeometry& g, JointAngles joints) {
  const double t1 = g.Theta1FromJoint(joints.theta1_rad);
  const double t4 = g.Theta4FromJoint(joints.theta4_rad);
  const double s1 = std::sin(t1), c1 = std::cos(t1);
  const double s4 = std::sin(t4), c4 = std::cos(t4);
  const double l1 = g.l1_mm(), l4 = g.l4_mm();
  return {{l1 * s1, l1 * c1},
          {l1 * c1, -l1 * s1},
          {-l4 * s4, -l4 * c4},
          {-l4 * c4, l4 * s4}};
}

// Distal link vectors o - F' (= E - F) and o - C' (= D - C).
Point2Mm LeftDistal(const Configuration& p) {
  return p.end_left - p.elbow_left;
}
Point2Mm RightDistal(const Configuration& p) {
  return p.end_right - p.elbow_right;
}

bool IsType2Singular(const RobotGeometry& g, const ConstraintJacobians& j) {
  return std::fabs(j.j_o_mm.Determinant()) <=
         kSingularRelative * g.l2_mm() * g.l3_mm();
}

absl::Status Type2Error(const Configuration& pose) {
  return util::WithErrorInfo(
      absl::OutOfRangeError(absl::StrCat(
          "joint angles (theta1_rad = ", Num(pose.joints.theta1_rad),
          ", theta4_rad = ", Num(pose.joints.theta4_rad),
          ") are at a Type-2 singularity (distal links collinear): the tool "
          "velocity is not determined by the joint rates")),
      util::kReasonSingularity);
}

absl::Status CheckFiniteAll(const JointMotion& m) {
  const std::pair<const char*, double> fields[] = {
      {"theta1_rad_per_s", m.velocity.theta1_rad_per_s},
      {"theta4_rad_per_s", m.velocity.theta4_rad_per_s},
      {"theta1_rad_per_s2", m.acceleration.theta1_rad_per_s2},
      {"theta4_rad_per_s2", m.acceleration.theta4_rad_per_s2}};
  for (const auto& [field, value] : fields) {
    if (absl::Status s = CheckFinite(field, value); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status CheckFiniteAll(const ToolMotion& m) {
  const std::pair<const char*, double> fields[] = {
      {"vx_mm_per_s", m.velocity.vx_mm_per_s},
      {"vy_mm_per_s", m.velocity.vy_mm_per_s},
      {"ax_mm_per_s2", m.acceleration.ax_mm_per_s2},
      {"ay_mm_per_s2", m.acceleration.ay_mm_per_s2}};
  for (const auto& [field, value] : fields) {
    if (absl::Status s = CheckFinite(field, value); !s.ok()) return s;
  }
  return absl::OkStatus();
}

// Solves the 2x2 system m x = r (caller has checked m is regular).
Point2Mm Solve(const Matrix2& m, Point2Mm r) {
  const double inv_det = 1.0 / m.Determinant();
  return {(m.m11 * r.x_mm - m.m01 * r.y_mm) * inv_det,
          (m.m00 * r.y_mm - m.m10 * r.x_mm) * inv_det};
}

double SquaredNorm(Point2Mm v) { return Dot(v, v); }

}  // namespace

double ConditionNumber(const Matrix2& m) {
  // Singular values of a 2x2: s_max^2 + s_min^2 = |m|_F^2, s_max s_min = |det|.
  const double frob2 =
      m.m00 * m.m00 + m.m01 * m.m01 + m.m10 * m.m10 + m.m11 * m.m11;
  const double det = std::fabs(m.Determinant());
  if (!(det > 0.0)) return std::numeric_limits<double>::infinity();
  const double disc =
      std::sqrt(std::fmax(0.0, frob2 * frob2 - 4.0 * det * det));
  // s_max^2 = (frob2 + disc)/2, so kappa = s_max / s_min = s_max^2 / det.
  return 0.5 * (frob2 + disc) / det;
}

ConstraintJacobians ComputeConstraintJacobians(const RobotGeometry& g,
                                               const Configuration& pose) {
  const ElbowDerivatives d = Derivatives(g, pose.joints);
  const Point2Mm e1 = LeftDistal(pose);
  const Point2Mm e2 = RightDistal(pose);
  ConstraintJacobians j;
  j.j_o_mm = {e1.x_mm, e1.y_mm, e2.x_mm, e2.y_mm};
  j.j_q_mm2_per_rad = {Dot(e1, d.f_t), 0.0, 0.0, Dot(e2, d.c_t)};
  return j;
}

absl::StatusOr<Matrix2> ToolJacobian(const RobotGeometry& g,
                                     const Configuration& pose) {
  const ConstraintJacobians j = ComputeConstraintJacobians(g, pose);
  if (IsType2Singular(g, j)) return Type2Error(pose);
  const Matrix2& o = j.j_o_mm;
  const double inv_det = 1.0 / o.Determinant();
  const double q1 = j.j_q_mm2_per_rad.m00;
  const double q4 = j.j_q_mm2_per_rad.m11;
  // J_o^-1 = adj(J_o) / det; J = J_o^-1 diag(q1, q4).
  return Matrix2{o.m11 * q1 * inv_det, -o.m01 * q4 * inv_det,
                 -o.m10 * q1 * inv_det, o.m00 * q4 * inv_det};
}

absl::StatusOr<Matrix2> ToolJacobian(const RobotGeometry& g,
                                     JointAngles joints) {
  absl::StatusOr<Configuration> pose = ForwardKinematics(g, joints);
  if (!pose.ok()) return pose.status();
  return ToolJacobian(g, *pose);
}

double ToolJacobianConditionNumber(const RobotGeometry& g,
                                   const Configuration& pose) {
  const ConstraintJacobians j = ComputeConstraintJacobians(g, pose);
  const Matrix2& o = j.j_o_mm;
  const Matrix2 adj = {o.m11, -o.m01, -o.m10, o.m00};
  // kappa(J) = kappa(adj(J_o) J_q): the scalar 1/det J_o cancels.
  return ConditionNumber(adj * j.j_q_mm2_per_rad);
}

absl::StatusOr<ToolMotion> ForwardMotion(const RobotGeometry& g,
                                         const JointMotion& m) {
  if (absl::Status s = CheckFiniteAll(m); !s.ok()) return s;
  absl::StatusOr<Configuration> pose = ForwardKinematics(g, m.position);
  if (!pose.ok()) return pose.status();
  const ConstraintJacobians j = ComputeConstraintJacobians(g, *pose);
  if (IsType2Singular(g, j)) return Type2Error(*pose);
  const ElbowDerivatives d = Derivatives(g, m.position);
  const double w1 = m.velocity.theta1_rad_per_s;
  const double w4 = m.velocity.theta4_rad_per_s;
  const double a1 = m.acceleration.theta1_rad_per_s2;
  const double a4 = m.acceleration.theta4_rad_per_s2;
  const Point2Mm e1 = LeftDistal(*pose);
  const Point2Mm e2 = RightDistal(*pose);
  // Velocity: J_o o_dot = J_q theta_dot.
  const Point2Mm v =
      Solve(j.j_o_mm, {j.j_q_mm2_per_rad.m00 * w1, j.j_q_mm2_per_rad.m11 * w4});
  // Acceleration: e . o_ddot = e . P_ddot - |o_dot - P_dot|^2 per distal link.
  const Point2Mm f_dot = w1 * d.f_t;
  const Point2Mm c_dot = w4 * d.c_t;
  const Point2Mm f_ddot = (w1 * w1) * d.f_tt + a1 * d.f_t;
  const Point2Mm c_ddot = (w4 * w4) * d.c_tt + a4 * d.c_t;
  const Point2Mm acc =
      Solve(j.j_o_mm, {Dot(e1, f_ddot) - SquaredNorm(v - f_dot),
                       Dot(e2, c_ddot) - SquaredNorm(v - c_dot)});
  return ToolMotion{pose->tool, {v.x_mm, v.y_mm}, {acc.x_mm, acc.y_mm}};
}

absl::StatusOr<JointMotion> InverseMotion(const RobotGeometry& g,
                                          const ToolMotion& m) {
  if (absl::Status s = CheckFiniteAll(m); !s.ok()) return s;
  absl::StatusOr<JointAngles> q =
      InverseKinematics(g, m.position, g.working_mode());
  if (!q.ok()) return q.status();
  const Configuration pose = ConfigurationOf(g, *q, m.position);
  const ConstraintJacobians j = ComputeConstraintJacobians(g, pose);
  const double q1 = j.j_q_mm2_per_rad.m00;
  const double q4 = j.j_q_mm2_per_rad.m11;
  if (std::fabs(q1) <= kSingularRelative * g.l1_mm() * g.l2_mm() ||
      std::fabs(q4) <= kSingularRelative * g.l4_mm() * g.l3_mm()) {
    return util::WithErrorInfo(
        absl::OutOfRangeError(absl::StrCat(
            "tool point (x_mm = ", Num(m.position.x_mm),
            ", y_mm = ", Num(m.position.y_mm),
            ") is at a Type-1 singularity (an arm and its distal link are "
            "collinear): joint rates are unbounded there")),
        util::kReasonSingularity);
  }
  const ElbowDerivatives d = Derivatives(g, *q);
  const Point2Mm v = {m.velocity.vx_mm_per_s, m.velocity.vy_mm_per_s};
  const Point2Mm acc = {m.acceleration.ax_mm_per_s2,
                        m.acceleration.ay_mm_per_s2};
  const Point2Mm e1 = LeftDistal(pose);
  const Point2Mm e2 = RightDistal(pose);
  const double w1 = Dot(e1, v) / q1;
  const double w4 = Dot(e2, v) / q4;
  // e . o_ddot = e . (P_tt w^2 + P_t alpha) - |o_dot - P_t w|^2, solved for
  // alpha.
  const double a1 =
      (Dot(e1, acc) + SquaredNorm(v - w1 * d.f_t) - w1 * w1 * Dot(e1, d.f_tt)) /
      q1;
  const double a4 =
      (Dot(e2, acc) + SquaredNorm(v - w4 * d.c_t) - w4 * w4 * Dot(e2, d.c_tt)) /
      q4;
  return JointMotion{*q, {w1, w4}, {a1, a4}};
}

}  // namespace d2delta::core
