#include "d2delta/core/path_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "d2delta/core/kinematics.h"
#include "d2delta/core/workspace.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::PaperGeometry;
using testing::SeededRandom;

bool Reachable(const RobotGeometry& g, ToolPoint p,
               const SingularityMargins& m = {}) {
  return CheckReachability(g, p, m).value().reachable;
}

// The lowest point of the top boundary between C and A: the curve theta1 =
// pi/4 (left arm at its clockwise limit), minimised over theta4 by golden
// section on FK alone.
ToolPoint LowestPointOfLeftLimitCurve(const RobotGeometry& g) {
  auto y = [&](double t4) {
    return ForwardKinematics(g, {M_PI / 4, t4}).value().tool.y_mm;
  };
  double lo = -M_PI / 4, hi = M_PI / 2;
  const double r = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 200; ++i) {
    const double a = hi - r * (hi - lo), b = lo + r * (hi - lo);
    (y(a) < y(b) ? hi : lo) = (y(a) < y(b) ? b : a);
  }
  return ForwardKinematics(g, {M_PI / 4, 0.5 * (lo + hi)}).value().tool;
}

TEST(PathCheckTest, ThePapersCircleIsCertifiedInside) {
  const RobotGeometry g = PaperGeometry();
  for (const double turns : {1.0, 2.0, -1.0}) {
    absl::StatusOr<PathCheckResult> r =
        CheckArc(g, {{0.0, -155.0}, 20.0, 0.0, 2 * M_PI * turns}, {});
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->inside) << r->message;
    EXPECT_LT(r->evaluations, 1000);
  }
}

TEST(PathCheckTest, FindsAViolationHiddenBetweenNaiveSamples) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint low = LowestPointOfLeftLimitCurve(g);
  ASSERT_NEAR(low.y_mm, -110.74, 0.05);  // the dip of the top boundary
  // A horizontal segment 0.5 um above the dip: outside only within about
  // +-0.35 mm of it. Samples every 1 mm, offset by half a step, all pass.
  const double y = low.y_mm + 0.0005;
  const LineSegment seg = {{low.x_mm - 20.5, y}, {low.x_mm + 19.5, y}};
  for (int k = 0; k <= 40; ++k) {
    ASSERT_TRUE(Reachable(g, {seg.start.x_mm + k, y})) << "sample " << k;
  }
  ASSERT_FALSE(Reachable(g, {low.x_mm, y}));  // the truth at the dip
  absl::StatusOr<PathCheckResult> r = CheckSegment(g, seg, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->inside);
  EXPECT_EQ(r->violated_constraint, "theta1 upper limit");
  EXPECT_NEAR(r->violation_point.x_mm, low.x_mm, 0.5);
  EXPECT_GT(r->violation_amount, 0.0);  // a proven violation, not a doubt
  EXPECT_THAT(r->message, HasSubstr("theta1 upper limit"));
  // The same segment 0.5 um below the dip is inside.
  const LineSegment below = {{seg.start.x_mm, low.y_mm - 0.0005},
                             {seg.end.x_mm, low.y_mm - 0.0005}};
  EXPECT_TRUE(CheckSegment(g, below, {}).value().inside);
}

TEST(PathCheckTest, FindsAnArcGrazingOutsideBetweenNaiveSamples) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint low = LowestPointOfLeftLimitCurve(g);
  const double radius = 30.0;
  // Top of the arc 0.5 um above the dip, reached at arc length 18.5 mm.
  const CircularArc arc = {{low.x_mm, low.y_mm + 0.0005 - radius},
                           radius,
                           M_PI / 2 - 18.5 / radius,
                           37.0 / radius};
  for (int k = 0; k <= 37; ++k) {
    ASSERT_TRUE(Reachable(g, arc.PointAt(arc.start_angle_rad + k / radius)))
        << "sample " << k;
  }
  absl::StatusOr<PathCheckResult> r = CheckArc(g, arc, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->inside);
  EXPECT_NEAR(r->violation_s_mm, 18.5, 0.5);
}

