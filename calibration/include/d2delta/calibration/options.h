#ifndef D2DELTA_CALIBRATION_OPTIONS_H_
#define D2DELTA_CALIBRATION_OPTIONS_H_

/// @file
/// Options of a calibration fit: the nominal model (start values), which
/// parameters are free and their priors, the measurement noise, the robust
/// loss, outlier and identifiability thresholds, holdout validation and the
/// solver's limits. docs/calibration.md explains each choice.

#include <cstdint>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/core/geometry.h"

namespace d2delta::calibration {

/// The robust loss applied to each sample's normalised residual (the 2-vector
/// (FK - measured) / sigma). Ceres' HuberLoss / CauchyLoss with `loss_scale`.
enum class LossKind {
  kNone,    ///< Plain least squares.
  kHuber,   ///< Quadratic up to loss_scale, then linear.
  kCauchy,  ///< log(1 + (r / loss_scale)^2): outliers lose all influence.
};
const char* ToString(LossKind kind);  ///< "none", "huber", "cauchy".
/// Parses "none", "huber" or "cauchy". @return false otherwise.
bool LossKindFromName(absl::string_view name, LossKind* kind);

struct CalibrationOptions {
  /// The nominal robot: start values of the lengths and offsets. Its
  /// assembly mode is the one the model's FK uses; its limits and working
  /// mode are used by SuggestPoses. Must pass core::RobotGeometry::Create.
  core::GeometrySpec nominal;
  /// Start value of the device frame (identity: measured in robot frame).
  DeviceFrame nominal_frame;
  /// Which parameters are free, and their priors.
  ParameterSettings parameters;

  /// Standard deviation of each measured coordinate (x and y, device frame)
  /// for samples that do not state their own sigma_mm. > 0.
  double default_sigma_mm = 0.05;

  LossKind loss = LossKind::kNone;
  /// In units of the normalised residual (multiples of sigma). > 0.
  double loss_scale = 1.0;
  /// A sample is reported as an outlier when the length of its normalised
  /// residual after the fit exceeds this (|r| / sigma). A good sample (2-D
  /// Gaussian) exceeds t with probability exp(-t^2 / 2): 1.1% for 3, 0.22%
  /// for 3.5 (the default: about one false alarm in 15 fits of 30 samples),
  /// 0.034% for 4. > 0.
  double outlier_threshold = 3.5;

  /// k-fold holdout validation: 0 turns it off, else >= 2. Folds are a
  /// shuffle of the samples with `holdout_seed`.
  int holdout_folds = 5;
  uint64_t holdout_seed = 1;

  /// Solver limit. >= 1.
  int max_iterations = 100;
  /// The solver's stopping tolerance, used for Ceres' function, gradient
  /// and parameter tolerance alike: the fit stops when an iteration changes
  /// the cost by less than this fraction of it, or the step is below this
  /// fraction of the parameters' norm, or the largest component of the
  /// (projected) gradient of the cost is below it. The default 1e-12 lies far
  /// below the parameters' standard deviations (about 1e-4 relative), so the
  /// fit ends at the minimum to well within its uncertainty (in the
  /// benchmark, 1e-6 mm or less from it); 1e-14 reaches it to about 1e-12 mm
  /// at a couple more iterations. 0 < solver_tolerance < 1e-3.
  double solver_tolerance = 1e-12;

  /// Identifiability (singular values of the weighted Jacobian, columns
  /// scaled to unit norm). A direction whose singular value relative to the
  /// largest is below `rank_tolerance` is not identifiable (the fit fails
  /// with it); below 1 / weak_condition_number it is reported as weak.
  /// 0 < rank_tolerance < 1; weak_condition_number >= 1.
  double rank_tolerance = 1e-6;
  double weak_condition_number = 100.0;

  /// Every rule above, the nominal geometry through core's validation and
  /// the frame finite. @return INVALID_ARGUMENT naming field, value and rule.
  absl::Status Validate() const;
};

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_OPTIONS_H_
