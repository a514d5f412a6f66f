#include "d2delta/core/trajectory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::PaperGeometry;
using testing::SeededRandom;

std::shared_ptr<const RobotGeometry> Geometry() {
  return std::make_shared<const RobotGeometry>(PaperGeometry());
}

JointAngles IkOf(ToolPoint p) {
  return InverseKinematics(PaperGeometry(), p).value();
}

double Dist(ToolPoint a, ToolPoint b) {
  return std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm);
}

// The paper's circle (paper-notes): centre (0, -155), radius 20, start at
// (20, -155), two turns at 100 mm/s. With the default limits only the tool
// speed binds, so the duration is L / v plus one ramp; with v < a^2 / j the
// ramp is triangular in acceleration and costs 2 sqrt(v / j) in all.
TEST(TrajectoryTest, PaperCircleHasTheClosedFormDurationAndStaysOnTheCircle) {
  MotionLimits limits;
  limits.tool_speed_mm_per_s = 100.0;
  PlanOptions options;
  PlanReport report;
  const ToolPath circle = ToolPath::Circle({0, -155}, 20.0, 0.0, 2.0).value();
  auto t = Trajectory::PlanToolPath(Geometry(), IkOf({20, -155}), circle,
                                    limits, options, &report)
               .value();
  const double length = 2 * 2 * M_PI * 20.0;
  ASSERT_LT(100.0, limits.tool_acceleration_mm_per_s2 *
                       limits.tool_acceleration_mm_per_s2 /
                       limits.tool_jerk_mm_per_s3);
  EXPECT_NEAR(
      t->duration_s(),
      length / 100.0 + 2.0 * std::sqrt(100.0 / limits.tool_jerk_mm_per_s3),
      1e-9);
  EXPECT_EQ(report.binding_limits.at(0), "tool speed");
  EXPECT_NEAR(report.peak_tool_speed_mm_per_s, 100.0, 1e-6);
  // Centripetal acceleration at cruise: v^2 / r = 500 mm/s^2.
  EXPECT_GE(report.peak_tool_acceleration_mm_per_s2, 500.0 - 1e-6);
  const RobotGeometry g = PaperGeometry();
  for (double ts = 0.0; ts <= t->duration_s(); ts += 0.0137) {
    TrajectorySample s;
    ASSERT_TRUE(t->SampleAt(ts, true, &s));
    // Independent truth: FK of the joints lies on the circle.
    const ToolPoint o = ForwardKinematics(g, s.joints).value().tool;
    ASSERT_NEAR(Dist(o, {0, -155}), 20.0, 1e-9) << "t = " << ts;
    ASSERT_NEAR(Dist(o, s.tool), 0.0, 1e-9);
  }
}

// Joint velocities (feed-forward) agree with finite differences of the
// joint positions, and stay within the joint limits when those bind: a
// fast line near the edge of the workspace.
TEST(TrajectoryTest, JointLimitsBindNearTheEdgeAndHoldBetweenSamples) {
  MotionLimits limits;
  limits.tool_speed_mm_per_s = 2000.0;
  limits.tool_acceleration_mm_per_s2 = 20000.0;
  limits.tool_jerk_mm_per_s3 = 1e6;
  limits.joint_velocity_rad_per_s = 3.0;
  limits.joint_acceleration_rad_per_s2 = 40.0;
  PlanOptions options;
  PlanReport report;
  const ToolPoint a{-60, -175}, b{60, -175};
  auto t = Trajectory::PlanToolPath(Geometry(), IkOf(a),
                                    ToolPath::Line(a, b).value(), limits,
                                    options, &report)
               .value();
  EXPECT_THAT(report.binding_limits.at(0), HasSubstr("joint"));
  EXPECT_LT(report.peak_tool_speed_mm_per_s, 2000.0);
  // Sample at a period unrelated to the planning one.
  const double h = 0.000371;
  TrajectorySample prev, cur, next;
  ASSERT_TRUE(t->SampleAt(0.0, false, &prev));
  ASSERT_TRUE(t->SampleAt(h, false, &cur));
  for (double ts = 2 * h; ts <= t->duration_s(); ts += h) {
    ASSERT_TRUE(t->SampleAt(ts, false, &next));
    const double fd1 =
        (next.joints.theta1_rad - prev.joints.theta1_rad) / (2 * h);
    const double fd4 =
        (next.joints.theta4_rad - prev.joints.theta4_rad) / (2 * h);
    const double dd1 = (next.joints.theta1_rad - 2 * cur.joints.theta1_rad +
                        prev.joints.theta1_rad) /
                       (h * h);
    const double dd4 = (next.joints.theta4_rad - 2 * cur.joints.theta4_rad +
                        prev.joints.theta4_rad) /
                       (h * h);
    ASSERT_NEAR(cur.joint_velocity.theta1_rad_per_s, fd1, 2e-3) << ts;
    ASSERT_NEAR(cur.joint_velocity.theta4_rad_per_s, fd4, 2e-3) << ts;
    ASSERT_LE(std::fabs(fd1), 3.0 * 1.001);
    ASSERT_LE(std::fabs(fd4), 3.0 * 1.001);
    ASSERT_LE(std::fabs(dd1), 40.0 * 1.01);
    ASSERT_LE(std::fabs(dd4), 40.0 * 1.01);
    prev = cur;
    cur = next;
  }
}

