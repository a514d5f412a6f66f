// Robust loss: 10% gross outliers. With a Cauchy or Huber loss the fit stays
// within a few standard deviations of the truth and every gross outlier is
// reported; plain least squares is pulled far off (the control).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/calibrate.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

constexpr int kPoses = 60;
constexpr int kOutliers = 6;  // 10%
constexpr double kSigmaMm = 0.05;

struct Case {
  core::GeometrySpec truth;
  std::vector<Sample> samples;
  std::vector<int> outliers;
};

Case MakeCase(uint64_t seed) {
  Random rng(seed);
  Case c;
  c.truth = testing::PerturbedRobot(&rng);
  c.samples = testing::SyntheticSamples(c.truth, {}, kPoses, kSigmaMm, &rng);
  // Gross errors of 1 to 5 mm (20 to 100 sigma) in random directions.
  for (int i = 0; i < kOutliers; ++i) {
    const int index = i * (kPoses / kOutliers) + 3;
    const double size = rng.Uniform(1.0, 5.0);
    const double angle = rng.Uniform(-M_PI, M_PI);
    c.samples[static_cast<size_t>(index)].measured.x_mm +=
        size * std::cos(angle);
    c.samples[static_cast<size_t>(index)].measured.y_mm +=
        size * std::sin(angle);
    c.outliers.push_back(index);
  }
  return c;
}

// The largest |fitted - true| / std dev over the free parameters.
double WorstZ(const CalibrationReport& r, const core::GeometrySpec& truth) {
  const ParameterVector t = ToVector(truth, {});
  double worst = 0.0;
  for (const Parameter p : r.free_parameters) {
    const ParameterEstimate& e = r.estimate(p);
    worst = std::max(worst, std::fabs(e.value - t[Index(p)]) / e.std_dev);
  }
  return worst;
}

class RobustTest : public ::testing::TestWithParam<LossKind> {};

TEST_P(RobustTest, FitHoldsAndOutliersAreReported) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    const Case c = MakeCase(seed);
    CalibrationOptions o;
    o.loss = GetParam();
    o.loss_scale = 1.0;
    o.holdout_folds = 0;
    const CalibrationReport r = Calibrate(c.samples, o).value();
    ASSERT_EQ(r.verdict, Verdict::kOk) << ReportToText(r);
    // Every gross outlier is reported, and at most two good samples.
    for (const int i : c.outliers) {
      EXPECT_NE(std::find(r.outliers.begin(), r.outliers.end(), i),
                r.outliers.end())
          << "outlier " << i << " not reported";
    }
    EXPECT_LE(r.outliers.size(), c.outliers.size() + 2);
    // Cauchy gives gross outliers no influence; Huber bounds it (each pulls
    // like a residual of one loss scale).
    const double bound = GetParam() == LossKind::kCauchy ? 4.0 : 8.0;
    const double z = WorstZ(r, c.truth);
    EXPECT_LT(z, bound) << ReportToText(r);
    // The inliers fit like clean data.
    EXPECT_LT(r.after_inliers.normalised_rms, 1.3);
    EXPECT_EQ(r.degrees_of_freedom,
              2 * (kPoses - static_cast<int>(r.outliers.size())) - 7);
    std::printf(
        "%s seed %d: worst |error| / std dev %.2f, %zu outliers "
        "reported, %d stages\n",
        ToString(GetParam()), static_cast<int>(seed), z, r.outliers.size(),
        r.solver.stages);
  }
}

INSTANTIATE_TEST_SUITE_P(Losses, RobustTest,
                         ::testing::Values(LossKind::kCauchy, LossKind::kHuber),
                         [](const auto& param_info) {
                           return std::string(ToString(param_info.param));
                         });

// The control: plain least squares is dragged many standard deviations off,
// reports the outliers it can see and recommends a robust loss.
TEST(RobustControlTest, PlainLeastSquaresIsPulledOff) {
  const Case c = MakeCase(1);
  CalibrationOptions o;
  o.holdout_folds = 0;
  const CalibrationReport r = Calibrate(c.samples, o).value();
  EXPECT_GT(WorstZ(r, c.truth), 10.0);
  EXPECT_FALSE(r.outliers.empty());
  EXPECT_NE(ReportToText(r).find("use loss huber or cauchy"),
            std::string::npos);
}

}  // namespace
}  // namespace d2delta::calibration
