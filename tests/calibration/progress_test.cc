// Progress reports and cancellation of Calibrate: the stages come in order,
// the main solve's cost never rises (Levenberg-Marquardt accepts only
// improving steps), the fraction done only grows and ends at 1, and a
// callback returning false ends the fit with CANCELLED saying where.

#include <gtest/gtest.h>

#include <vector>

#include "d2delta/calibration/calibrate.h"
#include "tests/calibration/calib_test_util.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

std::vector<Sample> Samples() {
  Random rng(7);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  return testing::SyntheticSamples(truth, DeviceFrame(), 30, 0.05, &rng);
}

TEST(CalibrationProgressTest, StagesComeInOrderAndTheFractionGrowsToOne) {
  CalibrationOptions options;
  options.holdout_folds = 5;
  std::vector<CalibrationProgress> seen;
  absl::StatusOr<CalibrationReport> r =
      Calibrate(Samples(), options, [&](const CalibrationProgress& p) {
        seen.push_back(p);
        return true;
      });
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->holdout.performed);
  ASSERT_GT(seen.size(), 8u);
  EXPECT_EQ(seen.front().stage, CalibrationStage::kFit);
  EXPECT_EQ(seen.front().fraction_done, 0.0);
  EXPECT_EQ(seen.back().fraction_done, 1.0);
  int fit_iterations = 0, last_fold = 0;
  bool uncertainty = false;
  double last_cost = 0.0;
  for (size_t i = 0; i < seen.size(); ++i) {
    const CalibrationProgress& p = seen[i];
    EXPECT_EQ(p.folds, 5);
    if (i > 0) {
      EXPECT_GE(p.fraction_done, seen[i - 1].fraction_done);
      EXPECT_GE(static_cast<int>(p.stage), static_cast<int>(seen[i - 1].stage));
    }
    EXPECT_LE(p.fraction_done, 1.0);
    switch (p.stage) {
      case CalibrationStage::kFit:
        if (p.iteration > 0) {
          if (fit_iterations > 0) {
            EXPECT_LE(p.cost, last_cost);
          }
          last_cost = p.cost;
          ++fit_iterations;
        }
        break;
      case CalibrationStage::kUncertainty:
        uncertainty = true;
        break;
      case CalibrationStage::kHoldout:
        EXPECT_GE(p.fold, last_fold);
        EXPECT_LE(p.fold, 5);
        last_fold = p.fold;
        break;
    }
  }
  EXPECT_GT(fit_iterations, 0);
  EXPECT_TRUE(uncertainty);
  EXPECT_EQ(last_fold, 5);
  // The last iteration's cost is the solution's.
  EXPECT_NEAR(last_cost, r->solver.final_cost,
              1e-9 * (1.0 + r->solver.final_cost));
}

TEST(CalibrationProgressTest, ReturningFalseCancelsAndSaysWhere) {
  CalibrationOptions options;
  options.holdout_folds = 5;
  // During the main solve, after two iterations.
  int calls = 0;
  absl::StatusOr<CalibrationReport> r =
      Calibrate(Samples(), options, [&](const CalibrationProgress& p) {
        ++calls;
        return !(p.stage == CalibrationStage::kFit && p.iteration >= 2);
      });
  ASSERT_EQ(r.status().code(), absl::StatusCode::kCancelled);
  EXPECT_NE(r.status().message().find("during the fit"), std::string::npos)
      << r.status();
  const int calls_at_cancel = calls;
  EXPECT_EQ(calls_at_cancel, 3);  // iterations 0, 1, 2: no report after
  // During the second holdout fold.
  r = Calibrate(Samples(), options, [&](const CalibrationProgress& p) {
    return !(p.stage == CalibrationStage::kHoldout && p.fold == 2);
  });
  ASSERT_EQ(r.status().code(), absl::StatusCode::kCancelled);
  EXPECT_NE(r.status().message().find("holdout fold 2 of 5"), std::string::npos)
      << r.status();
}

TEST(CalibrationProgressTest, WithoutHoldoutThereAreNoFolds) {
  CalibrationOptions options;
  options.holdout_folds = 0;
  bool any_holdout = false;
  double last_fraction = -1.0;
  absl::StatusOr<CalibrationReport> r =
      Calibrate(Samples(), options, [&](const CalibrationProgress& p) {
        any_holdout |= p.stage == CalibrationStage::kHoldout || p.folds != 0;
        last_fraction = p.fraction_done;
        return true;
      });
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(any_holdout);
  EXPECT_EQ(last_fraction, 1.0);
}

}  // namespace
}  // namespace d2delta::calibration
