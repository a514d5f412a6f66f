// The fit's sample cost (calibration/src/residuals.h: SampleCost, an
// analytic Jacobian) against the same residual differentiated automatically
// by Ceres (SampleResidualFunctor), against central differences of itself,
// and the fits the two give.

#include "residuals.h"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/core/geometry.h"

namespace d2delta::calibration {
namespace {

using internal::PreparedSample;
using testing::Random;

using Jacobian = std::array<double, 2 * kParameterCount>;  // row-major

struct Evaluation {
  bool ok = false;
  double r[2] = {0.0, 0.0};
  Jacobian j{};
};

Evaluation Evaluate(const ceres::CostFunction& cost, const ParameterVector& v) {
  Evaluation e;
  const double* params[] = {v.data()};
  double* jacobians[] = {e.j.data()};
  e.ok = cost.Evaluate(params, e.r, jacobians);
  return e;
}

PreparedSample RandomSample(core::JointAngles q, Random* rng) {
  PreparedSample s;
  s.theta1_joint_rad = q.theta1_rad;
  s.theta4_joint_rad = q.theta4_rad;
  s.measured_x_mm = rng->Uniform(-150.0, 150.0);
  s.measured_y_mm = rng->Uniform(-220.0, -80.0);
  s.sigma_mm = rng->Uniform(0.01, 0.5);
  return s;
}

DeviceFrame RandomFrame(Random* rng) {
  return DeviceFrame{rng->Uniform(-5.0, 5.0), rng->Uniform(-5.0, 5.0),
                     rng->Uniform(-0.2, 0.2)};
}

// Largest |a - b| of a Jacobian's entries relative to the largest entry of
// its row (the rows have the scale 1 / sigma of their residual).
double RelativeDifference(const Jacobian& a, const Jacobian& b) {
  double worst = 0.0;
  for (int row = 0; row < 2; ++row) {
    double scale = 0.0;
    for (int c = 0; c < kParameterCount; ++c) {
      scale = std::max(scale, std::abs(b[row * kParameterCount + c]));
    }
    for (int c = 0; c < kParameterCount; ++c) {
      const int k = row * kParameterCount + c;
      worst = std::max(worst, std::abs(a[k] - b[k]) / scale);
    }
  }
  return worst;
}

// Valid poses (joint limits, the robot's modes, away from singularities) of
// random geometries (every length, L6 too, and both offsets perturbed) with
// random device frames, measured points and sigmas: the residuals agree to
// rounding (1e-12 relative), every Jacobian entry to 1e-9 of its row's
// largest.
TEST(SampleCostTest, MatchesAutomaticDifferentiationAtValidPoses) {
  Random rng(20261214);
  D2_CALIB_TRACE_SEED(rng);
  double worst_jacobian = 0.0, worst_residual = 0.0, worst_plain = 0.0;
  int compared = 0;
  for (int trial = 0; trial < 200; ++trial) {
    core::GeometrySpec spec = testing::PerturbedRobot(&rng, 5.0, 0.05);
    spec.l6_mm += rng.Uniform(-5.0, 5.0);
    const ParameterVector v = ToVector(spec, RandomFrame(&rng));
    const int sign = core::Sign(spec.assembly_mode);
    for (const core::JointAngles& q : testing::RandomPoses(spec, 20, &rng)) {
      const PreparedSample s = RandomSample(q, &rng);
      const std::unique_ptr<ceres::CostFunction> analytic(
          internal::NewSampleCost(s, sign));
      const std::unique_ptr<ceres::CostFunction> autodiff(
          internal::NewAutoDiffSampleCost(s, sign));
      ASSERT_EQ(analytic->num_residuals(), 2);
      ASSERT_EQ(analytic->parameter_block_sizes(),
                std::vector<int32_t>{kParameterCount});
      const Evaluation a = Evaluate(*analytic, v);
      const Evaluation b = Evaluate(*autodiff, v);
      ASSERT_TRUE(a.ok);
      ASSERT_TRUE(b.ok);
      // The template in doubles (what calibrate.cc reports residuals with)
      // gives the analytic cost's residual to the last bits; the Jets divide
      // by multiplying with the reciprocal, so theirs differ by rounding.
      double plain[2];
      const internal::SampleResidualFunctor functor{s, sign};
      ASSERT_TRUE(functor(v.data(), plain));
      for (int k = 0; k < 2; ++k) {
        const double scale = std::max(1.0, std::abs(b.r[k]));
        worst_plain =
            std::max(worst_plain, std::abs(a.r[k] - plain[k]) / scale);
        EXPECT_LE(std::abs(a.r[k] - plain[k]), 1e-15 * scale);
        const double d = std::abs(a.r[k] - b.r[k]) / scale;
        worst_residual = std::max(worst_residual, d);
        EXPECT_LE(d, 1e-12) << "residual " << k;
      }
      const double d = RelativeDifference(a.j, b.j);
      worst_jacobian = std::max(worst_jacobian, d);
      EXPECT_LE(d, 1e-9) << "q = (" << q.theta1_rad << ", " << q.theta4_rad
                         << ")";
      ++compared;
    }
  }
  EXPECT_EQ(compared, 4000);
  std::printf(
      "%d poses, worst analytic - autodiff: residual %.3g, Jacobian %.3g "
      "(relative); residual - template in doubles %.3g\n",
      compared, worst_residual, worst_jacobian, worst_plain);
}

// Angles over the whole circle in both assembly modes: both refuse the same
// poses (no assembly), and wherever they assemble the Jacobians agree to
// 1e-9 of the row scale times the conditioning of the intersection,
// L2 / h (h: the chord's half-length; it vanishes at tangency).
TEST(SampleCostTest, MatchesAutomaticDifferentiationEverywhere) {
  Random rng(5);
  D2_CALIB_TRACE_SEED(rng);
  int compared = 0, refused = 0;
  for (int trial = 0; trial < 100; ++trial) {
    core::GeometrySpec spec = testing::PerturbedRobot(&rng, 10.0, 0.2);
    spec.l6_mm += rng.Uniform(-5.0, 5.0);
    const ParameterVector v = ToVector(spec, RandomFrame(&rng));
    for (int k = 0; k < 50; ++k) {
      const core::JointAngles q{rng.Uniform(-M_PI, M_PI),
                                rng.Uniform(-M_PI, M_PI)};
      for (const int sign : {-1, 1}) {
        const PreparedSample s = RandomSample(q, &rng);
        const std::unique_ptr<ceres::CostFunction> analytic(
            internal::NewSampleCost(s, sign));
        const std::unique_ptr<ceres::CostFunction> autodiff(
            internal::NewAutoDiffSampleCost(s, sign));
        const Evaluation a = Evaluate(*analytic, v);
        const Evaluation b = Evaluate(*autodiff, v);
        ASSERT_EQ(a.ok, b.ok);
        if (!a.ok) {
          ++refused;
          continue;
        }
        EXPECT_NEAR(a.r[0], b.r[0], 1e-12 * std::max(1.0, std::abs(b.r[0])));
        EXPECT_NEAR(a.r[1], b.r[1], 1e-12 * std::max(1.0, std::abs(b.r[1])));
        // h from the chord form (model_fk.h).
        const double t1 = q.theta1_rad + spec.theta1_offset_rad;
        const double t4 = q.theta4_rad + spec.theta4_offset_rad;
        const double dx = (spec.l5_mm + spec.l4_mm * std::cos(t4)) +
                          spec.l1_mm * std::cos(t1) - spec.l6_mm;
        const double dy =
            -spec.l4_mm * std::sin(t4) - spec.l1_mm * std::sin(t1);
        const double dist = std::hypot(dx, dy);
        const double along =
            (spec.l2_mm * spec.l2_mm - spec.l3_mm * spec.l3_mm + dist * dist) /
            (2.0 * dist);
        const double h = std::sqrt(
            std::max(spec.l2_mm * spec.l2_mm - along * along, 1e-300));
        if (h < 1e-3) continue;  // within a micrometre of tangency
        EXPECT_LE(RelativeDifference(a.j, b.j), 1e-9 * spec.l2_mm / h)
            << "q = (" << q.theta1_rad << ", " << q.theta4_rad << "), sign "
            << sign << ", h = " << h;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 2000);
  EXPECT_GT(refused, 20);
  std::printf("%d poses compared, %d refused by both\n", compared, refused);
}

// The analytic Jacobian against central differences of the cost's own
// residual, every column (frame included), at valid poses.
TEST(SampleCostTest, JacobianMatchesCentralDifferences) {
  Random rng(11);
  D2_CALIB_TRACE_SEED(rng);
  for (int trial = 0; trial < 100; ++trial) {
    core::GeometrySpec spec = testing::PerturbedRobot(&rng, 5.0, 0.05);
    spec.l6_mm += rng.Uniform(-5.0, 5.0);
    const ParameterVector v = ToVector(spec, RandomFrame(&rng));
    const int sign = core::Sign(spec.assembly_mode);
    for (const core::JointAngles& q : testing::RandomPoses(spec, 5, &rng)) {
      const PreparedSample s = RandomSample(q, &rng);
      const std::unique_ptr<ceres::CostFunction> cost(
          internal::NewSampleCost(s, sign));
      const Evaluation e = Evaluate(*cost, v);
      ASSERT_TRUE(e.ok);
      for (const Parameter param : kAllParameters) {
        const int i = Index(param);
        // A step of 1e-5 mm or rad: the truncation error of the central
        // difference is ~1e-10 relative, rounding ~1e-11 / 1e-5.
        const double step = 1e-5;
        ParameterVector plus = v, minus = v;
        plus[i] += step;
        minus[i] -= step;
        double rp[2], rm[2];
        const double* pp[] = {plus.data()};
        const double* pm[] = {minus.data()};
        ASSERT_TRUE(cost->Evaluate(pp, rp, nullptr));
        ASSERT_TRUE(cost->Evaluate(pm, rm, nullptr));
        for (int row = 0; row < 2; ++row) {
          const double fd = (rp[row] - rm[row]) / (2.0 * step);
          const double an = e.j[static_cast<size_t>(row * kParameterCount + i)];
          EXPECT_NEAR(an, fd, 1e-6 * std::max(1.0, std::abs(fd)) / s.sigma_mm)
              << ParameterName(param) << " row " << row;
        }
      }
    }
  }
}

// Without a Jacobian (or with a null one for the block) the cost gives the
// same residual and writes nothing else.
TEST(SampleCostTest, ResidualWithoutJacobian) {
  const core::GeometrySpec spec;
  const ParameterVector v = ToVector(spec, DeviceFrame{0.5, -0.3, 0.01});
  PreparedSample s;
  s.theta1_joint_rad = 0.2;
  s.theta4_joint_rad = -0.1;
  s.measured_x_mm = -4.0;
  s.measured_y_mm = -125.0;
  s.sigma_mm = 0.05;
  const std::unique_ptr<ceres::CostFunction> cost(
      internal::NewSampleCost(s, -1));
  const Evaluation full = Evaluate(*cost, v);
  ASSERT_TRUE(full.ok);
  const double* params[] = {v.data()};
  double r[2] = {0.0, 0.0};
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_EQ(r[0], full.r[0]);
  EXPECT_EQ(r[1], full.r[1]);
  double* null_block[] = {nullptr};
  ASSERT_TRUE(cost->Evaluate(params, r, null_block));
  EXPECT_EQ(r[0], full.r[0]);
  EXPECT_EQ(r[1], full.r[1]);
  // Distal links too short to reach each other (2 x 40 mm for the 147 mm
  // between F' and C' at zero angles): refused, like the autodiff cost.
  ParameterVector short_links = v;
  short_links[Index(Parameter::kL2)] = 40.0;
  short_links[Index(Parameter::kL3)] = 40.0;
  s.theta1_joint_rad = 0.0;
  s.theta4_joint_rad = 0.0;
  const std::unique_ptr<ceres::CostFunction> apart(
      internal::NewSampleCost(s, -1));
  const std::unique_ptr<ceres::CostFunction> apart_autodiff(
      internal::NewAutoDiffSampleCost(s, -1));
  EXPECT_FALSE(Evaluate(*apart, short_links).ok);
  EXPECT_FALSE(Evaluate(*apart_autodiff, short_links).ok);
}

// The fit with the analytic cost and with the autodiff one (as calibrate.cc
// builds it: one block, the fixed parameters on a SubsetManifold) end at the
// same parameters.
TEST(SampleCostTest, FitsAgreeWithAutomaticDifferentiation) {
  Random rng(3);
  D2_CALIB_TRACE_SEED(rng);
  const core::GeometrySpec truth = testing::PerturbedRobot(&rng);
  const DeviceFrame frame{0.7, -1.2, 0.0025};
  const std::vector<Sample> samples =
      testing::SyntheticSamples(truth, frame, 300, 0.05, &rng);
  const auto fit = [&](bool analytic) {
    ParameterVector x = ToVector(core::GeometrySpec{}, DeviceFrame{});
    ceres::Problem problem;
    for (const Sample& sample : samples) {
      PreparedSample p;
      p.theta1_joint_rad = sample.joints.theta1_rad;
      p.theta4_joint_rad = sample.joints.theta4_rad;
      p.measured_x_mm = sample.measured.x_mm;
      p.measured_y_mm = sample.measured.y_mm;
      p.sigma_mm = 0.05;
      problem.AddResidualBlock(analytic
                                   ? internal::NewSampleCost(p, -1)
                                   : internal::NewAutoDiffSampleCost(p, -1),
                               nullptr, x.data());
    }
    problem.SetManifold(
        x.data(),
        new ceres::SubsetManifold(kParameterCount, {Index(Parameter::kL6)}));
    ceres::Solver::Options so;
    so.function_tolerance = so.gradient_tolerance = so.parameter_tolerance =
        1e-14;
    so.max_num_iterations = 100;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE);
    return x;
  };
  const ParameterVector a = fit(true);
  const ParameterVector b = fit(false);
  for (const Parameter p : kAllParameters) {
    EXPECT_NEAR(a[Index(p)], b[Index(p)], 1e-8) << ParameterName(p);
  }
}

}  // namespace
}  // namespace d2delta::calibration
