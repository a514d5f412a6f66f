#include "d2delta/core/kinematics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "d2delta/core/differential.h"
#include "d2delta/util/error_info.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using testing::PaperGeometry;
using testing::SeededRandom;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// paper-notes, "Reference values for tests" (printed to 9 decimals).
TEST(ForwardKinematicsTest, MatchesPaperNotesReferenceValues) {
  const RobotGeometry g = PaperGeometry();
  struct Case {
    JointAngles q;
    ToolPoint o;
  } cases[] = {
      {{0.0, 0.0}, {0.000000000, -132.764792950}},
      {{M_PI / 4, M_PI / 4}, {-79.069240590, -109.098143290}},
      {{0.2, -0.1}, {-4.801082059, -124.382498598}},
  };
  for (const Case& c : cases) {
    absl::StatusOr<Configuration> pose = ForwardKinematics(g, c.q);
    ASSERT_TRUE(pose.ok()) << pose.status();
    EXPECT_NEAR(pose->tool.x_mm, c.o.x_mm, 5e-10);
    EXPECT_NEAR(pose->tool.y_mm, c.o.y_mm, 5e-10);
    EXPECT_EQ(pose->assembly_mode, AssemblyMode::kDown);
  }
}

// paper-notes: IK values printed to 12 decimals.
TEST(InverseKinematicsTest, MatchesPaperNotesReferenceValues) {
  const RobotGeometry g = PaperGeometry();
  absl::StatusOr<JointAngles> q = InverseKinematics(g, {10.0, -150.0});
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_NEAR(q->theta1_rad, -0.367604772570, 5e-13);
  EXPECT_NEAR(q->theta4_rad, 0.202245426175, 5e-13);
  q = InverseKinematics(g, {0.0, -155.0});
  ASSERT_TRUE(q.ok()) << q.status();
  EXPECT_NEAR(q->theta1_rad, -0.357538958623, 5e-13);
  EXPECT_NEAR(q->theta4_rad, 0.357538958623, 5e-13);
}

// Paper section 5: the four extreme positions, within 0.15 mm of the
// paper's (rounded) figures.
TEST(ForwardKinematicsTest, ReproducesPaperSectionFiveExtremes) {
  const RobotGeometry g = PaperGeometry();
  struct Case {
    JointAngles q;
    ToolPoint paper;
  } cases[] = {
      {{M_PI / 4, M_PI / 2}, {-132.6, -90.2}},
      {{-M_PI / 2, -M_PI / 4}, {132.6, -90.2}},
      {{M_PI / 4, -M_PI / 4}, {0.0, -100.0}},
      {{-M_PI / 2, M_PI / 2}, {0.0, -209.0}},
  };
  for (const Case& c : cases) {
    absl::StatusOr<Configuration> pose = ForwardKinematics(g, c.q);
    ASSERT_TRUE(pose.ok()) << pose.status();
    EXPECT_LE(std::hypot(pose->tool.x_mm - c.paper.x_mm,
                         pose->tool.y_mm - c.paper.y_mm),
              0.15)
        << "theta = (" << c.q.theta1_rad << ", " << c.q.theta4_rad << ")";
  }
}

TEST(ForwardKinematicsTest, MechanismIsClosed) {
  // Every link keeps its length and ED stays parallel to AB.
  const RobotGeometry g = PaperGeometry();
  const Configuration p = ForwardKinematics(g, {0.3, 0.4}).value();
  EXPECT_NEAR(Norm(p.elbow_left - g.a()), g.l1_mm(), 1e-12);
  EXPECT_NEAR(Norm(p.end_left - p.elbow_left), g.l2_mm(), 1e-11);
  EXPECT_NEAR(Norm(p.end_right - p.elbow_right), g.l3_mm(), 1e-11);
  EXPECT_NEAR(Norm(p.elbow_right - g.b()), g.l4_mm(), 1e-12);
  EXPECT_NEAR(p.end_right.x_mm - p.end_left.x_mm, g.l6_mm(), 1e-12);
  EXPECT_EQ(p.end_right.y_mm, p.end_left.y_mm);
  // Passive angles agree with the corrected eq. (2) and (3).
  EXPECT_NEAR(p.tool.x_mm,
              -0.5 * g.l5_mm() - g.l1_mm() * std::cos(0.3) +
                  g.l2_mm() * std::cos(p.theta2_rad) + 0.5 * g.l6_mm(),
              1e-10);
  EXPECT_NEAR(p.tool.y_mm,
              g.l1_mm() * std::sin(0.3) - g.l2_mm() * std::sin(p.theta2_rad),
              1e-10);
  EXPECT_NEAR(p.tool.x_mm,
              0.5 * g.l5_mm() + g.l4_mm() * std::cos(0.4) -
                  g.l3_mm() * std::cos(p.theta3_rad) - 0.5 * g.l6_mm(),
              1e-10);
  EXPECT_NEAR(p.tool.y_mm,
              -g.l4_mm() * std::sin(0.4) - g.l3_mm() * std::sin(p.theta3_rad),
              1e-10);
}

