// Calibrate(): recovery of a known robot, residual statistics, holdout,
// priors, the device frame, outliers and input errors.

#include "d2delta/calibration/calibrate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/suggest.h"
#include "d2delta/util/error_info.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

TEST(CalibrateTest, RecoversANoiseFreeRobotExactly) {
  Random rng(1);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  const std::vector<Sample> samples =
      testing::SyntheticSamples(truth, {}, 20, 0.0, &rng);
  const CalibrationReport r = Calibrate(samples, CalibrationOptions{}).value();
  ASSERT_EQ(r.verdict, Verdict::kOk) << ReportToText(r);
  const ParameterVector t = ToVector(truth, {});
  for (const Parameter p : kAllParameters) {
    EXPECT_NEAR(r.estimate(p).value, t[Index(p)], 1e-7) << ParameterName(p);
  }
  EXPECT_LT(r.after.max_mm, 1e-7);
  EXPECT_GT(r.before.rms_mm, 0.5);
  EXPECT_TRUE(r.calibrated_valid);
  EXPECT_NEAR(r.calibrated.l1_mm, truth.l1_mm, 1e-7);
  EXPECT_NEAR(r.calibrated.theta4_offset_rad, truth.theta4_offset_rad, 1e-9);
  EXPECT_TRUE(r.solver.converged);
  EXPECT_EQ(r.solver.termination, "CONVERGENCE");
  EXPECT_GT(r.solver.iterations, 0);
  EXPECT_GT(r.solver.initial_cost, r.solver.final_cost);
}

TEST(CalibrateTest, StatisticsAndHoldoutMatchTheNoise) {
  Random rng(2);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  const std::vector<Sample> samples =
      testing::SyntheticSamples(truth, {}, 60, 0.05, &rng);
  CalibrationOptions o;
  o.holdout_folds = 5;
  const CalibrationReport r = Calibrate(samples, o).value();
  ASSERT_EQ(r.verdict, Verdict::kOk);
  EXPECT_EQ(r.residual_count, 120);
  EXPECT_EQ(r.free_count, 7);
  EXPECT_EQ(r.degrees_of_freedom, 113);
  EXPECT_GT(r.reduced_chi_square, r.reduced_chi_square_low);
  EXPECT_LT(r.reduced_chi_square, r.reduced_chi_square_high);
  EXPECT_LT(r.reduced_chi_square_low, 1.0);
  EXPECT_GT(r.reduced_chi_square_high, 1.0);
  // Per-coordinate normalised RMS near 1 (a little below: 7 parameters fit).
  EXPECT_NEAR(r.after.normalised_rms, 1.0, 0.2);
  EXPECT_NEAR(r.after.rms_mm, 0.05 * std::sqrt(2.0), 0.02);
  // Holdout: every sample predicted once by a fit that did not see it;
  // prediction errors are a little larger than fit residuals.
  ASSERT_TRUE(r.holdout.performed) << r.holdout.note;
  EXPECT_EQ(r.holdout.summary.count, 60);
  EXPECT_EQ(r.holdout.failed_folds, 0);
  EXPECT_GT(r.holdout.summary.rms_mm, r.after.rms_mm);
  EXPECT_LT(r.holdout.summary.normalised_rms, 1.5);
  // Correlation matrix: unit diagonal, symmetric, within [-1, 1].
  ASSERT_EQ(r.correlation.size(), 7u);
  for (size_t a = 0; a < 7; ++a) {
    EXPECT_NEAR(r.correlation[a][a], 1.0, 1e-12);
    for (size_t b = 0; b < 7; ++b) {
      EXPECT_NEAR(r.correlation[a][b], r.correlation[b][a], 1e-12);
      EXPECT_LE(std::fabs(r.correlation[a][b]), 1.0 + 1e-12);
    }
  }
  // Fixed parameters keep their start and have no standard deviation.
  EXPECT_EQ(r.estimate(Parameter::kL6).value, 40.0);
  EXPECT_TRUE(std::isnan(r.estimate(Parameter::kL6).std_dev));
}

TEST(CalibrateTest, HoldoutSkipsWithTooFewSamples) {
  Random rng(3);
  const std::vector<Sample> samples =
      testing::SyntheticSamples(core::GeometrySpec{}, {}, 4, 0.05, &rng);
  CalibrationOptions o;
  o.holdout_folds = 5;
  const CalibrationReport r = Calibrate(samples, o).value();
  EXPECT_FALSE(r.holdout.performed);
  EXPECT_NE(r.holdout.note.find("fewer samples (4) than folds (5)"),
            std::string::npos);
  o.holdout_folds = 2;
  const CalibrationReport r2 = Calibrate(samples, o).value();
  EXPECT_FALSE(r2.holdout.performed);
  EXPECT_NE(r2.holdout.note.find("only 4 residuals for 7 unknowns"),
            std::string::npos)
      << r2.holdout.note;
}

