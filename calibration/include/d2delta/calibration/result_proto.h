#ifndef D2DELTA_CALIBRATION_RESULT_PROTO_H_
#define D2DELTA_CALIBRATION_RESULT_PROTO_H_

/// @file
/// The one conversion between a CalibrationReport and its schema, the
/// message d2delta.v1.CalibrationResult (calibration_service.proto): used
/// by d2calib (its result file is the message's JSON, result_json.h), by
/// the server's calibration jobs and, through the message, by d2ctl.
///
/// FromProto(ToProto(r)) gives r back exactly, except solver.time_s, which
/// the message keeps to the nanosecond (solve_duration), and a holdout
/// summary of a holdout that did not run (not kept).

#include "absl/status/statusor.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/calibration/report.h"
#include "d2delta/core/geometry.h"
#include "d2delta/v1/calibration_service.pb.h"

namespace d2delta::calibration {

/// Every field of the report, with format kResultFormat; not report_text
/// and report_json. Without `sample_residuals`, not the per-sample residuals
/// either (the server's BASIC view: they are the bulk of a large fit).
v1::CalibrationResult ToProto(const CalibrationReport& report,
                              bool sample_residuals = true);

/// The report of a result. @return INVALID_ARGUMENT naming the field
///   (`parameters[3].name`) for a message ToProto cannot have made (an
///   unknown verdict, parameter name or loss, missing or misordered
///   parameters, a covariance of the wrong size), or for a legacy result
///   (IsLegacyResult), which holds only the geometry.
absl::StatusOr<CalibrationReport> FromProto(
    const v1::CalibrationResult& result);

/// core's geometry as the message (every field set).
v1::Geometry ToProto(const core::GeometrySpec& geometry);
/// Overwrites the fields of `geometry` that `g` sets (lengths, offsets and
/// limits that are present; modes that are not UNSPECIFIED).
void MergeProto(const v1::Geometry& g, core::GeometrySpec* geometry);

v1::DeviceFrame ToProto(const DeviceFrame& frame);
DeviceFrame FromProto(const v1::DeviceFrame& frame);

v1::CalibrationResult::Verdict ToProto(Verdict verdict);

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_RESULT_PROTO_H_
