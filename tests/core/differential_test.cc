#include "d2delta/core/differential.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::PaperGeometry;
using testing::SeededRandom;

ToolPoint Fk(const RobotGeometry& g, JointAngles q) {
  return ForwardKinematics(g, q).value().tool;
}

TEST(ToolJacobianTest, MatchesCentralFiniteDifferences) {
  const RobotGeometry g = PaperGeometry();
  const JointLimits& l = g.limits();
  SeededRandom rng(11);
  D2_TRACE_SEED(rng);
  constexpr double h = 1e-6;
  for (int i = 0; i < 2000; ++i) {
    const JointAngles q = {rng.Uniform(l.theta1_min_rad, l.theta1_max_rad),
                           rng.Uniform(l.theta4_min_rad, l.theta4_max_rad)};
    const Matrix2 j = ToolJacobian(g, q).value();
    const ToolPoint d1 =
        (1.0 / (2 * h)) * (Fk(g, {q.theta1_rad + h, q.theta4_rad}) -
                           Fk(g, {q.theta1_rad - h, q.theta4_rad}));
    const ToolPoint d4 =
        (1.0 / (2 * h)) * (Fk(g, {q.theta1_rad, q.theta4_rad + h}) -
                           Fk(g, {q.theta1_rad, q.theta4_rad - h}));
    const double scale = std::fmax(1.0, std::fabs(j.m00) + std::fabs(j.m11));
    ASSERT_NEAR(j.m00, d1.x_mm, 1e-6 * scale);
    ASSERT_NEAR(j.m10, d1.y_mm, 1e-6 * scale);
    ASSERT_NEAR(j.m01, d4.x_mm, 1e-6 * scale);
    ASSERT_NEAR(j.m11, d4.y_mm, 1e-6 * scale);
  }
}

TEST(ToolJacobianTest, OffsetsShiftTheJacobianLikeTheAngles) {
  GeometrySpec spec;
  spec.theta1_offset_rad = 0.05;
  spec.theta4_offset_rad = -0.03;
  const RobotGeometry shifted = RobotGeometry::Create(spec).value();
  const RobotGeometry plain = PaperGeometry();
  const Matrix2 a = ToolJacobian(shifted, JointAngles{0.1, 0.2}).value();
  const Matrix2 b = ToolJacobian(plain, JointAngles{0.15, 0.17}).value();
  EXPECT_NEAR(a.m00, b.m00, 1e-12);
  EXPECT_NEAR(a.m01, b.m01, 1e-12);
  EXPECT_NEAR(a.m10, b.m10, 1e-12);
  EXPECT_NEAR(a.m11, b.m11, 1e-12);
}

// Joint motion q(t) = q0 + w t + a t^2 / 2: compare the analytic tool
// velocity and acceleration with central differences of FK in time.
TEST(ForwardMotionTest, MatchesFiniteDifferencesInTime) {
  const RobotGeometry g = PaperGeometry();
  SeededRandom rng(12);
  D2_TRACE_SEED(rng);
  constexpr double dt = 1e-4;
  for (int i = 0; i < 500; ++i) {
    const JointMotion m = {{rng.Uniform(-1.2, 0.5), rng.Uniform(-0.5, 1.2)},
                           {rng.Uniform(-3, 3), rng.Uniform(-3, 3)},
                           {rng.Uniform(-20, 20), rng.Uniform(-20, 20)}};
    auto at = [&](double t) {
      return Fk(g, {m.position.theta1_rad + m.velocity.theta1_rad_per_s * t +
                        0.5 * m.acceleration.theta1_rad_per_s2 * t * t,
                    m.position.theta4_rad + m.velocity.theta4_rad_per_s * t +
                        0.5 * m.acceleration.theta4_rad_per_s2 * t * t});
    };
    const ToolMotion tm = ForwardMotion(g, m).value();
    const ToolPoint p0 = at(0), pp = at(dt), pm = at(-dt);
    const ToolPoint v = (1.0 / (2 * dt)) * (pp - pm);
    const ToolPoint a = (1.0 / (dt * dt)) * (pp - 2.0 * p0 + pm);
    ASSERT_NEAR(tm.velocity.vx_mm_per_s, v.x_mm, 1e-4);
    ASSERT_NEAR(tm.velocity.vy_mm_per_s, v.y_mm, 1e-4);
    ASSERT_NEAR(tm.acceleration.ax_mm_per_s2, a.x_mm, 2e-2);
    ASSERT_NEAR(tm.acceleration.ay_mm_per_s2, a.y_mm, 2e-2);
  }
}

