#ifndef D2DELTA_TESTS_CALIBRATION_REPORT_COMPARE_H_
#define D2DELTA_TESTS_CALIBRATION_REPORT_COMPARE_H_

// ExpectSameReport: every field of two CalibrationReports equal (NaN equal
// to NaN; the solver's time to the nanosecond, as the result message keeps
// it), and their texts.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "d2delta/calibration/parameters.h"
#include "d2delta/calibration/report.h"

namespace d2delta::calibration::testing {

// Doubles equal, NaN equal to NaN.
inline void ExpectSame(double a, double b, const char* what) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b)) << what;
  } else {
    EXPECT_EQ(a, b) << what;
  }
}

inline void ExpectSameMatrix(const std::vector<std::vector<double>>& a,
                             const std::vector<std::vector<double>>& b,
                             const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), b[i].size()) << what;
    for (size_t k = 0; k < a[i].size(); ++k) ExpectSame(a[i][k], b[i][k], what);
  }
}

inline void ExpectSameSummary(const ResidualSummary& a,
                              const ResidualSummary& b) {
  EXPECT_EQ(a.count, b.count);
  ExpectSame(a.rms_mm, b.rms_mm, "rms_mm");
  ExpectSame(a.max_mm, b.max_mm, "max_mm");
  EXPECT_EQ(a.max_sample, b.max_sample);
  ExpectSame(a.normalised_rms, b.normalised_rms, "normalised_rms");
}

inline void ExpectSameCombinations(const std::vector<Combination>& a,
                                   const std::vector<Combination>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].singular_value, b[i].singular_value);
    EXPECT_EQ(a[i].relative, b[i].relative);
    EXPECT_EQ(a[i].terms, b[i].terms);
  }
}