TEST(TrajectoryTest, RandomLinesAndArcsRespectEveryLimit) {
  SeededRandom rng(99);
  D2_TRACE_SEED(rng);
  MotionLimits limits;
  PlanOptions options;
  int planned = 0, rejected = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const ToolPoint a{rng.Uniform(-60, 60), rng.Uniform(-200, -110)};
    ToolPath path =
        ToolPath::Line(a, {rng.Uniform(-60, 60), rng.Uniform(-200, -110)})
            .value();
    if (trial % 2 == 1) {
      const double r = rng.Uniform(2, 30);
      const double start = rng.Uniform(-M_PI, M_PI);
      const ToolPoint c{a.x_mm - r * std::cos(start),
                        a.y_mm - r * std::sin(start)};
      path = ToolPath::Arc({c, r, start, rng.Uniform(-6, 6)}).value();
    }
    MotionLimits l = limits;
    l.tool_speed_mm_per_s = rng.Uniform(10, limits.tool_speed_mm_per_s);
    auto from = InverseKinematics(PaperGeometry(), a);
    if (!from.ok()) {
      ++rejected;
      continue;
    }
    PlanReport report;
    auto t =
        Trajectory::PlanToolPath(Geometry(), *from, path, l, options, &report);
    if (!t.ok()) {
      // Only reasons a valid request may have: outside or near a singularity.
      ASSERT_EQ(t.status().code(), absl::StatusCode::kOutOfRange) << t.status();
      ++rejected;
      continue;
    }
    ++planned;
    ASSERT_LE(report.peak_tool_speed_mm_per_s,
              l.tool_speed_mm_per_s * (1 + 1e-9));
    ASSERT_LE(report.peak_tool_acceleration_mm_per_s2,
              l.tool_acceleration_mm_per_s2 * (1 + 1e-9));
    for (int i = 0; i < 2; ++i) {
      ASSERT_LE(report.peak_joint_velocity_rad_per_s[i],
                l.joint_velocity_rad_per_s * (1 + 1e-9));
      ASSERT_LE(report.peak_joint_acceleration_rad_per_s2[i],
                l.joint_acceleration_rad_per_s2 * (1 + 1e-9));
    }
    ASSERT_GE(report.min_type1_margin_rad, options.margins.type1_rad);
    // Ends exactly at the path's end, at rest.
    TrajectorySample end;
    ASSERT_TRUE((*t)->SampleAt((*t)->duration_s(), false, &end));
    ASSERT_NEAR(Dist(end.tool, path.At(path.length_mm()).position), 0.0, 1e-9);
    ASSERT_EQ(end.s_dot, 0.0);
  }
  EXPECT_GT(planned, 100);
  RecordProperty("rejected", rejected);
}

