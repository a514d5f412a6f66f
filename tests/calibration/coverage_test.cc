// Statistical validation of the reported standard deviations: a "true"
// robot off nominal by a few mm and a few milliradians, 30 noisy poses
// (sigma 0.05 mm) per seed, 200 seeds. For each free parameter the fraction
// of seeds whose error lies within 2 and 3 reported standard deviations must
// lie in the binomial 99.9% interval around the Gaussian 95.45% and 99.73%.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/calibrate.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

// The central interval [lo, hi] of Binomial(n, p) holding at least
// `confidence`: P(X < lo) <= (1 - confidence) / 2 and P(X > hi) likewise.
std::pair<int, int> BinomialInterval(int n, double p, double confidence) {
  std::vector<double> pmf(static_cast<size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) {
    pmf[static_cast<size_t>(k)] = std::exp(
        std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) +
        k * std::log(p) + (n - k) * std::log1p(-p));
  }
  const double tail = (1.0 - confidence) / 2.0;
  int lo = 0;
  double below = 0.0;
  while (lo < n && below + pmf[static_cast<size_t>(lo)] <= tail) {
    below += pmf[static_cast<size_t>(lo)];
    ++lo;
  }
  int hi = n;
  double above = 0.0;
  while (hi > 0 && above + pmf[static_cast<size_t>(hi)] <= tail) {
    above += pmf[static_cast<size_t>(hi)];
    --hi;
  }
  return {lo, hi};
}

TEST(CoverageTest, BinomialIntervalIsSane) {
  const auto [lo, hi] = BinomialInterval(200, 0.5, 0.999);
  EXPECT_EQ(lo, 200 - hi);
  EXPECT_GT(lo, 70);
  EXPECT_LT(lo, 100);
}

TEST(CoverageTest, StandardDeviationsCoverTheTrueErrors) {
  constexpr int kSeeds = 200;
  constexpr int kPoses = 30;
  constexpr double kSigmaMm = 0.05;
  // Gaussian probabilities of |z| <= 2 and |z| <= 3.
  const double p2 = std::erf(2.0 / std::sqrt(2.0));
  const double p3 = std::erf(3.0 / std::sqrt(2.0));
  const auto [lo2, hi2] = BinomialInterval(kSeeds, p2, 0.999);
  const auto [lo3, hi3] = BinomialInterval(kSeeds, p3, 0.999);

  CalibrationOptions options;
  options.default_sigma_mm = kSigmaMm;
  options.holdout_folds = 0;  // validated in calibrate_test
  std::vector<Parameter> free;
  for (const Parameter p : kAllParameters) {
    if (options.parameters[p].free) free.push_back(p);
  }
  ASSERT_EQ(free.size(), 7u);
  std::vector<int> within2(free.size(), 0), within3(free.size(), 0);
  double solve_s = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (int seed = 1; seed <= kSeeds; ++seed) {
    Random rng(static_cast<uint64_t>(seed));
    D2_CALIB_TRACE_SEED(rng);
    const core::GeometrySpec truth = testing::PerturbedRobot(&rng, 3.0, 0.005);
    const std::vector<Sample> samples =
        testing::SyntheticSamples(truth, {}, kPoses, kSigmaMm, &rng);
    const CalibrationReport r = Calibrate(samples, options).value();
    ASSERT_EQ(r.verdict, Verdict::kOk) << ReportToText(r);
    ASSERT_TRUE(r.covariance_available);
    solve_s += r.solver.time_s;
    const ParameterVector t = ToVector(truth, {});
    for (size_t k = 0; k < free.size(); ++k) {
      const ParameterEstimate& e = r.estimate(free[k]);
      const double z = std::fabs(e.value - t[Index(free[k])]) / e.std_dev;
      within2[k] += z <= 2.0 ? 1 : 0;
      within3[k] += z <= 3.0 ? 1 : 0;
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  for (size_t k = 0; k < free.size(); ++k) {
    SCOPED_TRACE(ParameterName(free[k]));
    EXPECT_GE(within2[k], lo2);
    EXPECT_LE(within2[k], hi2);
    EXPECT_GE(within3[k], lo3);
    EXPECT_LE(within3[k], hi3);
    std::printf(
        "%-18s within 2 sd: %3d/%d (%.1f%%, interval [%d, %d]), "
        "within 3 sd: %3d/%d (%.1f%%, interval [%d, %d])\n",
        ParameterName(free[k]), within2[k], kSeeds, 100.0 * within2[k] / kSeeds,
        lo2, hi2, within3[k], kSeeds, 100.0 * within3[k] / kSeeds, lo3, hi3);
  }
  std::printf("%d fits: %.3f s wall (Ceres solve %.3f s)\n", kSeeds, wall_s,
              solve_s);
}

}  // namespace
}  // namespace d2delta::calibration
