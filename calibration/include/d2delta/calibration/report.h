#ifndef D2DELTA_CALIBRATION_REPORT_H_
#define D2DELTA_CALIBRATION_REPORT_H_

/// @file
/// The outcome of a calibration fit as a value type, its JSON form (the
/// JSON of its schema, the message d2delta.v1.CalibrationResult:
/// result_proto.h, result_json.h) and a readable text in the spirit of
/// Ceres' FullReport. docs/calibration.md explains every line.

#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/calibration/options.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/core/geometry.h"

namespace d2delta::calibration {

/// One parameter's start value, fitted value and uncertainty.
struct ParameterEstimate {
  Parameter parameter = Parameter::kL1;
  bool free = false;
  double start = 0.0;  ///< The nominal (start) value.
  double value = 0.0;  ///< Fitted; equal to `start` when fixed.
  /// Standard deviation from the covariance (ceres::Covariance), with the
  /// stated measurement sigmas. NaN when fixed or not available.
  double std_dev = 0.0;
  bool has_prior = false;
  double prior_value = 0.0;
  double prior_sigma = 0.0;
  bool prior_ignored = false;  ///< A prior given for a fixed parameter.
};

/// A direction in the space of the free parameters, as the unit right
/// singular vector of the column-scaled weighted Jacobian (each parameter
/// measured in units of 1 / its column norm, so the vector is unit-free).
struct Combination {
  double singular_value = 0.0;  ///< Of the column-scaled Jacobian.
  double relative = 0.0;        ///< singular_value / the largest one.
  /// Components with |coefficient| >= 0.05, largest first (to 3 decimals;
  /// ties in parameter order); the sign is
  /// chosen so that the largest is positive.
  std::vector<std::pair<Parameter, double>> terms;
};

/// "0.707 l5_mm + 0.707 l6_mm".
std::string ToString(const Combination& c);

/// Identifiability from the singular values of the weighted Jacobian at the
/// solution (rows: every sample's two normalised residuals, weighted by the
/// robust loss' sqrt(rho'), and every prior; columns: the free parameters,
/// scaled to unit norm).
struct IdentifiabilityReport {
  std::vector<Parameter> columns;       ///< The free parameters, in order.
  std::vector<double> column_norms;     ///< Per unit of each parameter.
  std::vector<double> singular_values;  ///< Descending.
  double condition_number = 0.0;        ///< Largest / smallest (inf if 0).
  int rank = 0;  ///< Singular values above rank_tolerance * the largest.
  bool identifiable = false;  ///< rank == number of free parameters.
  /// Directions below rank_tolerance: not identifiable from data + priors.
  std::vector<Combination> not_identifiable;
  /// Directions between rank_tolerance and 1 / weak_condition_number.
  std::vector<Combination> weak;
  /// The same analysis without the prior rows (only when priors are used):
  /// directions that only the priors determine.
  bool has_priors = false;
  int data_rank = 0;
  std::vector<Combination> data_not_identifiable;
};

/// Residual statistics over a set of samples. rms_mm is the RMS of the
/// residual vectors' lengths, max_mm the largest length; normalised_rms is
/// the RMS of the normalised coordinates (r_x / sigma, r_y / sigma), about 1
/// for pure measurement noise.
struct ResidualSummary {
  int count = 0;
  double rms_mm = 0.0;
  double max_mm = 0.0;
  int max_sample = -1;  ///< Index of the sample with max_mm.
  double normalised_rms = 0.0;
};

/// One sample's residual after the fit: model minus measured (robot frame).
struct SampleResidual {
  int index = 0;
  int line = 0;
  double dx_mm = 0.0;
  double dy_mm = 0.0;
  double sigma_mm = 0.0;    ///< As used (the default where none was given).
  double normalised = 0.0;  ///< |(dx, dy)| / sigma.
  bool outlier = false;     ///< normalised > outlier_threshold.
};

/// k-fold holdout: each fold is fitted without its samples (from the
/// nominal start), then predicts them. Separate from the fit residual.
struct HoldoutReport {
  bool performed = false;
  std::string note;  ///< Why it was skipped, or remarks.
  int folds = 0;
  int failed_folds = 0;     ///< Folds whose fit did not converge.
  ResidualSummary summary;  ///< Over every held-out prediction.
};

/// What the solver did, in plain words.
struct SolverReport {
  bool converged = false;   ///< Ceres terminated with CONVERGENCE.
  bool usable = false;      ///< Ceres' IsSolutionUsable().
  std::string termination;  ///< "CONVERGENCE", "NO_CONVERGENCE", "FAILURE".
  std::string message;  ///< Ceres' reason ("Function tolerance reached...").
  int iterations = 0;
  int successful_iterations = 0;
  double time_s = 0.0;
  double initial_cost = 0.0;  ///< Ceres cost (half the robustified chi-square).
  double final_cost = 0.0;
  int stages = 1;  ///< 2 when a robust fit was started with a wider scale.
};

/// From the best to the worst; only kOk may be applied from a job and makes
/// d2calib exit with 0.
enum class Verdict {
  kOk,  ///< Converged, identifiable, valid, enough redundancy.
  /// Converged, identifiable and valid, but with fewer than
  /// kMinDegreesOfFreedomForOk residual degrees of freedom: the parameters
  /// can absorb a bad measurement or a model error and still leave small
  /// residuals, so the residuals cannot reveal either (the paper's four
  /// extremes fit to zero by bending both joint offsets by 0.0058 rad).
  kLowRedundancy,
  kNotConverged,     ///< The solver did not converge.
  kNotIdentifiable,  ///< Some combination is not identifiable.
  kInvalidGeometry,  ///< The fitted geometry fails core's validation.
};
/// "ok", "low_redundancy", "not_converged", ...
const char* ToString(Verdict v);

/// The fewest residual degrees of freedom (CalibrationReport::
/// degrees_of_freedom) with which a fit can be kOk; with 0, 1 or 2 it is at
/// best kLowRedundancy.
inline constexpr int kMinDegreesOfFreedomForOk = 3;

struct CalibrationReport {
  // Inputs.
  int sample_count = 0;
  double default_sigma_mm = 0.0;
  LossKind loss = LossKind::kNone;
  double loss_scale = 0.0;
  double outlier_threshold = 0.0;
  double rank_tolerance = 0.0;
  double weak_condition_number = 0.0;

