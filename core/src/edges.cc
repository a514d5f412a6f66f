#include "d2delta/core/edges.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "constraint_model.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {

absl::StatusOr<NearestEdge> FindNearestEdge(const RobotGeometry& geometry,
                                            const SingularityMargins& margins,
                                            ToolPoint tool) {
  if (absl::Status s = CheckFinite("tool.x_mm", tool.x_mm); !s.ok()) return s;
  if (absl::Status s = CheckFinite("tool.y_mm", tool.y_mm); !s.ok()) return s;
  if (absl::Status s = margins.Validate(); !s.ok()) return s;
  const internal::ConstraintModel model(geometry, margins);
  const internal::PointState st = model.Evaluate(tool);
  if (!st.arms_reach) {
    return util::WithErrorInfo(
        absl::OutOfRangeError(
            absl::StrCat("the arms do not reach the tool point (x_mm = ",
                         internal::Num(tool.x_mm),
                         ", y_mm = ", internal::Num(tool.y_mm), ")")),
        util::kReasonBeyondReach, "tool");
  }
  int nearest = 0;
  double least = INFINITY;
  for (int k = 0; k < internal::kNumConstraints; ++k) {
    const auto c = static_cast<internal::Constraint>(k);
    const double relative = st.g[k] / internal::EdgeHoldMargin(c);
    if (relative < least) {
      least = relative;
      nearest = k;
    }
  }
  const auto c = static_cast<internal::Constraint>(nearest);
  NearestEdge out;
  out.name = internal::ConstraintName(c);
  out.clearance = st.g[nearest];
  out.unit = internal::ConstraintUnit(c);
  out.inward_direction = internal::InwardDirection(model, c, tool);
  out.holds_margin = least >= 1.0;
  return out;
}

}  // namespace d2delta::core
