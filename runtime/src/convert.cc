#include "d2delta/runtime/convert.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "d2delta/calibration/result_proto.h"
#include "d2delta/core/batch_kinematics.h"
#include "d2delta/util/error_info.h"

namespace d2delta::runtime {

core::ToolPoint FromProto(const v1::ToolPoint& p) {
  return {p.x_mm(), p.y_mm()};
}
core::JointAngles FromProto(const v1::JointAngles& q) {
  return {q.theta1_rad(), q.theta4_rad()};
}
core::JointMotion FromProto(const v1::JointMotion& m) {
  return {FromProto(m.position()),
          {m.velocity().theta1_rad_per_s(), m.velocity().theta4_rad_per_s()},
          {m.acceleration().theta1_rad_per_s2(),
           m.acceleration().theta4_rad_per_s2()}};
}
core::ToolMotion FromProto(const v1::ToolMotion& m) {
  return {FromProto(m.position()),
          {m.velocity().vx_mm_per_s(), m.velocity().vy_mm_per_s()},
          {m.acceleration().ax_mm_per_s2(), m.acceleration().ay_mm_per_s2()}};
}

absl::StatusOr<core::AssemblyMode> FromProto(v1::AssemblyMode m,
                                             core::AssemblyMode fallback,
                                             absl::string_view path) {
  switch (m) {
    case v1::ASSEMBLY_MODE_UNSPECIFIED:
      return fallback;
    case v1::ASSEMBLY_MODE_DOWN:
      return core::AssemblyMode::kDown;
    case v1::ASSEMBLY_MODE_UP:
      return core::AssemblyMode::kUp;
    default:
      return util::InvalidField(path,
                                absl::StrCat(path, " = ", static_cast<int>(m),
                                             " is not an AssemblyMode value"));
  }
}

absl::StatusOr<core::ElbowMode> FromProto(v1::ElbowMode m,
                                          core::ElbowMode fallback,
                                          absl::string_view path) {
  switch (m) {
    case v1::ELBOW_MODE_UNSPECIFIED:
      return fallback;
    case v1::ELBOW_MODE_OUT:
      return core::ElbowMode::kOut;
    case v1::ELBOW_MODE_IN:
      return core::ElbowMode::kIn;
    default:
      return util::InvalidField(path,
                                absl::StrCat(path, " = ", static_cast<int>(m),
                                             " is not an ElbowMode value"));
  }
}

absl::StatusOr<core::SingularityMargins> FromProto(
    const v1::SingularityMargins& m, const core::SingularityMargins& defaults,
    absl::string_view path) {
  core::SingularityMargins out = defaults;
  if (m.has_type1_rad()) out.type1_rad = m.type1_rad();
  if (m.has_type2_rad()) out.type2_rad = m.type2_rad();
  if (absl::Status s = out.Validate(); !s.ok()) {
    return util::WithFieldPrefix(s, path);
  }
  return out;
}

absl::StatusOr<core::GeometrySpec> MergeGeometry(const v1::Geometry& g,
                                                 const core::GeometrySpec& base,
                                                 absl::string_view path) {
  core::GeometrySpec s = base;
  if (g.has_l1_mm()) s.l1_mm = g.l1_mm();
  if (g.has_l2_mm()) s.l2_mm = g.l2_mm();
  if (g.has_l3_mm()) s.l3_mm = g.l3_mm();
  if (g.has_l4_mm()) s.l4_mm = g.l4_mm();
  if (g.has_l5_mm()) s.l5_mm = g.l5_mm();
  if (g.has_l6_mm()) s.l6_mm = g.l6_mm();
  const v1::JointLimits& l = g.limits();
  if (l.has_theta1_min_rad()) s.limits.theta1_min_rad = l.theta1_min_rad();
  if (l.has_theta1_max_rad()) s.limits.theta1_max_rad = l.theta1_max_rad();
  if (l.has_theta4_min_rad()) s.limits.theta4_min_rad = l.theta4_min_rad();
  if (l.has_theta4_max_rad()) s.limits.theta4_max_rad = l.theta4_max_rad();
  if (g.has_theta1_offset_rad()) s.theta1_offset_rad = g.theta1_offset_rad();
  if (g.has_theta4_offset_rad()) s.theta4_offset_rad = g.theta4_offset_rad();
  const std::string p(path);
  absl::StatusOr<core::AssemblyMode> a =
      FromProto(g.assembly_mode(), base.assembly_mode, p + ".assembly_mode");
  if (!a.ok()) return a.status();
  absl::StatusOr<core::ElbowMode> left =
      FromProto(g.working_mode().left(), base.working_mode.left,
                p + ".working_mode.left");
  if (!left.ok()) return left.status();
  absl::StatusOr<core::ElbowMode> right =
      FromProto(g.working_mode().right(), base.working_mode.right,
                p + ".working_mode.right");
  if (!right.ok()) return right.status();
  s.assembly_mode = *a;
  s.working_mode = {*left, *right};
  return s;
}

v1::ToolPoint ToProto(const core::ToolPoint& p) {
  v1::ToolPoint out;
  out.set_x_mm(p.x_mm);
  out.set_y_mm(p.y_mm);
  return out;
}

v1::JointAngles ToProto(const core::JointAngles& q) {
  v1::JointAngles out;
  out.set_theta1_rad(q.theta1_rad);
  out.set_theta4_rad(q.theta4_rad);
  return out;
}

v1::AssemblyMode ToProto(core::AssemblyMode m) {
  return m == core::AssemblyMode::kDown ? v1::ASSEMBLY_MODE_DOWN
                                        : v1::ASSEMBLY_MODE_UP;
}

v1::ElbowMode ToProto(core::ElbowMode m) {
  return m == core::ElbowMode::kOut ? v1::ELBOW_MODE_OUT : v1::ELBOW_MODE_IN;
}

v1::WorkingMode ToProto(const core::WorkingMode& m) {
  v1::WorkingMode out;
  out.set_left(ToProto(m.left));
  out.set_right(ToProto(m.right));
  return out;
}

v1::Geometry ToProto(const core::GeometrySpec& g) {
  // One conversion of the geometry: the calibration result's schema has it.
  return calibration::ToProto(g);
}

v1::SingularityMargins ToProto(const core::SingularityMargins& m) {
  v1::SingularityMargins out;
  out.set_type1_rad(m.type1_rad);
  out.set_type2_rad(m.type2_rad);
  return out;
}

v1::Configuration ToProto(const core::Configuration& c) {
  v1::Configuration out;
  *out.mutable_joints() = ToProto(c.joints);
  *out.mutable_tool() = ToProto(c.tool);
  *out.mutable_elbow_left() = ToProto(c.elbow_left);
  *out.mutable_elbow_right() = ToProto(c.elbow_right);
  *out.mutable_end_left() = ToProto(c.end_left);
  *out.mutable_end_right() = ToProto(c.end_right);
  out.set_theta2_rad(c.theta2_rad);
  out.set_theta3_rad(c.theta3_rad);
  out.set_assembly_mode(ToProto(c.assembly_mode));
  *out.mutable_working_mode() = ToProto(c.working_mode);
  return out;
}

v1::SingularityMeasures ToProto(const core::SingularityMeasures& m) {
  v1::SingularityMeasures out;
  out.set_type1_left_rad(m.type1_left_rad);
  out.set_type1_right_rad(m.type1_right_rad);
  out.set_type2_rad(m.type2_rad);
  if (std::isfinite(m.condition_number)) {
    out.set_condition_number(m.condition_number);
  }
  switch (m.classification) {
    case core::SingularityClass::kRegular:
      out.set_classification(v1::SINGULARITY_CLASS_REGULAR);
      break;
    case core::SingularityClass::kNearType1:
      out.set_classification(v1::SINGULARITY_CLASS_NEAR_TYPE1);
      break;
    case core::SingularityClass::kNearType2:
      out.set_classification(v1::SINGULARITY_CLASS_NEAR_TYPE2);
      break;
    case core::SingularityClass::kNearBoth:
      out.set_classification(v1::SINGULARITY_CLASS_NEAR_BOTH);
      break;
  }
  return out;
}

v1::Matrix2 ToProto(const core::Matrix2& m) {
  v1::Matrix2 out;
  out.set_m00(m.m00);
  out.set_m01(m.m01);
  out.set_m10(m.m10);
  out.set_m11(m.m11);
  return out;
}

v1::JointMotion ToProto(const core::JointMotion& m) {
  v1::JointMotion out;
  *out.mutable_position() = ToProto(m.position);
  out.mutable_velocity()->set_theta1_rad_per_s(m.velocity.theta1_rad_per_s);
  out.mutable_velocity()->set_theta4_rad_per_s(m.velocity.theta4_rad_per_s);
  out.mutable_acceleration()->set_theta1_rad_per_s2(
      m.acceleration.theta1_rad_per_s2);
  out.mutable_acceleration()->set_theta4_rad_per_s2(
      m.acceleration.theta4_rad_per_s2);
  return out;
}

v1::ToolMotion ToProto(const core::ToolMotion& m) {
  v1::ToolMotion out;
  *out.mutable_position() = ToProto(m.position);
  out.mutable_velocity()->set_vx_mm_per_s(m.velocity.vx_mm_per_s);
  out.mutable_velocity()->set_vy_mm_per_s(m.velocity.vy_mm_per_s);
  out.mutable_acceleration()->set_ax_mm_per_s2(m.acceleration.ax_mm_per_s2);
  out.mutable_acceleration()->set_ay_mm_per_s2(m.acceleration.ay_mm_per_s2);
  return out;
}

v1::Rectangle ToProto(const core::RectangleMm& r) {
  v1::Rectangle out;
  out.set_x_min_mm(r.x_min_mm);
  out.set_x_max_mm(r.x_max_mm);
  out.set_y_min_mm(r.y_min_mm);
  out.set_y_max_mm(r.y_max_mm);
  return out;
}

core::RectangleMm FromProto(const v1::Rectangle& r) {
  return {r.x_min_mm(), r.x_max_mm(), r.y_min_mm(), r.y_max_mm()};
}

v1::ReachFailure ToProto(core::ReachFailure f) {
  switch (f) {
    case core::ReachFailure::kNone:
      return v1::REACH_FAILURE_NONE;
    case core::ReachFailure::kLeftBeyondReach:
      return v1::REACH_FAILURE_LEFT_BEYOND_REACH;
    case core::ReachFailure::kLeftTooClose:
      return v1::REACH_FAILURE_LEFT_TOO_CLOSE;
    case core::ReachFailure::kRightBeyondReach:
      return v1::REACH_FAILURE_RIGHT_BEYOND_REACH;
    case core::ReachFailure::kRightTooClose:
      return v1::REACH_FAILURE_RIGHT_TOO_CLOSE;
    case core::ReachFailure::kJointLimit:
      return v1::REACH_FAILURE_JOINT_LIMIT;
    case core::ReachFailure::kAssemblyMode:
      return v1::REACH_FAILURE_ASSEMBLY_MODE;
    case core::ReachFailure::kType1Margin:
      return v1::REACH_FAILURE_TYPE1_MARGIN;
    case core::ReachFailure::kType2Margin:
      return v1::REACH_FAILURE_TYPE2_MARGIN;
  }
  return v1::REACH_FAILURE_UNSPECIFIED;
}

v1::PathCheckResult ToProto(const core::PathCheckResult& r) {
  v1::PathCheckResult out;
  out.set_inside(r.inside);
  out.set_violation_s_mm(r.violation_s_mm);
  *out.mutable_violation_point() = ToProto(r.violation_point);
  out.set_violated_constraint(r.violated_constraint);
  out.set_violation_amount(r.violation_amount);
  out.set_violation_unit(r.violation_unit);
  out.set_message(r.message);
  out.set_evaluations(r.evaluations);
  return out;
}

v1::PointStatus ToProto(core::BatchStatus s) {
  switch (s) {
    case core::BatchStatus::kOk:
      return v1::POINT_STATUS_OK;
    case core::BatchStatus::kNotFinite:
      return v1::POINT_STATUS_NOT_FINITE;
    case core::BatchStatus::kUnreachable:
      return v1::POINT_STATUS_UNREACHABLE;
    case core::BatchStatus::kJointLimit:
      return v1::POINT_STATUS_JOINT_LIMIT;
    case core::BatchStatus::kAssemblyMode:
      return v1::POINT_STATUS_ASSEMBLY_MODE;
  }
  return v1::POINT_STATUS_UNSPECIFIED;
}

}  // namespace d2delta::runtime