TEST(ForwardKinematicsTest, BothAssemblyModesAreMirrorImagesAboutFPrimeCPrime) {
  const RobotGeometry g = PaperGeometry();
  const Configuration down =
      ForwardKinematics(g, {0.1, 0.2}, AssemblyMode::kDown).value();
  const Configuration up =
      ForwardKinematics(g, {0.1, 0.2}, AssemblyMode::kUp).value();
  EXPECT_EQ(down.assembly_mode, AssemblyMode::kDown);
  EXPECT_EQ(up.assembly_mode, AssemblyMode::kUp);
  EXPECT_LT(down.tool.y_mm, up.tool.y_mm);
  // Both satisfy the distal constraints.
  for (const Configuration* p : {&down, &up}) {
    EXPECT_NEAR(Norm(p->end_left - p->elbow_left), g.l2_mm(), 1e-10);
    EXPECT_NEAR(Norm(p->end_right - p->elbow_right), g.l3_mm(), 1e-10);
  }
}

TEST(ForwardKinematicsTest, UnassemblableInputSaysByHowMuch) {
  // Short distal links and wide limits. At theta = (0, 0) both arms point
  // outwards along the base line, so |C' - F'| = L1 + L4 + L5 - L6 =
  // 146.966 mm, beyond L2 + L3 = 120 mm by 26.966 mm.
  GeometrySpec spec;
  spec.limits = {-3.1, 3.1, -3.1, 3.1};
  spec.l2_mm = spec.l3_mm = 60.0;
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  absl::StatusOr<Configuration> p = ForwardKinematics(g, {0.0, 0.0});
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(p.status().message()),
              AllOf(HasSubstr("do not assemble"), HasSubstr("146.966 mm apart"),
                    HasSubstr("L2 + L3 = 120"), HasSubstr("by 26.966 mm")));
  EXPECT_EQ(util::ErrorReason(p.status()), util::kReasonDoesNotAssemble);
}

TEST(ForwardKinematicsTest, NonFiniteInputIsInvalidArgument) {
  const RobotGeometry g = PaperGeometry();
  absl::StatusOr<Configuration> p = ForwardKinematics(g, {kNan, 0.0});
  ASSERT_FALSE(p.ok());
  EXPECT_EQ(p.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(p.status().message()), HasSubstr("theta1_rad"));
  p = ForwardKinematics(g, {0.0, std::numeric_limits<double>::infinity()});
  EXPECT_THAT(std::string(p.status().message()), HasSubstr("theta4_rad"));
}

TEST(InverseKinematicsTest, BeyondReachSaysWhichArmAndByHowMuch) {
  const RobotGeometry g = PaperGeometry();
  // E = o - (L6/2, 0) straight below A at 300 mm: |E - A| = 300 mm against
  // a reach of L1 + L2 = 209.671 mm.
  const ToolPoint o = {-35.556 + 20.0, -300.0};
  absl::StatusOr<JointAngles> q = InverseKinematics(g, o);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(q.status().message()),
              AllOf(HasSubstr("left arm"), HasSubstr("|E - A| = 300 mm"),
                    HasSubstr("209.671"), HasSubstr("by 90.329 mm")));
  // The same facts as metadata, for programs: the distance and the reach.
  const std::map<std::string, std::string> meta =
      util::ErrorMetadata(q.status());
  EXPECT_EQ(util::ErrorReason(q.status()), util::kReasonBeyondReach);
  ASSERT_EQ(meta.count(util::kMetaValue), 1u);
  ASSERT_EQ(meta.count(util::kMetaLimit), 1u);
  EXPECT_NEAR(std::stod(meta.at(util::kMetaValue)), 300.0, 1e-3);
  EXPECT_NEAR(std::stod(meta.at(util::kMetaLimit)), 57.927 + 151.744, 1e-3);
}

TEST(InverseKinematicsTest, TooCloseToThePivotIsReported) {
  const RobotGeometry g = PaperGeometry();
  // D = B exactly: |D - B| = 0 < L3 - L4.
  const ToolPoint o = {g.b().x_mm - 20.0, 0.0};
  absl::StatusOr<JointAngles> q = InverseKinematics(g, o);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(q.status().message()), HasSubstr("too close"));
}