// The verdict's threshold: OK needs kMinDegreesOfFreedomForOk = 3 residual
// degrees of freedom (2 per sample + 1 per prior - 7 unknowns); 0, 1 and 2
// give LOW REDUNDANCY, with a note saying why.
TEST(CalibrateTest, AnOkVerdictNeedsThreeResidualDegreesOfFreedom) {
  // Noise-free samples of a robot near the nominal one at 5 suggested
  // (D-optimal, greedy: the first k are the best k) poses, so that even the
  // exactly determined fit (3 samples and a prior on l2_mm) is well
  // conditioned.
  Random rng(17);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng, 0.5, 0.002);
  ParameterSettings with_prior;
  with_prior[Parameter::kL2].has_prior = true;
  with_prior[Parameter::kL2].prior_value = 151.744;
  with_prior[Parameter::kL2].prior_sigma = 2.0;
  const PoseSuggestion suggested =
      SuggestPoses(core::GeometrySpec{}, {}, with_prior, 5, SuggestOptions{})
          .value();
  std::vector<core::JointAngles> poses;
  for (const SuggestedPose& p : suggested.poses) poses.push_back(p.joints);
  const std::vector<Sample> all =
      testing::MeasureAll(truth, {}, poses, 0.0, &rng);
  const struct {
    int samples;
    bool prior;
    int dof;
    Verdict verdict;
    const char* note;
  } cases[] = {
      {3, true, 0, Verdict::kLowRedundancy,
       "no residual degree of freedom remains (6 residuals + 1 priors for 7 "
       "unknowns)"},
      {4, false, 1, Verdict::kLowRedundancy,
       "only 1 residual degree of freedom remains (8 residuals + 0 priors "
       "for 7 unknowns): with so few redundant measurements"},
      {4, true, 2, Verdict::kLowRedundancy,
       "only 2 residual degrees of freedom remain (8 residuals + 1 priors "
       "for 7 unknowns): with so few redundant measurements"},
      {5, false, 3, Verdict::kOk,
       "only 3 residual degrees of freedom remain (10 residuals + 0 priors "
       "for 7 unknowns): the residuals barely estimate"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.dof);
    CalibrationOptions o;
    o.holdout_folds = 0;
    if (c.prior) o.parameters = with_prior;
    const std::vector<Sample> samples(all.begin(), all.begin() + c.samples);
    const CalibrationReport r = Calibrate(samples, o).value();
    const std::string text = ReportToText(r);
    EXPECT_TRUE(r.solver.converged) << text;
    EXPECT_TRUE(r.identifiability.identifiable) << text;
    EXPECT_TRUE(r.calibrated_valid) << text;
    EXPECT_EQ(r.degrees_of_freedom, c.dof);
    EXPECT_EQ(r.verdict, c.verdict) << text;
    EXPECT_NE(text.find(c.note), std::string::npos) << text;
    const bool low = c.verdict == Verdict::kLowRedundancy;
    EXPECT_EQ(text.find("Verdict: LOW REDUNDANCY") != std::string::npos, low);
    EXPECT_EQ(text.find("Verdict: OK") != std::string::npos, !low);
  }
}

TEST(CalibrateTest, RecoversTheDeviceFrame) {
  Random rng(4);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  const DeviceFrame frame{12.0, -7.0, 0.03};
  const std::vector<Sample> samples =
      testing::SyntheticSamples(truth, frame, 40, 0.0, &rng);
  CalibrationOptions o;
  o.parameters.SetFrameFree(true);
  const CalibrationReport r = Calibrate(samples, o).value();
  ASSERT_TRUE(r.solver.converged);
  EXPECT_NEAR(r.frame.x_mm, 12.0, 1e-6);
  EXPECT_NEAR(r.frame.y_mm, -7.0, 1e-6);
  EXPECT_NEAR(r.frame.rotation_rad, 0.03, 1e-8);
  EXPECT_NEAR(r.calibrated.theta1_offset_rad, truth.theta1_offset_rad, 1e-8);
}

TEST(CalibrateTest, PriorPullsAndCounts) {
  Random rng(5);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  const std::vector<Sample> samples =
      testing::SyntheticSamples(truth, {}, 30, 0.05, &rng);
  CalibrationOptions o;
  o.holdout_folds = 0;
  const CalibrationReport free_fit = Calibrate(samples, o).value();
  // A tight prior at a wrong value pulls L1 to it.
  o.parameters[Parameter::kL1].has_prior = true;
  o.parameters[Parameter::kL1].prior_value = truth.l1_mm + 1.0;
  o.parameters[Parameter::kL1].prior_sigma = 1e-4;
  const CalibrationReport pulled = Calibrate(samples, o).value();
  EXPECT_NEAR(pulled.estimate(Parameter::kL1).value, truth.l1_mm + 1.0, 1e-3);
  EXPECT_EQ(pulled.prior_count, 1);
  EXPECT_EQ(pulled.degrees_of_freedom, 60 + 1 - 7);
  EXPECT_LT(pulled.estimate(Parameter::kL1).std_dev, 1e-4);
  // ... and the scatter then exceeds what sigma predicts: said so.
  EXPECT_GT(pulled.reduced_chi_square, pulled.reduced_chi_square_high);
  EXPECT_NE(ReportToText(pulled).find("the residual scatter is larger"),
            std::string::npos);
  // A loose prior hardly matters.
  o.parameters[Parameter::kL1].prior_sigma = 100.0;
  const CalibrationReport loose = Calibrate(samples, o).value();
  EXPECT_NEAR(loose.estimate(Parameter::kL1).value,
              free_fit.estimate(Parameter::kL1).value, 1e-3);
  // A prior on a fixed parameter is ignored, and said so.
  o.parameters[Parameter::kL6].has_prior = true;
  o.parameters[Parameter::kL6].prior_value = 41.0;
  o.parameters[Parameter::kL6].prior_sigma = 0.1;
  const CalibrationReport ignored = Calibrate(samples, o).value();
  EXPECT_TRUE(ignored.estimate(Parameter::kL6).prior_ignored);
  EXPECT_EQ(ignored.prior_count, 1);
  EXPECT_NE(ReportToText(ignored).find("the prior on l6_mm is ignored"),
            std::string::npos);
}

