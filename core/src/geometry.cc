#include "d2delta/core/geometry.h"

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "angles.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

using internal::kTwoPi;

absl::Status CheckLength(const char* field, double value_mm) {
  if (absl::Status s = CheckFinite(field, value_mm); !s.ok()) return s;
  if (value_mm <= 0.0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            absl::StrCat(field, " = ", Num(value_mm), " must be > 0 mm")),
        util::kReasonInvalidValue, field);
  }
  return absl::OkStatus();
}

absl::Status CheckRange(const char* joint, double min_rad, double max_rad) {
  const std::string min_field = absl::StrCat(joint, "_min_rad");
  const std::string max_field = absl::StrCat(joint, "_max_rad");
  if (absl::Status s = CheckFinite(min_field.c_str(), min_rad); !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckFinite(max_field.c_str(), max_rad); !s.ok()) {
    return s;
  }
  if (!(min_rad < max_rad)) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(min_field, " = ", Num(min_rad),
                                                " must be below ", max_field,
                                                " = ", Num(max_rad))),
        util::kReasonInvalidValue, min_field);
  }
  if (max_rad - min_rad >= kTwoPi) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            absl::StrCat(joint, " range [", Num(min_rad), ", ", Num(max_rad),
                         "] spans ", Num(max_rad - min_rad),
                         " rad; it must span less than one turn (2 pi)")),
        util::kReasonInvalidValue, max_field);
  }
  return absl::OkStatus();
}

absl::Status CheckOffset(const char* field, double offset_rad) {
  if (absl::Status s = CheckFinite(field, offset_rad); !s.ok()) return s;
  if (std::fabs(offset_rad) > M_PI) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(field, " = ", Num(offset_rad),
                                                " must lie within [-pi, pi]")),
        util::kReasonInvalidValue, field);
  }
  return absl::OkStatus();
}

bool IsEnumValue(AssemblyMode m) {
  return m == AssemblyMode::kDown || m == AssemblyMode::kUp;
}
bool IsEnumValue(ElbowMode m) {
  return m == ElbowMode::kOut || m == ElbowMode::kIn;
}

}  // namespace

RobotGeometry::RobotGeometry(const GeometrySpec& spec)
    : spec_(spec),
      theta1_mid_rad_(
          0.5 * (spec.limits.theta1_min_rad + spec.limits.theta1_max_rad)),
      theta4_mid_rad_(
          0.5 * (spec.limits.theta4_min_rad + spec.limits.theta4_max_rad)) {}

absl::StatusOr<RobotGeometry> RobotGeometry::Create(const GeometrySpec& spec) {
  const std::pair<const char*, double> lengths[] = {
      {"l1_mm", spec.l1_mm}, {"l2_mm", spec.l2_mm}, {"l3_mm", spec.l3_mm},
      {"l4_mm", spec.l4_mm}, {"l5_mm", spec.l5_mm}, {"l6_mm", spec.l6_mm}};
  for (const auto& [field, value] : lengths) {
    if (absl::Status s = CheckLength(field, value); !s.ok()) return s;
  }
  const JointLimits& lim = spec.limits;
  if (absl::Status s =
          CheckRange("theta1", lim.theta1_min_rad, lim.theta1_max_rad);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          CheckRange("theta4", lim.theta4_min_rad, lim.theta4_max_rad);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckOffset("theta1_offset_rad", spec.theta1_offset_rad);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckOffset("theta4_offset_rad", spec.theta4_offset_rad);
      !s.ok()) {
    return s;
  }
  if (!IsEnumValue(spec.assembly_mode) ||
      !IsEnumValue(spec.working_mode.left) ||
      !IsEnumValue(spec.working_mode.right)) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            "assembly_mode / working_mode holds a value that is not a mode"),
        util::kReasonInvalidValue, "assembly_mode");
  }

  // The mechanism must assemble, in the configured modes, somewhere inside
  // the limits. A grid is enough here: this rejects nonsense geometries; the
  // workspace functions describe where exactly the robot can go.
  const RobotGeometry candidate(spec);
  constexpr int kSteps = 64;
  int assembles = 0;
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      const JointAngles q = {
          lim.theta1_min_rad +
              (lim.theta1_max_rad - lim.theta1_min_rad) * i / kSteps,
          lim.theta4_min_rad +
              (lim.theta4_max_rad - lim.theta4_min_rad) * j / kSteps};
      absl::StatusOr<Configuration> pose = ForwardKinematics(candidate, q);
      if (!pose.ok()) continue;
      ++assembles;
      if (pose->working_mode == spec.working_mode) return candidate;
    }
  }
  if (assembles == 0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "the mechanism does not assemble anywhere inside the joint limits "
            "(distal circles never meet on a 65 x 65 joint grid): ",
            candidate.DebugString())),
        util::kReasonInvalidGeometry);
  }
  return util::WithErrorInfo(
      absl::InvalidArgumentError(absl::StrCat(
          "the mechanism assembles inside the joint limits, but never in "
          "working "
          "mode ",
          ToString(spec.working_mode.left), "/",
          ToString(spec.working_mode.right),
          " (checked on a 65 x 65 joint grid): ", candidate.DebugString())),
      util::kReasonInvalidGeometry);
}

RobotGeometry RobotGeometry::Default() { return RobotGeometry(GeometrySpec{}); }

absl::StatusOr<RobotGeometry> RobotGeometry::WithModes(
    AssemblyMode assembly, WorkingMode working) const {
  GeometrySpec spec = spec_;
  spec.assembly_mode = assembly;
  spec.working_mode = working;
  return Create(spec);
}

std::string RobotGeometry::DebugString() const {
  const GeometrySpec& s = spec_;
  return absl::StrCat(
      "L1=", Num(s.l1_mm), " L2=", Num(s.l2_mm), " L3=", Num(s.l3_mm),
      " L4=", Num(s.l4_mm), " L5=", Num(s.l5_mm), " L6=", Num(s.l6_mm),
      " mm; theta1 in [", Num(s.limits.theta1_min_rad), ", ",
      Num(s.limits.theta1_max_rad), "], theta4 in [",
      Num(s.limits.theta4_min_rad), ", ", Num(s.limits.theta4_max_rad),
      "] rad; offsets (", Num(s.theta1_offset_rad), ", ",
      Num(s.theta4_offset_rad), ") rad; assembly=", ToString(s.assembly_mode),
      " working=", ToString(s.working_mode.left), "/",
      ToString(s.working_mode.right));
}

}  // namespace d2delta::core
