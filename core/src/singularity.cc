#include "d2delta/core/singularity.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "d2delta/core/differential.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

absl::Status CheckMargin(const char* field, double value_rad) {
  if (!std::isfinite(value_rad) || value_rad < 0.0 || value_rad >= M_PI_2) {
    return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                   field, " = ", internal::Num(value_rad),
                                   " must be finite and within [0, pi/2) rad")),
                               util::kReasonInvalidValue, field);
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status SingularityMargins::Validate() const {
  if (absl::Status s = CheckMargin("type1_rad", type1_rad); !s.ok()) return s;
  return CheckMargin("type2_rad", type2_rad);
}

const char* ToString(SingularityClass c) {
  switch (c) {
    case SingularityClass::kRegular:
      return "regular";
    case SingularityClass::kNearType1:
      return "near Type-1";
    case SingularityClass::kNearType2:
      return "near Type-2";
    case SingularityClass::kNearBoth:
      return "near Type-1 and Type-2";
  }
  return "unknown";
}

double AngleFromCollinear(Point2Mm u, Point2Mm v) {
  // atan2(|u x v|, |u . v|) is in [0, pi/2] and well conditioned everywhere,
  // unlike acos of the normalised dot product.
  return std::atan2(std::fabs(Cross(u, v)), std::fabs(Dot(u, v)));
}

SingularityMeasures MeasureSingularity(const RobotGeometry& g,
                                       const Configuration& pose,
                                       const SingularityMargins& margins) {
  SingularityMeasures m;
  const Point2Mm left_distal = pose.end_left - pose.elbow_left;
  const Point2Mm right_distal = pose.end_right - pose.elbow_right;
  m.type1_left_rad = AngleFromCollinear(pose.elbow_left - g.a(), left_distal);
  m.type1_right_rad =
      AngleFromCollinear(pose.elbow_right - g.b(), right_distal);
  m.type2_rad = AngleFromCollinear(left_distal, right_distal);
  m.condition_number = ToolJacobianConditionNumber(g, pose);
  const bool near1 = m.type1_rad() < margins.type1_rad;
  const bool near2 = m.type2_rad < margins.type2_rad;
  m.classification = near1 && near2 ? SingularityClass::kNearBoth
                     : near1        ? SingularityClass::kNearType1
                     : near2        ? SingularityClass::kNearType2
                                    : SingularityClass::kRegular;
  return m;
}

absl::StatusOr<SingularityMeasures> MeasureSingularity(
    const RobotGeometry& g, JointAngles joints,
    const SingularityMargins& margins) {
  if (absl::Status s = margins.Validate(); !s.ok()) return s;
  absl::StatusOr<Configuration> pose = ForwardKinematics(g, joints);
  if (!pose.ok()) return pose.status();
  return MeasureSingularity(g, *pose, margins);
}

}  // namespace d2delta::core
