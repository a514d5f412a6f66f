// The report's round trip through its schema (struct -> message -> JSON
// -> message -> struct) for each kind of verdict, and the text's content.
// The JSON itself, the reader's errors and old files:
// result_proto_test.cc.

#include "d2delta/calibration/report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/calibrate.h"
#include "report_compare.h"

namespace d2delta::calibration {
namespace {

using testing::ExpectSameReport;
using testing::Random;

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
  EXPECT_NE(json.find("\"0.707 l5_mm + 0.707 l6_mm\""), std::string::npos)
      << json;
  const auto back = ReportFromJson(json, "r.json");
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameReport(r, *back);
  EXPECT_TRUE(std::isinf(back->identifiability.condition_number) ||
              back->identifiability.condition_number > 1e12);
}

TEST(ReportJsonTest, RoundTripsLowRedundancyReports) {
  // 3 samples and a prior for 7 unknowns: no degree of freedom, so the
  // reduced chi-square and its range are NaN.
  CalibrationOptions o;
  o.holdout_folds = 0;
  o.parameters[Parameter::kL2].has_prior = true;
  o.parameters[Parameter::kL2].prior_value = 151.744;
  o.parameters[Parameter::kL2].prior_sigma = 1.0;
  const CalibrationReport r0 = Calibrate(Samples(5, 3), o).value();
  ASSERT_EQ(r0.degrees_of_freedom, 0);
  ASSERT_EQ(r0.verdict, Verdict::kLowRedundancy) << ReportToText(r0);
  ASSERT_TRUE(std::isnan(r0.reduced_chi_square_high));
  const auto back0 = ReportFromJson(ReportToJson(r0), "r.json");
  ASSERT_TRUE(back0.ok()) << back0.status();
  ExpectSameReport(r0, *back0);

  // The device frame free with priors, and an ignored prior on the fixed
  // L6: 4 samples + 3 priors for 10 unknowns, 1 degree of freedom.
  CalibrationOptions f;
  f.holdout_folds = 0;
  f.parameters.SetFrameFree(true);
  for (const Parameter p :
       {Parameter::kFrameX, Parameter::kFrameY, Parameter::kFrameRotation}) {
    f.parameters[p].has_prior = true;
    f.parameters[p].prior_sigma = 0.01;
  }
  f.parameters[Parameter::kL6].has_prior = true;
  f.parameters[Parameter::kL6].prior_value = 40.0;
  f.parameters[Parameter::kL6].prior_sigma = 1.0;
  const CalibrationReport r1 = Calibrate(Samples(6, 4), f).value();
  ASSERT_EQ(r1.degrees_of_freedom, 1);
  ASSERT_EQ(r1.verdict, Verdict::kLowRedundancy) << ReportToText(r1);
  ASSERT_TRUE(r1.estimate(Parameter::kL6).prior_ignored);
  const auto back1 = ReportFromJson(ReportToJson(r1), "r.json");
  ASSERT_TRUE(back1.ok()) << back1.status();
  ExpectSameReport(r1, *back1);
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
