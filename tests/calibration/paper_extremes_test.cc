// The paper's four extreme positions (section 5, rounded to 0.1 mm) as the
// only samples: 8 residuals for 7 unknowns.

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

TEST(PaperExtremesTest, FitReproducesThemWithOneDegreeOfFreedomLeft) {
  CalibrationOptions o;
  o.holdout_folds = 0;
  const CalibrationReport r = Calibrate(PaperExtremes(), o).value();
  EXPECT_TRUE(r.solver.converged) << ReportToText(r);
  EXPECT_TRUE(r.identifiability.identifiable) << ReportToText(r);
  EXPECT_LE(r.after.max_mm, 0.15) << ReportToText(r);
  EXPECT_EQ(r.residual_count, 8);
  EXPECT_EQ(r.free_count, 7);
  EXPECT_EQ(r.degrees_of_freedom, 1);
  const std::string text = ReportToText(r);
  EXPECT_NE(text.find("only 1 residual degree of freedom remains (8 "
                      "residuals + 0 priors for 7 unknowns)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("the uncertainty is barely estimable"),
            std::string::npos);
  // The nominal geometry is the paper's symmetric fit: within 0.14 mm.
  EXPECT_LE(r.before.max_mm, 0.14);
  EXPECT_LE(r.after.max_mm, r.before.max_mm);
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
