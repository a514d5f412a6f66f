#ifndef D2DELTA_CALIBRATION_SRC_SAMPLE_CHECK_H_
#define D2DELTA_CALIBRATION_SRC_SAMPLE_CHECK_H_

// Internal to the sample readers (samples.cc: CSV, samples_json.cc: JSON):
// the columns, the error list and the checks of one read sample, so both
// formats name the same keys and apply the same rules.

#include "absl/strings/string_view.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/util/csv_table.h"

namespace d2delta::calibration::internal {

enum SampleColumn { kTheta1 = 0, kTheta4, kX, kY, kSigma, kColumnCount };
inline constexpr const char* kColumnNames[kColumnCount] = {
    "theta1_rad", "theta4_rad", "x_mm", "y_mm", "sigma_mm"};

/// The error listing every bad line of a samples file (field "samples").
util::LineErrors SampleErrors(absl::string_view source,
                              const SampleReadOptions& options);

/// Checks one read sample's values (finite numbers; sigma_mm > 0 when
/// present); appends each problem, prefixed with `label`, to `errors`.
/// @return true when there was none.
bool CheckSample(const Sample& s, bool sigma_present, int line,
                 absl::string_view label, util::LineErrors* errors);

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_SAMPLE_CHECK_H_
