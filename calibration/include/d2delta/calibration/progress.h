#ifndef D2DELTA_CALIBRATION_PROGRESS_H_
#define D2DELTA_CALIBRATION_PROGRESS_H_

/// @file
/// Progress of a running fit, for callers that run it as a job (the server's
/// calibration jobs stream it to clients) and may cancel it.

#include <functional>

namespace d2delta::calibration {

/// What a fit is doing.
enum class CalibrationStage {
  kFit,          ///< The main least-squares solve over all samples.
  kUncertainty,  ///< Identifiability and covariance of the solution.
  kHoldout,      ///< Re-fits of the k-fold holdout validation.
};
const char* ToString(CalibrationStage stage);  ///< "fit", ...

/// One progress report. Reports come from the thread running Calibrate,
/// after every solver iteration and at every stage change.
struct CalibrationProgress {
  CalibrationStage stage = CalibrationStage::kFit;
  /// Solver iterations of the current solve so far (0 at its start).
  int iteration = 0;
  /// The current solve's cost (half the sum of squared normalised
  /// residuals); 0 outside a solve.
  double cost = 0.0;
  /// 1..folds during kHoldout, else 0.
  int fold = 0;
  /// Folds the holdout will run (0 when it is off or skipped).
  int folds = 0;
  /// Solves finished over solves planned (the main fit plus one per fold),
  /// in [0, 1]; 1 only once everything is done.
  double fraction_done = 0.0;
};

/// Receives each report. Returning false cancels the fit: Calibrate then
/// returns CANCELLED at the next iteration.
using ProgressCallback = std::function<bool(const CalibrationProgress&)>;

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_PROGRESS_H_
