#include "d2delta/core/workspace.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "d2delta/core/kinematics.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::PaperGeometry;

Reachability Reach(const RobotGeometry& g, ToolPoint o,
                   const SingularityMargins& m = {}) {
  absl::StatusOr<Reachability> r = CheckReachability(g, o, m);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.value_or(Reachability{});
}

TEST(ReachabilityTest, ThePapersCircleCentreIsReachable) {
  const RobotGeometry g = PaperGeometry();
  const Reachability r = Reach(g, {0.0, -155.0});
  EXPECT_TRUE(r.reachable);
  EXPECT_EQ(r.failure, ReachFailure::kNone);
  ASSERT_TRUE(r.has_solution);
  EXPECT_NEAR(r.joints.theta1_rad, -0.357538958623, 1e-12);
  EXPECT_NEAR(r.singularity.condition_number, 1.93, 0.005);
}

TEST(ReachabilityTest, BeyondReachGivesArmAndExcess) {
  const RobotGeometry g = PaperGeometry();
  // E = (-20, -300): |E - A| = hypot(15.556, 300) against L1 + L2.
  const Reachability r = Reach(g, {0.0, -300.0});
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.failure, ReachFailure::kLeftBeyondReach);
  EXPECT_NEAR(r.excess, std::hypot(15.556, 300.0) - 209.671, 1e-9);
  EXPECT_EQ(r.excess_unit, "mm");
  EXPECT_FALSE(r.has_solution);
  EXPECT_THAT(r.message, HasSubstr("left arm"));
}

TEST(ReachabilityTest, RightArmIsCheckedToo) {
  const RobotGeometry g = PaperGeometry();
  // Far to the left, near the base: within the left arm's reach
  // (|E - A| = 186.9 mm), beyond the right arm's (|D - B| = 217.6 mm).
  const ToolPoint o = {-200.0, -30.0};
  const Reachability r = Reach(g, o);
  EXPECT_EQ(r.failure, ReachFailure::kRightBeyondReach);
  const double d = std::hypot(o.x_mm + 20.0 - g.b().x_mm, o.y_mm);
  EXPECT_NEAR(r.excess, d - (g.l3_mm() + g.l4_mm()), 1e-9);
}

TEST(ReachabilityTest, JointLimitGivesJointAndExcess) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint o = ForwardKinematics(g, {1.0, 0.0}).value().tool;
  const Reachability r = Reach(g, o);
  EXPECT_EQ(r.failure, ReachFailure::kJointLimit);
  EXPECT_NEAR(r.excess, 1.0 - M_PI / 4, 1e-9);
  EXPECT_THAT(r.message, HasSubstr("theta1_rad"));
  EXPECT_TRUE(r.has_solution);
}

TEST(ReachabilityTest, OtherAssemblyModeIsNotReachable) {
  GeometrySpec spec;
  spec.limits = {-3.1, 3.1, -3.1, 3.1};
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  bool found = false;
  for (double t1 = -3.0; t1 <= 3.0 && !found; t1 += 0.05) {
    for (double t4 = -3.0; t4 <= 3.0 && !found; t4 += 0.05) {
      absl::StatusOr<Configuration> p =
          ForwardKinematics(g, {t1, t4}, AssemblyMode::kUp);
      if (!p.ok() || p->working_mode != g.working_mode()) continue;
      found = true;
      const Reachability r = Reach(g, p->tool);
      EXPECT_EQ(r.failure, ReachFailure::kAssemblyMode);
      EXPECT_FALSE(r.reachable);
    }
  }
  EXPECT_TRUE(found);
}

TEST(ReachabilityTest, SingularityMarginsAreReasons) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint d = ForwardKinematics(g, {-M_PI / 2, M_PI / 2}).value().tool;
  // Point D is 0.1027 rad from Type 1 and 0.2054 rad from Type 2.
  EXPECT_TRUE(Reach(g, d).reachable);
  SingularityMargins wide1{0.2, 0.0};
  Reachability r = Reach(g, d, wide1);
  EXPECT_EQ(r.failure, ReachFailure::kType1Margin);
  EXPECT_NEAR(r.excess, 0.2 - 5.884 * M_PI / 180, 1e-4);
  SingularityMargins wide2{0.0, 0.3};
  r = Reach(g, d, wide2);
  EXPECT_EQ(r.failure, ReachFailure::kType2Margin);
  EXPECT_NEAR(r.excess, 0.3 - 11.768 * M_PI / 180, 1e-4);
}

TEST(ReachabilityTest, BadInputIsInvalidArgument) {
  const RobotGeometry g = PaperGeometry();
  absl::StatusOr<Reachability> r = CheckReachability(g, {NAN, 0.0}, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("x_mm"));
  r = CheckReachability(g, {0.0, -150.0}, {-1.0, 0.1});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(CornerExtremesTest, PaperSectionFiveWithinFifteenHundredths) {
  const RobotGeometry g = PaperGeometry();
  const auto corners = CornerExtremes(g);
  const ToolPoint paper[4] = {
      {-132.6, -90.2}, {132.6, -90.2}, {0.0, -100.0}, {0.0, -209.0}};
  const char* names[4] = {"A", "B", "C", "D"};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(corners[i].name, names[i]);
    ASSERT_TRUE(corners[i].assembles);
    EXPECT_LE(std::hypot(corners[i].tool.x_mm - paper[i].x_mm,
                         corners[i].tool.y_mm - paper[i].y_mm),
              0.15)
        << names[i];
  }
}

TEST(WorkspaceGridTest, CellsCarryReachabilityAndConditionNumber) {
  const RobotGeometry g = PaperGeometry();
  const RectangleMm region{-140, 140, -215, -85};
  absl::StatusOr<WorkspaceGrid> grid = SampleWorkspaceGrid(g, region, 5.0, {});
  ASSERT_TRUE(grid.ok()) << grid.status();
  EXPECT_EQ(grid->columns, 56);
  EXPECT_EQ(grid->rows, 26);
  ASSERT_EQ(grid->cells.size(), 56u * 26u);
  int reachable = 0;
  for (const GridCell& c : grid->cells) {
    const Reachability r = Reach(g, c.center);
    ASSERT_EQ(c.reachable, r.reachable);
    if (c.reachable) {
      ++reachable;
      EXPECT_GE(c.condition_number, 1.0);
      EXPECT_LT(c.condition_number, 20.0);
    }
  }
  EXPECT_EQ(grid->reachable_cells, reachable);
  // Cell area times count approximates the workspace area (about 18700 mm^2
  // from the boundary polygon; a coarse grid is within a few percent).
  EXPECT_NEAR(reachable * 25.0, 18700.0, 0.05 * 18700.0);
}

TEST(WorkspaceGridTest, RejectsBadRegionsAndHugeGrids) {
  const RobotGeometry g = PaperGeometry();
  EXPECT_EQ(SampleWorkspaceGrid(g, {0, -1, 0, 1}, 1.0, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(SampleWorkspaceGrid(g, {0, 1, 0, 1}, 0.0, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  absl::StatusOr<WorkspaceGrid> huge =
      SampleWorkspaceGrid(g, {0, 100, 0, 100}, 0.01, {}, 1000);
  EXPECT_EQ(huge.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(huge.status().message()), HasSubstr("limit of 1000"));
}

}  // namespace
}  // namespace d2delta::core