// A joint move is a straight line in joint space; the joint with the longer
// travel moves as a lone axis would: T = D / v + v / a + a / j for a long
// move with a trapezoidal acceleration (v > a^2 / j).
TEST(TrajectoryTest, JointMoveIsSynchronisedAndTimeOptimalForTheLongerJoint) {
  MotionLimits l;
  l.joint_velocity_rad_per_s = 2.0;
  l.joint_acceleration_rad_per_s2 = 20.0;
  l.joint_jerk_rad_per_s3 = 400.0;
  const JointAngles from{-1.0, 0.2}, to{0.3, 0.9};
  PlanReport report;
  auto t =
      Trajectory::PlanJointMove(Geometry(), from, to, l, PlanOptions(), &report)
          .value();
  const double d = 1.3;
  EXPECT_NEAR(t->duration_s(), d / 2.0 + 2.0 / 20.0 + 20.0 / 400.0, 1e-12);
  EXPECT_NEAR(report.peak_joint_velocity_rad_per_s[0], 2.0, 1e-9);
  for (double ts = 0.0; ts <= t->duration_s(); ts += 0.01) {
    TrajectorySample s;
    ASSERT_TRUE(t->SampleAt(ts, false, &s));
    const double u = (s.joints.theta1_rad - from.theta1_rad) / d;
    ASSERT_NEAR(s.joints.theta4_rad, from.theta4_rad + u * 0.7, 1e-12);
  }
  TrajectorySample end;
  ASSERT_TRUE(t->SampleAt(t->duration_s(), false, &end));
  EXPECT_EQ(end.joints.theta1_rad, to.theta1_rad);
  EXPECT_EQ(end.joints.theta4_rad, to.theta4_rad);
}

// Sharp corners stop the motion; a blend keeps it moving, slowing only
// near the blend arc, so it is also faster.
TEST(TrajectoryTest, SharpCornersAreStoppedAtBlendedOnesAreNot) {
  const std::vector<ToolPoint> pts{{-30, -140}, {0, -170}, {30, -140}};
  auto sharp = Trajectory::PlanToolPath(Geometry(), IkOf(pts[0]),
                                        ToolPath::Waypoints(pts, 0.0).value(),
                                        MotionLimits(), PlanOptions())
                   .value();
  auto blended = Trajectory::PlanToolPath(Geometry(), IkOf(pts[0]),
                                          ToolPath::Waypoints(pts, 5.0).value(),
                                          MotionLimits(), PlanOptions())
                     .value();
  EXPECT_EQ(sharp->section_count(), 2);
  EXPECT_EQ(blended->section_count(), 1);
  // The tool passes the corner of the sharp path at rest.
  double min_speed_near_corner = 1e9;
  for (double ts = 0.0; ts <= sharp->duration_s(); ts += 1e-4) {
    TrajectorySample s;
    ASSERT_TRUE(sharp->SampleAt(ts, false, &s));
    if (Dist(s.tool, pts[1]) < 1e-3) {
      min_speed_near_corner = std::min(min_speed_near_corner, s.s_dot);
    }
  }
  EXPECT_LT(min_speed_near_corner, 1.0);
  // The blended path never stops between its ends.
  for (double ts = 0.05; ts <= blended->duration_s() - 0.05; ts += 1e-3) {
    TrajectorySample s;
    ASSERT_TRUE(blended->SampleAt(ts, false, &s));
    ASSERT_GT(s.s_dot, 1.0) << ts;
  }
  EXPECT_LT(blended->duration_s(), sharp->duration_s());
}

TEST(TrajectoryTest, PathsLeavingTheWorkspaceAreRejectedWithWhere) {
  const ToolPoint a{0, -150};
  auto t = Trajectory::PlanToolPath(Geometry(), IkOf(a),
                                    ToolPath::Line(a, {0, -260}).value(),
                                    MotionLimits(), PlanOptions());
  ASSERT_EQ(t.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(t.status().message()), HasSubstr("s = "));
}