TEST(PathCheckTest, LocatesTheExitThroughPointD) {
  const RobotGeometry g = PaperGeometry();
  const double y_d =
      ForwardKinematics(g, {-M_PI / 2, M_PI / 2}).value().tool.y_mm;
  absl::StatusOr<PathCheckResult> r =
      CheckSegment(g, {{0.0, -155.0}, {0.0, -250.0}}, {});
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->inside);
  EXPECT_NEAR(r->violation_s_mm, -155.0 - y_d, 1e-5);
  EXPECT_NEAR(r->violation_point.y_mm, y_d, 1e-5);
}

TEST(PathCheckTest, HonoursTheSingularityMargins) {
  const RobotGeometry g = PaperGeometry();
  // Point D is 0.1027 rad from Type 1: a margin of 0.11 rad excludes it.
  const double y_d =
      ForwardKinematics(g, {-M_PI / 2, M_PI / 2}).value().tool.y_mm;
  const LineSegment seg = {{-5.0, -200.0}, {0.0, y_d + 0.01}};
  EXPECT_TRUE(CheckSegment(g, seg, {}).value().inside);
  PathCheckOptions strict;
  strict.margins.type1_rad = 0.11;
  const PathCheckResult r = CheckSegment(g, seg, strict).value();
  EXPECT_FALSE(r.inside);
  EXPECT_THAT(r.violated_constraint, HasSubstr("Type-1"));
}

// Soundness against dense sampling on random segments: "inside" must never
// contain an unreachable sample, and a found unreachable sample must make
// the check fail.
TEST(PathCheckTest, AgreesWithDenseSamplingOnRandomSegments) {
  const RobotGeometry g = PaperGeometry();
  SeededRandom rng(99);
  D2_TRACE_SEED(rng);
  int inside = 0, outside = 0;
  for (int i = 0; i < 300; ++i) {
    const LineSegment seg = {{rng.Uniform(-130, 130), rng.Uniform(-208, -92)},
                             {rng.Uniform(-130, 130), rng.Uniform(-208, -92)}};
    const PathCheckResult r = CheckSegment(g, seg, {}).value();
    const double len = Norm(seg.end - seg.start);
    const int n = static_cast<int>(len / 0.05) + 1;
    bool all_reachable = true;
    for (int k = 0; k <= n && all_reachable; ++k) {
      all_reachable = Reachable(
          g, seg.start + (static_cast<double>(k) / n) * (seg.end - seg.start));
    }
    if (r.inside) {
      ASSERT_TRUE(all_reachable) << "segment " << i;
      ++inside;
    } else {
      ++outside;
    }
    if (!all_reachable) {
      ASSERT_FALSE(r.inside);
    }
  }
  EXPECT_GT(inside, 30);
  EXPECT_GT(outside, 30);
}

TEST(PathCheckTest, BadInputIsInvalidArgument) {
  const RobotGeometry g = PaperGeometry();
  absl::StatusOr<PathCheckResult> r =
      CheckSegment(g, {{NAN, 0.0}, {0.0, -150.0}}, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("start.x_mm"));
  r = CheckArc(g, {{0.0, -155.0}, 0.0, 0.0, 1.0}, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("radius_mm"));
  PathCheckOptions bad;
  bad.min_step_mm = 0.0;
  r = CheckSegment(g, {{0.0, -150.0}, {1.0, -150.0}}, bad);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("min_step_mm"));
}

TEST(PathCheckTest, ADegenerateSegmentIsAPointCheck) {
  const RobotGeometry g = PaperGeometry();
  EXPECT_TRUE(
      CheckSegment(g, {{0.0, -150.0}, {0.0, -150.0}}, {}).value().inside);
  EXPECT_FALSE(
      CheckSegment(g, {{0.0, -50.0}, {0.0, -50.0}}, {}).value().inside);
}

}  // namespace
}  // namespace d2delta::core
