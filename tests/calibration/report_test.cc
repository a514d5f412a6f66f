// The report's JSON round trip and the text's content.

#include "d2delta/calibration/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/calibrate.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

// Doubles equal, NaN equal to NaN.
void ExpectSame(double a, double b, const char* what) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b)) << what;
  } else {
    EXPECT_EQ(a, b) << what;
  }
}

void ExpectSameSummary(const ResidualSummary& a, const ResidualSummary& b) {
  EXPECT_EQ(a.count, b.count);
  ExpectSame(a.rms_mm, b.rms_mm, "rms_mm");
  ExpectSame(a.max_mm, b.max_mm, "max_mm");
  EXPECT_EQ(a.max_sample, b.max_sample);
  ExpectSame(a.normalised_rms, b.normalised_rms, "normalised_rms");
}

void ExpectSameCombinations(const std::vector<Combination>& a,
                            const std::vector<Combination>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].singular_value, b[i].singular_value);
    EXPECT_EQ(a[i].relative, b[i].relative);
    EXPECT_EQ(a[i].terms, b[i].terms);
  }
}

void ExpectSameReport(const CalibrationReport& a, const CalibrationReport& b) {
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
  EXPECT_EQ(a.covariance, b.covariance);
  EXPECT_EQ(a.correlation, b.correlation);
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
  EXPECT_EQ(a.solver.time_s, b.solver.time_s);
  EXPECT_EQ(a.solver.initial_cost, b.solver.initial_cost);
  EXPECT_EQ(a.solver.final_cost, b.solver.final_cost);
  EXPECT_EQ(a.solver.stages, b.solver.stages);
  EXPECT_EQ(a.notes, b.notes);
  EXPECT_EQ(ReportToText(a), ReportToText(b));
}

std::vector<Sample> Samples(uint64_t seed, int count) {
  Random rng(seed);
  std::vector<Sample> s = testing::SyntheticSamples(
      testing::PerturbedRobot(&rng), {}, count, 0.05, &rng);
  for (size_t i = 0; i < s.size(); ++i) s[i].line = static_cast<int>(i) + 2;
  return s;
}

TEST(ReportJsonTest, RoundTripsAnOkReport) {
  std::vector<Sample> samples = Samples(1, 30);
  samples[3].measured.x_mm += 2.0;  // an outlier
  CalibrationOptions o;
  o.loss = LossKind::kHuber;
  o.parameters[Parameter::kL2].has_prior = true;
  o.parameters[Parameter::kL2].prior_value = 151.0;
  o.parameters[Parameter::kL2].prior_sigma = 5.0;
  const CalibrationReport r = Calibrate(samples, o).value();
  ASSERT_EQ(r.verdict, Verdict::kOk);
  const std::string json = ReportToJson(r);
  const auto back = ReportFromJson(json, "r.json");
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameReport(r, *back);
}

TEST(ReportJsonTest, RoundTripsANotIdentifiableReport) {
  CalibrationOptions o;
  o.parameters[Parameter::kL6].free = true;
  o.holdout_folds = 0;
  const CalibrationReport r = Calibrate(Samples(2, 12), o).value();
  ASSERT_EQ(r.verdict, Verdict::kNotIdentifiable);
  const std::string json = ReportToJson(r);
  EXPECT_NE(json.find("\"text\": \"0.707 l5_mm + 0.707 l6_mm\""),
            std::string::npos)
      << json;
  const auto back = ReportFromJson(json, "r.json");
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameReport(r, *back);
  EXPECT_TRUE(std::isinf(back->identifiability.condition_number) ||
              back->identifiability.condition_number > 1e12);
}

TEST(ReportJsonTest, RejectsOtherFiles) {
  EXPECT_FALSE(ReportFromJson("{}", "x.json").ok());
  EXPECT_FALSE(ReportFromJson("{\"format\": \"other\"}", "x.json").ok());
  const CalibrationReport r =
      Calibrate(Samples(3, 10), CalibrationOptions{}).value();
  std::string json = ReportToJson(r);
  json.replace(json.find("\"verdict\": \"ok\""), 15, "\"verdict\": \"meh\"");
  const auto bad = ReportFromJson(json, "x.json");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(
      std::string(bad.status().message()).find("x.json:3: unknown verdict"),
      std::string::npos)
      << bad.status();
}

TEST(ReportTextTest, SaysWhatEachSectionMeans) {
  const CalibrationReport r =
      Calibrate(Samples(4, 30), CalibrationOptions{}).value();
  const std::string text = ReportToText(r);
  for (const char* expected :
       {"Verdict: OK", "free parameters      7: l1_mm l2_mm",
        "fixed parameters     l6_mm = 40", "Solver (Ceres",
        "converged (CONVERGENCE)", "iterations", "time", "std dev",
        "l5_minus_l6_mm", "Correlation of the free parameters",
        "singular values", "condition number",
        "every free parameter is "
        "identifiable",
        "before (nominal)", "after (all samples)", "chi-square",
        "Outliers (normalised residual > 3.5)", "Holdout validation (5-fold",
        "Calibrated geometry"}) {
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n"
                                                      << text;
  }
}

TEST(ReportTextTest, CombinationText) {
  Combination c;
  c.terms = {{Parameter::kL5, 0.7071}, {Parameter::kL6, -0.7071}};
  EXPECT_EQ(ToString(c), "0.707 l5_mm - 0.707 l6_mm");
  EXPECT_EQ(ToString(Combination{}), "(empty)");
}

}  // namespace
}  // namespace d2delta::calibration