TEST(InverseKinematicsTest, JointLimitSaysWhichJointAndByHowMuch) {
  const RobotGeometry g = PaperGeometry();
  // theta = (1.0, 0.0) is beyond theta1's upper limit pi/4 by 1 - pi/4.
  const ToolPoint o = ForwardKinematics(g, {1.0, 0.0}).value().tool;
  absl::StatusOr<JointAngles> q = InverseKinematics(g, o);
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(
      std::string(q.status().message()),
      AllOf(HasSubstr("theta1_rad = 1"), HasSubstr("upper limit 0.785398"),
            HasSubstr("by 0.214602")));
  // The unchecked call still solves it.
  absl::StatusOr<JointAngles> free = InverseKinematics(g, o, g.working_mode());
  ASSERT_TRUE(free.ok());
  EXPECT_NEAR(free->theta1_rad, 1.0, 1e-12);
}

// A tool point whose elbows-out solution lies inside wide limits but only in
// the upper assembly mode (found by a scan of FK in that mode).
ToolPoint UpperModeOutOutPoint(const RobotGeometry& wide) {
  for (double t1 = -3.0; t1 <= 3.0; t1 += 0.05) {
    for (double t4 = -3.0; t4 <= 3.0; t4 += 0.05) {
      absl::StatusOr<Configuration> p =
          ForwardKinematics(wide, {t1, t4}, AssemblyMode::kUp);
      if (p.ok() && p->working_mode == wide.working_mode()) return p->tool;
    }
  }
  ADD_FAILURE() << "no such point";
  return {};
}

TEST(InverseKinematicsTest, WrongAssemblyModeIsRefused) {
  GeometrySpec spec;
  spec.limits = {-3.1, 3.1, -3.1, 3.1};
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  absl::StatusOr<JointAngles> q = InverseKinematics(g, UpperModeOutOutPoint(g));
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(q.status().message()),
              HasSubstr("only in assembly mode up"));
  EXPECT_EQ(util::ErrorReason(q.status()), util::kReasonAssemblyMode);
}

TEST(InverseKinematicsTest, NonFiniteInputIsInvalidArgument) {
  const RobotGeometry g = PaperGeometry();
  absl::StatusOr<JointAngles> q = InverseKinematics(g, {0.0, kNan});
  ASSERT_FALSE(q.ok());
  EXPECT_EQ(q.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(q.status().message()), HasSubstr("y_mm"));
  EXPECT_EQ(InverseKinematicsAll(g, {kNan, 0.0}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(InverseKinematicsTest, AllSolutionsAreDistinctAndEachClosesTheLoop) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint o = {10.0, -150.0};
  absl::StatusOr<AllIkSolutions> all = InverseKinematicsAll(g, o);
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->count, 4);
  int within = 0;
  for (int i = 0; i < 4; ++i) {
    const IkSolution& s = all->solutions[i];
    EXPECT_EQ(s.working_mode, kAllWorkingModes[i]);
    const Configuration pose =
        ForwardKinematics(g, s.joints, s.assembly_mode).value();
    EXPECT_NEAR(pose.tool.x_mm, o.x_mm, 1e-9);
    EXPECT_NEAR(pose.tool.y_mm, o.y_mm, 1e-9);
    EXPECT_EQ(pose.working_mode, s.working_mode);
    within += s.within_limits ? 1 : 0;
  }
  // Only elbows-out lies inside the paper's limits.
  EXPECT_EQ(within, 1);
  EXPECT_TRUE(all->solutions[0].within_limits);
  EXPECT_NEAR(all->solutions[0].joints.theta1_rad, -0.367604772570, 1e-12);
}

TEST(CheckJointLimitsTest, NamesJointLimitAndExcess) {
  const RobotGeometry g = PaperGeometry();
  EXPECT_TRUE(CheckJointLimits(g, {0.0, 0.0}).ok());
  EXPECT_TRUE(CheckJointLimits(g, {M_PI / 4, M_PI / 2}).ok());  // inclusive
  absl::Status s = CheckJointLimits(g, {0.0, -1.0});
  EXPECT_EQ(s.code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(s.message()),
              AllOf(HasSubstr("theta4_rad = -1"),
                    HasSubstr("below lower limit -0.785398"),
                    HasSubstr("by 0.214602 rad")));
}

TEST(InverseKinematicsTest, NoHoleAtThetaEqualsPi) {
  // A range around pi for theta1 (the tangent half-angle form has a pole
  // there); the loop must still close to rounding.
  GeometrySpec spec;
  spec.limits = {2.0, 4.0, -3.0, 3.0};
  spec.working_mode = {ElbowMode::kIn, ElbowMode::kOut};
  for (const AssemblyMode asm_mode : {AssemblyMode::kDown, AssemblyMode::kUp}) {
    spec.assembly_mode = asm_mode;
    absl::StatusOr<RobotGeometry> made = RobotGeometry::Create(spec);
    if (!made.ok()) continue;
    const RobotGeometry g = *made;
    for (const double t1 :
         {M_PI, std::nextafter(M_PI, 0.0), std::nextafter(M_PI, 4.0),
          M_PI - 1e-9, M_PI + 1e-9}) {
      absl::StatusOr<Configuration> pose = ForwardKinematics(g, {t1, 1.0});
      ASSERT_TRUE(pose.ok()) << pose.status();
      absl::StatusOr<JointAngles> q =
          InverseKinematics(g, pose->tool, pose->working_mode);
      ASSERT_TRUE(q.ok()) << q.status();
      EXPECT_NEAR(q->theta1_rad, t1, 1e-12);
      EXPECT_NEAR(q->theta4_rad, 1.0, 1e-12);
    }
    return;
  }
  FAIL() << "no assembly mode assembles with these limits";
}

// Round trips on 1e5 seeded samples inside the paper's limits.
TEST(RoundTripTest, PaperLimitsFkThenIk) {
  const RobotGeometry g = PaperGeometry();
  const JointLimits& l = g.limits();
  SeededRandom rng(20261213);
  D2_TRACE_SEED(rng);
  double worst = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const JointAngles q = {rng.Uniform(l.theta1_min_rad, l.theta1_max_rad),
                           rng.Uniform(l.theta4_min_rad, l.theta4_max_rad)};
    absl::StatusOr<Configuration> pose = ForwardKinematics(g, q);
    ASSERT_TRUE(pose.ok()) << pose.status();
    absl::StatusOr<JointAngles> back = InverseKinematics(g, pose->tool);
    ASSERT_TRUE(back.ok()) << back.status();
    const double err = std::fmax(std::fabs(back->theta1_rad - q.theta1_rad),
                                 std::fabs(back->theta4_rad - q.theta4_rad));
    worst = std::fmax(worst, err);
    ASSERT_LE(err, 1e-9) << "q = (" << q.theta1_rad << ", " << q.theta4_rad
                         << ")";
  }
  RecordProperty("worst_error_rad", std::to_string(worst));
}

