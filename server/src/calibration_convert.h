#ifndef D2DELTA_SERVER_SRC_CALIBRATION_CONVERT_H_
#define D2DELTA_SERVER_SRC_CALIBRATION_CONVERT_H_

// Internal: messages of calibration_service.proto <-> calibration and job
// types. Errors name the request field ("options.priors[1].sigma").

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/calibration/options.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/core/geometry.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/v1/calibration_service.pb.h"

namespace d2delta::server::internal {

/// The fit's options, starting from `start` (the geometry in use), checked
/// with CalibrationOptions::Validate.
absl::StatusOr<calibration::CalibrationOptions> FromProto(
    const v1::CalibrationOptions& o, const core::GeometrySpec& start);

/// The request's samples (the repeated field or the CSV text, exactly one).
absl::StatusOr<std::vector<calibration::Sample>> SamplesFromRequest(
    const v1::CreateCalibrationJobRequest& request);

/// "calibrationJobs/<id>" -> id. @return INVALID_ARGUMENT naming `field`.
absl::StatusOr<int64_t> ParseJobName(absl::string_view name,
                                     absl::string_view field);
std::string JobName(int64_t id);

/// The job; the report's text and JSON only with view FULL.
v1::CalibrationJob ToProto(const CalibrationJobInfo& job,
                           v1::CalibrationJobView view);

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_CALIBRATION_CONVERT_H_
