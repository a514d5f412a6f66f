#include "d2delta/calibration/options.h"

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "invalid_value.h"

namespace d2delta::calibration {
namespace {

using internal::InvalidValue;

}  // namespace

const char* ToString(LossKind kind) {
  switch (kind) {
    case LossKind::kNone:
      return "none";
    case LossKind::kHuber:
      return "huber";
    case LossKind::kCauchy:
      return "cauchy";
  }
  return "none";
}

bool LossKindFromName(absl::string_view name, LossKind* kind) {
  for (const LossKind k :
       {LossKind::kNone, LossKind::kHuber, LossKind::kCauchy}) {
    if (name == ToString(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

absl::Status CalibrationOptions::Validate() const {
  if (absl::StatusOr<core::RobotGeometry> g =
          core::RobotGeometry::Create(nominal);
      !g.ok()) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            absl::StrCat("nominal geometry: ", g.status().message())),
        util::kReasonInvalidGeometry,
        absl::StrCat("nominal.", util::ErrorField(g.status())));
  }
  const struct {
    const char* field;
    double value;
  } frame[] = {{"nominal_frame.x_mm", nominal_frame.x_mm},
               {"nominal_frame.y_mm", nominal_frame.y_mm},
               {"nominal_frame.rotation_rad", nominal_frame.rotation_rad}};
  for (const auto& f : frame) {
    if (!std::isfinite(f.value))
      return InvalidValue(f.field, f.value, "must be finite");
  }
  if (absl::Status s = parameters.Validate(); !s.ok()) return s;
  if (!(std::isfinite(default_sigma_mm) && default_sigma_mm > 0.0)) {
    return InvalidValue("default_sigma_mm", default_sigma_mm,
                        "must be finite and > 0");
  }
  if (!(std::isfinite(loss_scale) && loss_scale > 0.0)) {
    return InvalidValue("loss_scale", loss_scale, "must be finite and > 0");
  }
  if (!(std::isfinite(outlier_threshold) && outlier_threshold > 0.0)) {
    return InvalidValue("outlier_threshold", outlier_threshold,
                        "must be finite and > 0");
  }
  if (holdout_folds < 0 || holdout_folds == 1) {
    return InvalidValue("holdout_folds", holdout_folds,
                        "must be 0 (no holdout) or >= 2");
  }
  if (max_iterations < 1) {
    return InvalidValue("max_iterations", max_iterations, "must be >= 1");
  }
  if (!(solver_tolerance > 0.0 && solver_tolerance < 1e-3)) {
    return InvalidValue("solver_tolerance", solver_tolerance,
                        "must be in (0, 1e-3)");
  }
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) {
    return InvalidValue("rank_tolerance", rank_tolerance, "must be in (0, 1)");
  }
  if (!(std::isfinite(weak_condition_number) && weak_condition_number >= 1.0)) {
    return InvalidValue("weak_condition_number", weak_condition_number,
                        "must be finite and >= 1");
  }
  return absl::OkStatus();
}

}  // namespace d2delta::calibration