// Round trips in every assembly x working mode, wherever each assembles:
// q drawn over almost the full circle, FK in each assembly mode, IK in the
// pose's own working mode. The tolerance grows with the condition number,
// as the problem's sensitivity does.
TEST(RoundTripTest, AllModesWherverTheyAssemble) {
  GeometrySpec spec;
  spec.limits = {-3.14, 3.14, -3.14, 3.14};
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  SeededRandom rng(7);
  D2_TRACE_SEED(rng);
  std::map<std::tuple<int, int, int>, int> per_mode;
  for (int i = 0; i < 100000; ++i) {
    const JointAngles q = {rng.Uniform(-3.14, 3.14), rng.Uniform(-3.14, 3.14)};
    const AssemblyMode asm_mode =
        (i % 2) ? AssemblyMode::kUp : AssemblyMode::kDown;
    absl::StatusOr<Configuration> pose = ForwardKinematics(g, q, asm_mode);
    if (!pose.ok()) continue;
    absl::StatusOr<JointAngles> back =
        InverseKinematics(g, pose->tool, pose->working_mode);
    ASSERT_TRUE(back.ok()) << back.status();
    const double kappa = ToolJacobianConditionNumber(g, *pose);
    const double tol = 1e-9 * std::fmax(1.0, kappa / 10.0);
    const double err = std::fmax(std::fabs(back->theta1_rad - q.theta1_rad),
                                 std::fabs(back->theta4_rad - q.theta4_rad));
    ASSERT_LE(err, tol) << "q = (" << q.theta1_rad << ", " << q.theta4_rad
                        << "), kappa = " << kappa;
    // And the modes of the reconstructed pose are the drawn ones.
    const Configuration again = ConfigurationOf(g, *back, pose->tool);
    if (kappa < 1e6) {
      ASSERT_EQ(again.working_mode, pose->working_mode);
      ASSERT_EQ(again.assembly_mode, asm_mode);
    }
    ++per_mode[{Sign(asm_mode), LeftSign(pose->working_mode.left),
                RightSign(pose->working_mode.right)}];
  }
  // Every one of the 2 x 4 mode combinations was exercised.
  ASSERT_EQ(per_mode.size(), 8u);
  for (const auto& [mode, n] : per_mode) EXPECT_GT(n, 100);
}

}  // namespace
}  // namespace d2delta::core
