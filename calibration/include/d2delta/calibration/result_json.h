#ifndef D2DELTA_CALIBRATION_RESULT_JSON_H_
#define D2DELTA_CALIBRATION_RESULT_JSON_H_

/// @file
/// The calibration result file: the JSON of d2delta.v1.CalibrationResult
/// (protobuf JSON, proto field names kept, every field printed), the one
/// writer and the one reader of it. Library d2delta::calibration_result:
/// protobuf messages only (no Ceres, no gRPC), so d2ctl reads result files
/// through the same code as d2calib. docs/calibration.md, "The result
/// file".

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/v1/calibration_service.pb.h"

namespace d2delta::calibration {

/// CalibrationResult.format of a result (file) written now.
inline constexpr char kResultFormat[] = "d2delta-calibration-result-2";
/// The format of the hand-written JSON of d2calib before issue 16.
inline constexpr char kLegacyResultFormat[] = "d2delta-calibration-report-1";

/// The result as pretty-printed JSON (field names as in the .proto, every
/// field including zeros and empty lists; NaN and Infinity as "NaN" and
/// "Infinity"; doubles read back exactly), ending in a newline.
std::string ResultToJson(const v1::CalibrationResult& result);

/// Reads a result file's text (`source` names it in messages):
/// - ResultToJson's output (unknown fields are errors): the message, with
///   format kResultFormat;
/// - a file of d2calib before issue 16 (format kLegacyResultFormat): only
///   its calibrated_geometry (lengths, offsets and limits; its modes were
///   words, and are left unset) and device_frame, with format
///   kLegacyResultFormat and nothing else set (IsLegacyResult).
/// @return INVALID_ARGUMENT naming `source` and the problem otherwise.
absl::StatusOr<v1::CalibrationResult> ResultFromJson(absl::string_view text,
                                                     absl::string_view source);

/// A result read from a file of the legacy format (geometry and frame only).
bool IsLegacyResult(const v1::CalibrationResult& result);

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_RESULT_JSON_H_