inline void ExpectSameReport(const CalibrationReport& a,
                             const CalibrationReport& b) {
  EXPECT_EQ(a.verdict, b.verdict);
  EXPECT_EQ(a.sample_count, b.sample_count);
  EXPECT_EQ(a.default_sigma_mm, b.default_sigma_mm);
  EXPECT_EQ(a.loss, b.loss);
  EXPECT_EQ(a.loss_scale, b.loss_scale);
  EXPECT_EQ(a.outlier_threshold, b.outlier_threshold);
  EXPECT_EQ(a.rank_tolerance, b.rank_tolerance);
  EXPECT_EQ(a.weak_condition_number, b.weak_condition_number);
  ASSERT_EQ(a.parameters.size(), b.parameters.size());
  for (size_t i = 0; i < a.parameters.size(); ++i) {
    const ParameterEstimate& x = a.parameters[i];
    const ParameterEstimate& y = b.parameters[i];
    EXPECT_EQ(x.parameter, y.parameter);
    EXPECT_EQ(x.free, y.free);
    EXPECT_EQ(x.start, y.start);
    EXPECT_EQ(x.value, y.value);
    ExpectSame(x.std_dev, y.std_dev, "std_dev");
    EXPECT_EQ(x.has_prior, y.has_prior);
    if (x.has_prior) {
      EXPECT_EQ(x.prior_value, y.prior_value);
      EXPECT_EQ(x.prior_sigma, y.prior_sigma);
    }
    EXPECT_EQ(x.prior_ignored, y.prior_ignored);
  }
  EXPECT_EQ(ToVector(a.calibrated, a.frame), ToVector(b.calibrated, b.frame));
  EXPECT_EQ(a.calibrated.limits.theta4_min_rad,
            b.calibrated.limits.theta4_min_rad);
  EXPECT_EQ(a.calibrated.assembly_mode, b.calibrated.assembly_mode);
  EXPECT_EQ(a.calibrated.working_mode, b.calibrated.working_mode);
  EXPECT_EQ(a.calibrated_valid, b.calibrated_valid);
  EXPECT_EQ(a.calibrated_error, b.calibrated_error);
  EXPECT_EQ(a.covariance_available, b.covariance_available);
  EXPECT_EQ(a.covariance_note, b.covariance_note);
  EXPECT_EQ(a.free_parameters, b.free_parameters);
  ExpectSameMatrix(a.covariance, b.covariance, "covariance");
  ExpectSameMatrix(a.correlation, b.correlation, "correlation");
  const IdentifiabilityReport& p = a.identifiability;
  const IdentifiabilityReport& q = b.identifiability;
  EXPECT_EQ(p.columns, q.columns);
  EXPECT_EQ(p.column_norms, q.column_norms);
  EXPECT_EQ(p.singular_values, q.singular_values);
  EXPECT_EQ(p.condition_number, q.condition_number);
  EXPECT_EQ(p.rank, q.rank);
  EXPECT_EQ(p.identifiable, q.identifiable);
  ExpectSameCombinations(p.not_identifiable, q.not_identifiable);
  ExpectSameCombinations(p.weak, q.weak);
  EXPECT_EQ(p.has_priors, q.has_priors);
  EXPECT_EQ(p.data_rank, q.data_rank);
  ExpectSameCombinations(p.data_not_identifiable, q.data_not_identifiable);
  EXPECT_EQ(a.residual_count, b.residual_count);
  EXPECT_EQ(a.prior_count, b.prior_count);
  EXPECT_EQ(a.free_count, b.free_count);
  EXPECT_EQ(a.degrees_of_freedom, b.degrees_of_freedom);
  ExpectSame(a.chi_square, b.chi_square, "chi_square");
  ExpectSame(a.reduced_chi_square, b.reduced_chi_square, "reduced");
  ExpectSame(a.reduced_chi_square_low, b.reduced_chi_square_low, "low");
  ExpectSame(a.reduced_chi_square_high, b.reduced_chi_square_high, "high");
  ExpectSameSummary(a.before, b.before);
  ExpectSameSummary(a.after, b.after);
  ExpectSameSummary(a.after_inliers, b.after_inliers);
  ASSERT_EQ(a.residuals.size(), b.residuals.size());
  for (size_t i = 0; i < a.residuals.size(); ++i) {
    EXPECT_EQ(a.residuals[i].index, b.residuals[i].index);
    EXPECT_EQ(a.residuals[i].line, b.residuals[i].line);
    EXPECT_EQ(a.residuals[i].dx_mm, b.residuals[i].dx_mm);
    EXPECT_EQ(a.residuals[i].dy_mm, b.residuals[i].dy_mm);
    EXPECT_EQ(a.residuals[i].sigma_mm, b.residuals[i].sigma_mm);
    EXPECT_EQ(a.residuals[i].normalised, b.residuals[i].normalised);
    EXPECT_EQ(a.residuals[i].outlier, b.residuals[i].outlier);
  }
  EXPECT_EQ(a.outliers, b.outliers);
  EXPECT_EQ(a.holdout.performed, b.holdout.performed);
  EXPECT_EQ(a.holdout.note, b.holdout.note);
  EXPECT_EQ(a.holdout.folds, b.holdout.folds);
  EXPECT_EQ(a.holdout.failed_folds, b.holdout.failed_folds);
  ExpectSameSummary(a.holdout.summary, b.holdout.summary);
  EXPECT_EQ(a.solver.converged, b.solver.converged);
  EXPECT_EQ(a.solver.usable, b.solver.usable);
  EXPECT_EQ(a.solver.termination, b.solver.termination);
  EXPECT_EQ(a.solver.message, b.solver.message);
  EXPECT_EQ(a.solver.iterations, b.solver.iterations);
  EXPECT_EQ(a.solver.successful_iterations, b.solver.successful_iterations);
  // Kept to the nanosecond (CalibrationResult.solve_duration).
  EXPECT_NEAR(a.solver.time_s, b.solver.time_s, 0.5e-9);
  EXPECT_EQ(a.solver.initial_cost, b.solver.initial_cost);
  EXPECT_EQ(a.solver.final_cost, b.solver.final_cost);
  EXPECT_EQ(a.solver.stages, b.solver.stages);
  EXPECT_EQ(a.notes, b.notes);
  CalibrationReport same_time = b;
  same_time.solver.time_s = a.solver.time_s;
  EXPECT_EQ(ReportToText(a), ReportToText(same_time));
}

}  // namespace d2delta::calibration::testing

#endif  // D2DELTA_TESTS_CALIBRATION_REPORT_COMPARE_H_
