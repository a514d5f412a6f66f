// Pose suggestion: the greedy D-optimal pick against random picks of the
// same size, with the information matrix computed independently here (from
// central differences of core's ForwardKinematics).

#include "d2delta/calibration/suggest.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <vector>

#include "calib_test_util.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"

namespace d2delta::calibration {
namespace {

using testing::Random;

// The default free parameters, as GeometrySpec fields.
double* Field(core::GeometrySpec* g, int k) {
  double* fields[] = {&g->l1_mm,
                      &g->l2_mm,
                      &g->l3_mm,
                      &g->l4_mm,
                      &g->l5_mm,
                      &g->theta1_offset_rad,
                      &g->theta4_offset_rad};
  return fields[k];
}
constexpr int kFree = 7;

// log det of sum_i J_i^T J_i / sigma^2, J_i by central differences of core
// FK; Cholesky written out here.
double IndependentLogDet(const core::GeometrySpec& spec,
                         const std::vector<core::JointAngles>& poses,
                         double sigma_mm) {
  double m[kFree][kFree] = {};
  for (const core::JointAngles& q : poses) {
    double j[2][kFree];
    for (int k = 0; k < kFree; ++k) {
      const double h = 1e-6;
      core::GeometrySpec plus = spec, minus = spec;
      *Field(&plus, k) += h;
      *Field(&minus, k) -= h;
      const core::ToolPoint op =
          core::ForwardKinematics(core::RobotGeometry::Create(plus).value(), q)
              .value()
              .tool;
      const core::ToolPoint om =
          core::ForwardKinematics(core::RobotGeometry::Create(minus).value(), q)
              .value()
              .tool;
      j[0][k] = (op.x_mm - om.x_mm) / (2 * h) / sigma_mm;
      j[1][k] = (op.y_mm - om.y_mm) / (2 * h) / sigma_mm;
    }
    for (int a = 0; a < kFree; ++a) {
      for (int b = 0; b < kFree; ++b) {
        m[a][b] += j[0][a] * j[0][b] + j[1][a] * j[1][b];
      }
    }
  }
  double l[kFree][kFree] = {};
  double log_det = 0.0;
  for (int a = 0; a < kFree; ++a) {
    for (int b = 0; b <= a; ++b) {
      double s = m[a][b];
      for (int k = 0; k < b; ++k) s -= l[a][k] * l[b][k];
      if (a == b) {
        if (s <= 0.0) return -std::numeric_limits<double>::infinity();
        l[a][a] = std::sqrt(s);
        log_det += 2.0 * std::log(l[a][a]);
      } else {
        l[a][b] = s / l[b][b];
      }
    }
  }
  return log_det;
}

std::vector<core::JointAngles> Joints(const PoseSuggestion& s) {
  std::vector<core::JointAngles> out;
  for (const SuggestedPose& p : s.poses) out.push_back(p.joints);
  return out;
}

// Both with the default spacing between poses and without it (pure
// greedy D-optimal).
class SuggestDOptimalTest : public ::testing::TestWithParam<double> {};

TEST_P(SuggestDOptimalTest, BeatsRandomPicksOfTheSameSize) {
  const core::GeometrySpec spec;
  SuggestOptions options;
  options.min_spacing_rad = GetParam();
  constexpr int kCount = 12;
  const PoseSuggestion s =
      SuggestPoses(spec, {}, ParameterSettings{}, kCount, options).value();
  ASSERT_EQ(s.poses.size(), static_cast<size_t>(kCount));
  ASSERT_EQ(s.parameters.size(), static_cast<size_t>(kFree));
  const double chosen = IndependentLogDet(spec, Joints(s), options.sigma_mm);
  // The library's own value agrees with the independent one.
  EXPECT_NEAR(s.log_det, chosen, 1e-4 * std::fabs(chosen));

  const std::vector<core::JointAngles> candidates =
      CandidatePoses(spec, options).value();
  EXPECT_EQ(s.candidates, static_cast<int>(candidates.size()));
  Random rng(5);
  D2_CALIB_TRACE_SEED(rng);
  double best_random = -std::numeric_limits<double>::infinity();
  double sum_random = 0.0;
  constexpr int kPicks = 100;
  for (int trial = 0; trial < kPicks; ++trial) {
    // Half the picks from the same candidates, half uniform in joint space.
    std::vector<core::JointAngles> pick;
    if (trial % 2 == 0) {
      std::vector<int> index(candidates.size());
      std::iota(index.begin(), index.end(), 0);
      std::shuffle(index.begin(), index.end(), rng.engine());
      for (int i = 0; i < kCount; ++i) {
        pick.push_back(
            candidates[static_cast<size_t>(index[static_cast<size_t>(i)])]);
      }
    } else {
      pick = testing::RandomPoses(spec, kCount, &rng);
    }
    const double v = IndependentLogDet(spec, pick, options.sigma_mm);
    best_random = std::max(best_random, v);
    sum_random += v;
  }
  EXPECT_GT(chosen, best_random);
  EXPECT_EQ(s.unspaced_picks, 0);
  std::printf(
      "min_spacing_rad %.2f: log det D-optimal %.3f, best of %d "
      "random picks %.3f, mean %.3f\n",
      GetParam(), chosen, kPicks, best_random, sum_random / kPicks);
}

INSTANTIATE_TEST_SUITE_P(Spacing, SuggestDOptimalTest,
                         ::testing::Values(SuggestOptions{}.min_spacing_rad,
                                           0.0));

TEST(SuggestTest, SpacingIsKeptWhilePossible) {
  SuggestOptions options;
  options.grid_steps = 11;
  options.min_spacing_rad = 0.5;
  const PoseSuggestion s =
      SuggestPoses({}, {}, ParameterSettings{}, 30, options).value();
  EXPECT_GT(s.unspaced_picks, 0);
  const int spaced = 30 - s.unspaced_picks;
  EXPECT_GE(spaced, 7);
  for (int i = 0; i < spaced; ++i) {
    for (int k = 0; k < i; ++k) {
      const core::JointAngles a = s.poses[static_cast<size_t>(i)].joints;
      const core::JointAngles b = s.poses[static_cast<size_t>(k)].joints;
      EXPECT_GE(std::max(std::fabs(a.theta1_rad - b.theta1_rad),
                         std::fabs(a.theta4_rad - b.theta4_rad)),
                0.5 - 1e-12);
    }
  }
}

TEST(SuggestTest, PosesAreValidAndDistinct) {
  core::GeometrySpec spec;
  spec.theta1_offset_rad = 0.01;  // limits stay in joint coordinates
  SuggestOptions options;
  ParameterSettings settings;
  settings.SetFrameFree(true);
  const PoseSuggestion s =
      SuggestPoses(spec, {1.0, -2.0, 0.01}, settings, 20, options).value();
  EXPECT_TRUE(std::isfinite(s.log_det));
  EXPECT_TRUE(std::isfinite(s.condition_number));
  const core::RobotGeometry g = core::RobotGeometry::Create(spec).value();
  for (size_t i = 0; i < s.poses.size(); ++i) {
    const core::JointAngles q = s.poses[i].joints;
    EXPECT_GE(q.theta1_rad,
              spec.limits.theta1_min_rad + options.limit_margin_rad - 1e-12);
    EXPECT_LE(q.theta1_rad,
              spec.limits.theta1_max_rad - options.limit_margin_rad + 1e-12);
    EXPECT_GE(q.theta4_rad,
              spec.limits.theta4_min_rad + options.limit_margin_rad - 1e-12);
    EXPECT_LE(q.theta4_rad,
              spec.limits.theta4_max_rad - options.limit_margin_rad + 1e-12);
    const core::Configuration pose = core::ForwardKinematics(g, q).value();
    EXPECT_EQ(pose.working_mode, g.working_mode());
    EXPECT_EQ(core::MeasureSingularity(g, pose, options.margins).classification,
              core::SingularityClass::kRegular);
    EXPECT_NEAR(core::Norm(pose.tool - s.poses[i].predicted), 0.0, 1e-9);
    EXPECT_GT(s.poses[i].log_det_gain, 0.0);
    for (size_t k = 0; k < i; ++k) {
      const core::JointAngles o = s.poses[k].joints;
      EXPECT_GE(std::max(std::fabs(o.theta1_rad - q.theta1_rad),
                         std::fabs(o.theta4_rad - q.theta4_rad)),
                options.min_spacing_rad - 1e-12);
    }
  }
}

TEST(SuggestTest, CsvHasEmptyPositionsAndReadsBack) {
  const PoseSuggestion s =
      SuggestPoses({}, {}, ParameterSettings{}, 5, SuggestOptions{}).value();
  const std::string csv = SuggestionToCsv(s);
  EXPECT_EQ(csv.rfind("theta1_rad,theta4_rad,x_mm,y_mm\n", 0), 0u) << csv;
  EXPECT_NE(csv.find(",,\n"), std::string::npos);
  EXPECT_FALSE(ParseSamplesCsv(csv, "poses.csv").ok());  // not measured
  SampleReadOptions o;
  o.allow_unmeasured = true;
  const std::vector<Sample> poses =
      ParseSamplesCsv(csv, "poses.csv", o).value();
  ASSERT_EQ(poses.size(), 5u);
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_FALSE(poses[i].measured_valid);
    EXPECT_NEAR(poses[i].joints.theta1_rad, s.poses[i].joints.theta1_rad, 1e-9);
    EXPECT_NEAR(poses[i].joints.theta4_rad, s.poses[i].joints.theta4_rad, 1e-9);
  }
}

TEST(SuggestTest, Errors) {
  const core::GeometrySpec spec;
  EXPECT_EQ(SuggestPoses(spec, {}, {}, 0, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  SuggestOptions coarse;
  coarse.grid_steps = 3;
  const auto too_many = SuggestPoses(spec, {}, {}, 50, coarse);
  EXPECT_EQ(too_many.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(std::string(too_many.status().message()).find("valid candidate"),
            std::string::npos);
  SuggestOptions bad;
  bad.grid_steps = 1;
  EXPECT_EQ(SuggestPoses(spec, {}, {}, 5, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  bad = {};
  bad.min_spacing_rad = -1.0;
  EXPECT_EQ(SuggestPoses(spec, {}, {}, 5, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  bad = {};
  bad.limit_margin_rad = 2.0;
  EXPECT_EQ(SuggestPoses(spec, {}, {}, 5, bad).status().code(),
            absl::StatusCode::kInvalidArgument);
  ParameterSettings none;
  for (ParameterSetting& p : none.settings) p.free = false;
  EXPECT_EQ(SuggestPoses(spec, {}, none, 5, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace d2delta::calibration
