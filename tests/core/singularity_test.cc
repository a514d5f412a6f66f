#include "d2delta/core/singularity.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "d2delta/core/differential.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::PaperGeometry;

constexpr double kDeg = M_PI / 180.0;

// paper-notes, "Singularities": figures with the default geometry.
TEST(SingularityTest, MatchesPaperNotesFigures) {
  const RobotGeometry g = PaperGeometry();
  const SingularityMeasures d =
      MeasureSingularity(g, JointAngles{-M_PI / 2, M_PI / 2}, {}).value();
  EXPECT_NEAR(d.type1_left_rad / kDeg, 5.88, 0.005);
  EXPECT_NEAR(d.type1_right_rad / kDeg, 5.88, 0.005);
  EXPECT_NEAR(d.type2_rad / kDeg, 11.77, 0.005);
  EXPECT_NEAR(d.condition_number, 9.70, 0.005);
  const SingularityMeasures zero =
      MeasureSingularity(g, JointAngles{0.0, 0.0}, {}).value();
  EXPECT_NEAR(zero.condition_number, 1.81, 0.005);
  const JointAngles q155 = InverseKinematics(g, {0.0, -155.0}).value();
  EXPECT_NEAR(MeasureSingularity(g, q155, {}).value().condition_number, 1.93,
              0.005);
}

TEST(SingularityTest, DefaultMarginsKeepTheWholePaperWorkspaceUsable) {
  const RobotGeometry g = PaperGeometry();
  const JointLimits& l = g.limits();
  constexpr int kSteps = 200;
  for (int i = 0; i <= kSteps; ++i) {
    for (int j = 0; j <= kSteps; ++j) {
      const JointAngles q = {
          l.theta1_min_rad + (l.theta1_max_rad - l.theta1_min_rad) * i / kSteps,
          l.theta4_min_rad +
              (l.theta4_max_rad - l.theta4_min_rad) * j / kSteps};
      const SingularityMeasures m =
          MeasureSingularity(g, q, SingularityMargins{}).value();
      ASSERT_EQ(m.classification, SingularityClass::kRegular)
          << "q = (" << q.theta1_rad << ", " << q.theta4_rad << ")";
    }
  }
}

// Type 1 built by hand: the left arm and its distal link stretched in one
// line, 10 deg right of straight down, so E = A + (L1 + L2) u. The right arm
// solves its own IK.
TEST(SingularityTest, ConstructedType1IsClassifiedAndBlocksInverseRates) {
  const RobotGeometry g = PaperGeometry();
  const double alpha = 10.0 * kDeg;
  const Point2Mm u = {std::sin(alpha), -std::cos(alpha)};
  const Point2Mm e = g.a() + (g.l1_mm() + g.l2_mm()) * u;
  const ToolPoint o = {e.x_mm + 0.5 * g.l6_mm(), e.y_mm};
  absl::StatusOr<AllIkSolutions> all = InverseKinematicsAll(g, o);
  ASSERT_TRUE(all.ok()) << all.status();  // tangency counts as reachable
  const double theta1 = std::atan2(u.y_mm, -u.x_mm);  // F - A = L1 u
  EXPECT_NEAR(all->solutions[0].joints.theta1_rad, theta1, 1e-6);
  const JointAngles q = {theta1, all->solutions[0].joints.theta4_rad};
  const Configuration pose = ConfigurationOf(g, q, o);
  const SingularityMeasures m = MeasureSingularity(g, pose, {});
  EXPECT_NEAR(m.type1_left_rad, 0.0, 1e-9);
  EXPECT_EQ(m.classification, SingularityClass::kNearType1);
  EXPECT_GT(m.condition_number, 1e6);
  ToolMotion tm;
  tm.position = o;
  tm.velocity = {1.0, 0.0};
  absl::StatusOr<JointMotion> jm = InverseMotion(g, tm);
  ASSERT_FALSE(jm.ok());
  EXPECT_EQ(jm.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(jm.status().message()), HasSubstr("Type-1"));
}

// Type 2 built by hand: both distal links horizontal and collinear through
// o = (0, -100); the arm lengths are chosen so the elbows close the loop.
TEST(SingularityTest, ConstructedType2IsClassifiedAndHasNoToolJacobian) {
  GeometrySpec spec;
  spec.l2_mm = spec.l3_mm = 100.0;
  const ToolPoint o = {0.0, -100.0};
  const Point2Mm f = {o.x_mm - 0.5 * spec.l6_mm - spec.l2_mm, o.y_mm};
  const Point2Mm a = {-0.5 * spec.l5_mm, 0.0};
  spec.l1_mm = spec.l4_mm = Norm(f - a);
  spec.limits = {-3.0, 3.0, -3.0, 3.0};
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  const double theta1 = std::atan2(f.y_mm - a.y_mm, -(f.x_mm - a.x_mm));
  const JointAngles q = {theta1, -theta1};  // mirror image
  const Configuration pose = ConfigurationOf(g, q, o);
  EXPECT_NEAR(Norm(pose.end_right - pose.elbow_right), g.l3_mm(), 1e-9);
  const SingularityMeasures m = MeasureSingularity(g, pose, {});
  EXPECT_NEAR(m.type2_rad, 0.0, 1e-12);
  EXPECT_EQ(m.classification, SingularityClass::kNearType2);
  EXPECT_TRUE(std::isinf(m.condition_number) || m.condition_number > 1e12);
  absl::StatusOr<Matrix2> j = ToolJacobian(g, pose);
  ASSERT_FALSE(j.ok());
  EXPECT_EQ(j.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(j.status().message()), HasSubstr("Type-2"));
}

TEST(SingularityTest, AngleFromCollinearIsSymmetricAndBounded) {
  EXPECT_DOUBLE_EQ(AngleFromCollinear({1, 0}, {1, 0}), 0.0);
  EXPECT_DOUBLE_EQ(AngleFromCollinear({1, 0}, {-1, 0}), 0.0);
  EXPECT_NEAR(AngleFromCollinear({1, 0}, {0, 2}), M_PI / 2, 1e-15);
  EXPECT_NEAR(AngleFromCollinear({1, 0}, {-1, 1}), M_PI / 4, 1e-15);
  EXPECT_NEAR(AngleFromCollinear({1, 1e-9}, {1, 0}), 1e-9, 1e-20);
}

TEST(SingularityTest, MarginsAreValidated) {
  EXPECT_TRUE(SingularityMargins{}.Validate().ok());
  SingularityMargins m;
  m.type1_rad = -0.1;
  EXPECT_THAT(std::string(m.Validate().message()),
              HasSubstr("type1_rad = -0.1"));
  m = SingularityMargins{};
  m.type2_rad = 2.0;
  EXPECT_EQ(m.Validate().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(
      MeasureSingularity(PaperGeometry(), JointAngles{0, 0}, m).status().code(),
      absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace d2delta::core
