#ifndef D2DELTA_CALIBRATION_SRC_INVALID_VALUE_H_
#define D2DELTA_CALIBRATION_SRC_INVALID_VALUE_H_

// Internal: the calibration's validation error, one definition for every
// source that validates options.

#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "d2delta/util/error_info.h"

namespace d2delta::calibration::internal {

/// INVALID_ARGUMENT "FIELD = VALUE RULE", with ErrorInfo reason NOT_FINITE
/// (NaN, infinity) or INVALID_VALUE and the field.
inline absl::Status InvalidValue(const std::string& field, double value,
                                 absl::string_view rule) {
  return util::WithErrorInfo(
      absl::InvalidArgumentError(absl::StrCat(field, " = ", value, " ", rule)),
      std::isfinite(value) ? util::kReasonInvalidValue : util::kReasonNotFinite,
      field);
}

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_INVALID_VALUE_H_