TEST(CalibrateTest, PerSampleSigmaWeighsTheFit) {
  Random rng(6);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  std::vector<Sample> samples =
      testing::SyntheticSamples(truth, {}, 30, 0.0, &rng);
  // One sample 0.5 mm off but declared with sigma 10 mm: no outlier, and it
  // hardly moves the fit.
  samples[4].measured.x_mm += 0.5;
  samples[4].sigma_mm = 10.0;
  CalibrationOptions o;
  o.default_sigma_mm = 0.001;
  o.holdout_folds = 0;
  const CalibrationReport r = Calibrate(samples, o).value();
  EXPECT_TRUE(r.outliers.empty());
  EXPECT_EQ(r.residuals[4].sigma_mm, 10.0);
  EXPECT_EQ(r.residuals[5].sigma_mm, 0.001);
  EXPECT_NEAR(r.estimate(Parameter::kL1).value, truth.l1_mm, 1e-3);
}

TEST(CalibrateTest, OutliersAreReportedWithTheirLines) {
  Random rng(7);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  std::vector<Sample> samples =
      testing::SyntheticSamples(truth, {}, 30, 0.05, &rng);
  for (size_t i = 0; i < samples.size(); ++i) {
    samples[i].line = static_cast<int>(i) + 2;
  }
  samples[10].measured.y_mm += 3.0;
  CalibrationOptions o;
  o.loss = LossKind::kCauchy;
  o.holdout_folds = 0;
  const CalibrationReport r = Calibrate(samples, o).value();
  ASSERT_EQ(r.outliers.size(), 1u) << ReportToText(r);
  EXPECT_EQ(r.outliers[0], 10);
  EXPECT_TRUE(r.residuals[10].outlier);
  EXPECT_NEAR(r.residuals[10].dy_mm, -3.0, 0.25);
  EXPECT_EQ(r.after_inliers.count, 29);
  EXPECT_EQ(r.after.max_sample, 10);
  EXPECT_NE(ReportToText(r).find("sample 10 (line 12)"), std::string::npos);
}

TEST(CalibrateTest, NotConvergedIsAVerdict) {
  Random rng(8);
  const std::vector<Sample> samples = testing::SyntheticSamples(
      testing::PerturbedRobot(&rng), {}, 30, 0.05, &rng);
  CalibrationOptions o;
  o.max_iterations = 1;
  o.holdout_folds = 0;
  const CalibrationReport r = Calibrate(samples, o).value();
  EXPECT_EQ(r.verdict, Verdict::kNotConverged);
  EXPECT_FALSE(r.solver.converged);
  EXPECT_EQ(r.solver.termination, "NO_CONVERGENCE");
  EXPECT_NE(ReportToText(r).find("NOT CONVERGED"), std::string::npos);
}

TEST(CalibrateTest, InputErrors) {
  const CalibrationOptions o;
  EXPECT_EQ(Calibrate({}, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  Sample unmeasured;
  unmeasured.measured_valid = false;
  unmeasured.line = 7;
  const auto a = Calibrate({unmeasured}, o);
  EXPECT_NE(
      std::string(a.status().message()).find("sample 0 (line 7): not measured"),
      std::string::npos)
      << a.status();
  // Short distal links (paper-notes' example): at theta = (0, 0) their
  // circles are 146.966 mm apart, more than L2 + L3 = 120 mm.
  CalibrationOptions short_links;
  short_links.nominal.l2_mm = short_links.nominal.l3_mm = 60.0;
  Sample apart;
  apart.joints = {0.0, 0.0};
  apart.line = 3;
  const auto b = Calibrate({apart}, short_links);
  EXPECT_NE(std::string(b.status().message()).find("do not assemble"),
            std::string::npos)
      << b.status();
  Sample negative;
  negative.sigma_mm = -1.0;
  EXPECT_FALSE(Calibrate({negative}, o).ok());
  CalibrationOptions bad;
  bad.default_sigma_mm = 0.0;
  const auto c = Calibrate({Sample{}}, bad);
  EXPECT_EQ(util::ErrorField(c.status()), "default_sigma_mm");
}

}  // namespace
}  // namespace d2delta::calibration