TEST(InverseMotionTest, InvertsForwardMotion) {
  const RobotGeometry g = PaperGeometry();
  SeededRandom rng(13);
  D2_TRACE_SEED(rng);
  const JointLimits& l = g.limits();
  for (int i = 0; i < 5000; ++i) {
    const JointMotion m = {{rng.Uniform(l.theta1_min_rad, l.theta1_max_rad),
                            rng.Uniform(l.theta4_min_rad, l.theta4_max_rad)},
                           {rng.Uniform(-5, 5), rng.Uniform(-5, 5)},
                           {rng.Uniform(-50, 50), rng.Uniform(-50, 50)}};
    const ToolMotion tm = ForwardMotion(g, m).value();
    const JointMotion back = InverseMotion(g, tm).value();
    ASSERT_NEAR(back.position.theta1_rad, m.position.theta1_rad, 1e-10);
    ASSERT_NEAR(back.position.theta4_rad, m.position.theta4_rad, 1e-10);
    ASSERT_NEAR(back.velocity.theta1_rad_per_s, m.velocity.theta1_rad_per_s,
                1e-9);
    ASSERT_NEAR(back.velocity.theta4_rad_per_s, m.velocity.theta4_rad_per_s,
                1e-9);
    ASSERT_NEAR(back.acceleration.theta1_rad_per_s2,
                m.acceleration.theta1_rad_per_s2, 1e-7);
    ASSERT_NEAR(back.acceleration.theta4_rad_per_s2,
                m.acceleration.theta4_rad_per_s2, 1e-7);
  }
}

TEST(InverseMotionTest, PureTranslationOfACircleHasCentripetalAcceleration) {
  // Tool on the paper's circle (r = 20 mm about (0, -155)) at 100 mm/s:
  // the joint motion found by InverseMotion, pushed through ForwardMotion,
  // must give back a = v^2 / r towards the centre.
  const RobotGeometry g = PaperGeometry();
  const double r = 20.0, v = 100.0;
  for (double phi = 0.0; phi < 2 * M_PI; phi += 0.3) {
    const ToolMotion tm = {
        {r * std::cos(phi), -155.0 + r * std::sin(phi)},
        {-v * std::sin(phi), v * std::cos(phi)},
        {-(v * v / r) * std::cos(phi), -(v * v / r) * std::sin(phi)}};
    const JointMotion jm = InverseMotion(g, tm).value();
    const ToolMotion again = ForwardMotion(g, jm).value();
    EXPECT_NEAR(again.acceleration.ax_mm_per_s2, tm.acceleration.ax_mm_per_s2,
                1e-7);
    EXPECT_NEAR(again.acceleration.ay_mm_per_s2, tm.acceleration.ay_mm_per_s2,
                1e-7);
  }
}

TEST(ConditionNumberTest, KnownMatrices) {
  EXPECT_DOUBLE_EQ(ConditionNumber({1, 0, 0, 1}), 1.0);
  EXPECT_DOUBLE_EQ(ConditionNumber({3, 0, 0, -0.5}), 6.0);
  // Rotation times diag(2, 1): singular values 2 and 1.
  const double c = std::cos(0.3), s = std::sin(0.3);
  EXPECT_NEAR(ConditionNumber({2 * c, -s, 2 * s, c}), 2.0, 1e-12);
  EXPECT_TRUE(std::isinf(ConditionNumber({1, 2, 2, 4})));
}

TEST(DifferentialTest, NonFiniteRatesAreInvalidArgument) {
  const RobotGeometry g = PaperGeometry();
  JointMotion m;
  m.velocity.theta4_rad_per_s = std::nan("");
  absl::StatusOr<ToolMotion> t = ForwardMotion(g, m);
  EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(t.status().message()), HasSubstr("theta4_rad_per_s"));
  ToolMotion tm;
  tm.position = {0, -150};
  tm.acceleration.ay_mm_per_s2 = INFINITY;
  absl::StatusOr<JointMotion> j = InverseMotion(g, tm);
  EXPECT_EQ(j.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(j.status().message()), HasSubstr("ay_mm_per_s2"));
}

}  // namespace
}  // namespace d2delta::core
