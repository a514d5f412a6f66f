#ifndef D2DELTA_CALIBRATION_CALIBRATE_H_
#define D2DELTA_CALIBRATION_CALIBRATE_H_

/// @file
/// The calibration fit: Ceres least squares of (FK(theta_joint + offsets) -
/// (R m + t)) / sigma over the samples, plus prior residuals, with automatic
/// derivatives and an optional robust loss; then covariance, identifiability,
/// outliers and k-fold holdout validation. docs/calibration.md.

#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/calibration/options.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/calibration/progress.h"
#include "d2delta/calibration/report.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/types.h"

namespace d2delta::calibration {

/// Fits the model to `samples`.
/// @pre none (everything is validated).
/// @return the report whatever the verdict (not converged and not
///   identifiable are verdicts, not errors); INVALID_ARGUMENT for invalid
///   options, no samples, an unmeasured sample, a sigma_mm < 0, or a sample
///   whose joint angles do not assemble with the nominal geometry (naming
///   its index and line).
absl::StatusOr<CalibrationReport> Calibrate(const std::vector<Sample>& samples,
                                            const CalibrationOptions& options);

/// As above, reporting progress to `progress` (may be empty) from the
/// calling thread. @return CANCELLED, saying at which stage, when
///   `progress` returned false; else as above.
absl::StatusOr<CalibrationReport> Calibrate(const std::vector<Sample>& samples,
                                            const CalibrationOptions& options,
                                            const ProgressCallback& progress);

/// What the device would measure for joint angles `joints` if the robot
/// were `geometry` (in its assembly mode) and the device frame `frame`:
/// R(rotation)^T (FK - (x, y)). @return as core::ForwardKinematics.
absl::StatusOr<core::Point2Mm> PredictMeasurement(
    const core::GeometrySpec& geometry, const DeviceFrame& frame,
    core::JointAngles joints);

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_CALIBRATE_H_