  /// Every parameter, in vector order (fixed ones included).
  std::vector<ParameterEstimate> parameters;
  /// The fitted model as core geometry (limits and modes of the nominal) and
  /// the fitted device frame.
  core::GeometrySpec calibrated;
  DeviceFrame frame;
  bool calibrated_valid = false;
  std::string calibrated_error;  ///< core's message when not valid.

  /// Covariance and correlation of the free parameters (order:
  /// free_parameters), from ceres::Covariance.
  bool covariance_available = false;
  std::string covariance_note;
  std::vector<Parameter> free_parameters;
  std::vector<std::vector<double>> covariance;
  std::vector<std::vector<double>> correlation;

  IdentifiabilityReport identifiability;

  /// Counts: measurement residuals (2 per sample), prior residuals, free
  /// parameters; degrees of freedom = residuals + priors - free, where the
  /// residuals are those of every sample with loss kNone and those of the
  /// samples that are not outliers with a robust loss.
  int residual_count = 0;
  int prior_count = 0;
  int free_count = 0;
  int degrees_of_freedom = 0;
  /// Sum of the same samples' squared normalised residuals plus priors',
  /// without the robust loss, and its ratio to the degrees of freedom
  /// (NaN when dof <= 0) with the 99% interval expected if the stated sigmas
  /// are right (Wilson-Hilferty approximation).
  double chi_square = 0.0;
  double reduced_chi_square = 0.0;
  double reduced_chi_square_low = 0.0;
  double reduced_chi_square_high = 0.0;

  ResidualSummary before;         ///< At the nominal start, all samples.
  ResidualSummary after;          ///< After the fit, all samples.
  ResidualSummary after_inliers;  ///< After the fit, outliers left out.
  std::vector<SampleResidual> residuals;
  std::vector<int> outliers;  ///< Sample indices, ascending.

  HoldoutReport holdout;
  SolverReport solver;

  /// Remarks in plain words (L5/L6, degrees of freedom, ignored priors...).
  std::vector<std::string> notes;
  Verdict verdict = Verdict::kOk;

  const ParameterEstimate& estimate(Parameter p) const {
    return parameters[Index(p)];
  }
};

/// The report as a result file: ResultToJson(ToProto(report))
/// (result_json.h, result_proto.h).
std::string ReportToJson(const CalibrationReport& report);

/// Reads ReportToJson's output: FromProto(ResultFromJson(text)).
/// @return INVALID_ARGUMENT naming `source` and the problem (the field, or
///   a legacy file, which holds only the geometry).
absl::StatusOr<CalibrationReport> ReportFromJson(absl::string_view text,
                                                 absl::string_view source);

/// Readable text: the model, the solver outcome, the parameter table with
/// standard deviations, the correlation matrix, identifiability, residuals
/// before/after, outliers, holdout, notes and the verdict.
std::string ReportToText(const CalibrationReport& report);

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_REPORT_H_
