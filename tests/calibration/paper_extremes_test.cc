// The paper's four extreme positions (section 5, rounded to 0.1 mm) as the
// only samples: 8 residuals for 7 unknowns, too few for an OK verdict.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "d2delta/calibration/calibrate.h"

namespace d2delta::calibration {
namespace {

std::vector<Sample> PaperExtremes() {
  const struct {
    double t1, t4, x, y;
  } rows[] = {{M_PI / 4, M_PI / 2, -132.6, -90.2},
              {-M_PI / 2, -M_PI / 4, 132.6, -90.2},
              {M_PI / 4, -M_PI / 4, 0.0, -100.0},
              {-M_PI / 2, M_PI / 2, 0.0, -209.0}};
  std::vector<Sample> out;
  for (const auto& r : rows) {
    Sample s;
    s.joints = {r.t1, r.t4};
    s.measured = {r.x, r.y};
    out.push_back(s);
  }
  return out;
}

TEST(PaperExtremesTest, FitPassesThroughThemAndIsOnlyLowRedundancy) {
  CalibrationOptions o;
  o.holdout_folds = 0;
  const CalibrationReport r = Calibrate(PaperExtremes(), o).value();
  EXPECT_TRUE(r.solver.converged) << ReportToText(r);
  EXPECT_TRUE(r.identifiability.identifiable) << ReportToText(r);
  EXPECT_EQ(r.residual_count, 8);
  EXPECT_EQ(r.free_count, 7);
  EXPECT_EQ(r.degrees_of_freedom, 1);
  // The nominal geometry is the paper's symmetric fit: within 0.14 mm. The
  // fit passes through all four (the points are rounded to 0.1 mm) by
  // bending both joint offsets by 0.0058 rad: a zero residual that says
  // nothing about the measurements or the model.
  EXPECT_LE(r.before.max_mm, 0.14);
  EXPECT_LT(r.after.max_mm, 1e-6);
  EXPECT_NEAR(r.estimate(Parameter::kTheta1Offset).value, 0.0058, 5e-5);
  EXPECT_NEAR(r.estimate(Parameter::kTheta4Offset).value, -0.0058, 5e-5);
  // Hence not OK.
  EXPECT_EQ(r.verdict, Verdict::kLowRedundancy);
  const std::string text = ReportToText(r);
  EXPECT_NE(text.find("Verdict: LOW REDUNDANCY: the solver converged and "
                      "every free parameter is identifiable, but with 1 "
                      "residual degree of freedom (fewer than 3) the "
                      "residuals cannot reveal a bad measurement or a wrong "
                      "model"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("only 1 residual degree of freedom remains (8 "
                      "residuals + 0 priors for 7 unknowns): with so few "
                      "redundant measurements the parameters can absorb a "
                      "bad measurement or a model error"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("the uncertainty is barely estimable"),
            std::string::npos);
}

TEST(PaperExtremesTest, FreeingTheDeviceFrameIsRankDeficient) {
  CalibrationOptions o;
  o.holdout_folds = 0;
  o.parameters.SetFrameFree(true);
  const CalibrationReport r = Calibrate(PaperExtremes(), o).value();
  EXPECT_EQ(r.verdict, Verdict::kNotIdentifiable);
  EXPECT_EQ(r.free_count, 10);
  EXPECT_LE(r.identifiability.rank, 8);  // 8 residuals
  EXPECT_GE(r.identifiability.not_identifiable.size(), 2u);
  EXPECT_FALSE(r.covariance_available);
  EXPECT_EQ(r.degrees_of_freedom, -2);
  const std::string text = ReportToText(r);
  EXPECT_NE(text.find("NOT IDENTIFIABLE"), std::string::npos) << text;
  EXPECT_NE(text.find("no residual degree of freedom remains"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace d2delta::calibration