// Point D (both arms down) is 0.1027 rad from Type 1 and 0.2054 rad from
// Type 2 (paper-notes): with margins wider than that, a line to it is
// rejected before any motion, with the singularity named.
TEST(TrajectoryTest, PathsIntoASingularityMarginAreRejected) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint d = ForwardKinematics(g, {-M_PI / 2, M_PI / 2}).value().tool;
  const ToolPoint a{0, -150};
  PlanOptions type2;
  type2.margins = {0.0, 0.3};
  auto t = Trajectory::PlanToolPath(
      Geometry(), IkOf(a), ToolPath::Line(a, d).value(), MotionLimits(), type2);
  ASSERT_EQ(t.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_EQ(util::ErrorReason(t.status()), util::kReasonSingularity);
  EXPECT_THAT(std::string(t.status().message()), HasSubstr("Type-2"));
  PlanOptions type1;
  type1.margins = {0.2, 0.0};
  t = Trajectory::PlanToolPath(
      Geometry(), IkOf(a), ToolPath::Line(a, d).value(), MotionLimits(), type1);
  ASSERT_EQ(t.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(t.status().message()), HasSubstr("Type-1"));
  // The default margins keep the neighbourhood of D usable (paper-notes; D
  // itself lies on two joint limits at once).
  const ToolPoint near_d{a.x_mm + 0.99 * (d.x_mm - a.x_mm),
                         a.y_mm + 0.99 * (d.y_mm - a.y_mm)};
  auto ok = Trajectory::PlanToolPath(Geometry(), IkOf(a),
                                     ToolPath::Line(a, near_d).value(),
                                     MotionLimits(), PlanOptions());
  EXPECT_TRUE(ok.ok()) << ok.status();
}

TEST(TrajectoryTest, PathMustStartWhereTheToolIs) {
  auto t =
      Trajectory::PlanToolPath(Geometry(), IkOf({0, -150}),
                               ToolPath::Line({1, -150}, {10, -150}).value(),
                               MotionLimits(), PlanOptions());
  ASSERT_EQ(t.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(t.status().message()), HasSubstr("1 mm from"));
}

// Joints in another working mode than configured: IK of the path's start
// would jump; the plan is refused instead.
TEST(TrajectoryTest, AToolPathFromAnotherWorkingModeIsRefused) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint a{0, -150};
  const JointAngles other =
      InverseKinematics(g, a, {ElbowMode::kIn, ElbowMode::kOut}).value();
  auto t = Trajectory::PlanToolPath(Geometry(), other,
                                    ToolPath::Line(a, {10, -150}).value(),
                                    MotionLimits(), PlanOptions());
  ASSERT_EQ(t.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(t.status().message()), HasSubstr("working mode"));
}

TEST(TrajectoryTest, LimitsTooSmallForTheDistanceAreOutOfRange) {
  // Found by the fuzzer: a denormal joint velocity is positive and finite,
  // but the plan would last ~1e323 s and its per-cycle samples overflow.
  MotionLimits l;
  l.joint_velocity_rad_per_s = 4.94065645841247e-324;
  l.joint_acceleration_rad_per_s2 = 4.94065645841247e-324;
  PlanReport report;
  auto t = Trajectory::PlanJointMove(Geometry(), {0, 0}, {-0.5, 0.5}, l,
                                     PlanOptions(), &report);
  ASSERT_EQ(t.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(t.status().message()),
              HasSubstr("the limits are too small for it"));
  // A slow but meant motion (a minute) still plans.
  l.joint_velocity_rad_per_s = 0.5 / 60.0;
  l.joint_acceleration_rad_per_s2 = 1.0;
  auto slow = Trajectory::PlanJointMove(Geometry(), {0, 0}, {-0.5, 0.5}, l,
                                        PlanOptions());
  ASSERT_TRUE(slow.ok()) << slow.status();
  EXPECT_NEAR((*slow)->duration_s(), 60.0, 1.0);
}

TEST(TrajectoryTest, JointTargetBeyondALimitIsOutOfRange) {
  auto t = Trajectory::PlanJointMove(Geometry(), {0, 0}, {1.0, 0},
                                     MotionLimits(), PlanOptions());
  ASSERT_EQ(t.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(t.status().message()), HasSubstr("theta1_rad"));
}

TEST(TrajectoryTest, LimitsAboveTheCeilingNameTheField) {
  MotionLimits ceiling, request;
  request.tool_speed_mm_per_s = 1e4;
  const absl::Status s = ceiling.Contains(request);
  EXPECT_EQ(s.code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("tool_speed_mm_per_s = 10000"));
  request = MotionLimits();
  request.joint_jerk_rad_per_s3 = NAN;
  EXPECT_EQ(ceiling.Contains(request).code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace d2delta::core
