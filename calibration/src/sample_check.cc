#include "sample_check.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace d2delta::calibration::internal {

util::LineErrors SampleErrors(absl::string_view source,
                              const SampleReadOptions& options) {
  util::LineErrorsOptions o;
  o.max_listed = options.max_listed_errors;
  o.error_field = "samples";
  return util::LineErrors(source, o);
}

bool CheckSample(const Sample& s, bool sigma_present, int line,
                 absl::string_view label, util::LineErrors* errors) {
  bool ok = true;
  const struct {
    const char* name;
    double value;
    bool check;
  } values[] = {{"theta1_rad", s.joints.theta1_rad, true},
                {"theta4_rad", s.joints.theta4_rad, true},
                {"x_mm", s.measured.x_mm, s.measured_valid},
                {"y_mm", s.measured.y_mm, s.measured_valid}};
  for (const auto& v : values) {
    if (v.check && !std::isfinite(v.value)) {
      errors->Add(
          line, absl::StrCat(label, v.name, " = ", v.value, " is not finite"));
      ok = false;
    }
  }
  if (sigma_present && !(std::isfinite(s.sigma_mm) && s.sigma_mm > 0.0)) {
    errors->Add(line, absl::StrCat(label, "sigma_mm = ", s.sigma_mm,
                                   " must be finite and > 0 (or left out for "
                                   "the default)"));
    ok = false;
  }
  return ok;
}

}  // namespace d2delta::calibration::internal
