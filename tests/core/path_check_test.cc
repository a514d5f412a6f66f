#include "d2delta/core/path_check.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/core/edges.h"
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

// Edges the start is on (d2delta/core/edges.h). The start: FK of theta1 at
// its lower limit (plus `offset_rad`) and theta4 = 0.3, a point on the
// theta1-limit curve of the lower boundary.
ToolPoint OnTheta1LowerLimit(const RobotGeometry& g, double offset_rad) {
  return ForwardKinematics(g, {-M_PI / 2 + offset_rad, 0.3}).value().tool;
}

// theta1 of the configured working mode's IK, limits not checked (the
// public IK, independent of the constraint model).
double Theta1Of(const RobotGeometry& g, ToolPoint p) {
  return InverseKinematics(g, p, g.working_mode()).value().theta1_rad;
}

// The direction that raises theta1 fastest at `p`, by central differences
// of the public IK (independent of the constraint model).
Point2Mm Theta1Gradient(const RobotGeometry& g, ToolPoint p) {
  const double h = 1e-3;
  auto t1 = [&](double dx, double dy) {
    return Theta1Of(g, {p.x_mm + dx, p.y_mm + dy});
  };
  const Point2Mm grad{(t1(h, 0) - t1(-h, 0)) / (2 * h),
                      (t1(0, h) - t1(0, -h)) / (2 * h)};
  return (1.0 / Norm(grad)) * grad;
}

TEST(PathCheckEdgeTest, LeavingAJointLimitInwardIsCertifiedFromOnOrNearIt) {
  const RobotGeometry g = PaperGeometry();
  // Exactly on the limit, a rounding inside, a rounding beyond it, and half
  // the hold margin beyond it (the rest point of a path that left an edge).
  for (const double offset :
       {0.0, 1e-13, -1e-13, 1e-9, -1e-9, 0.5 * kEdgeHoldMarginRad,
        -0.5 * kEdgeHoldMarginRad, 2 * kEdgeZoneRad}) {
    SCOPED_TRACE(offset);
    const ToolPoint start = OnTheta1LowerLimit(g, offset);
    const Point2Mm in = Theta1Gradient(g, start);
    // Straight inward, and slanted 60 degrees off it either way.
    for (const double turn : {0.0, 1.05, -1.05}) {
      const Point2Mm d{in.x_mm * std::cos(turn) - in.y_mm * std::sin(turn),
                       in.x_mm * std::sin(turn) + in.y_mm * std::cos(turn)};
      const ToolPoint end = start + 10.0 * d;
      ASSERT_TRUE(Reachable(g, end));
      absl::StatusOr<PathCheckResult> r = CheckSegment(g, {start, end}, {});
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_TRUE(r->inside) << "turn " << turn << ": " << r->message;
    }
  }
}

TEST(PathCheckEdgeTest, RunningFurtherOutFromAnEdgeNamesItAndTheFreeWay) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint start = OnTheta1LowerLimit(g, 1e-9);
  const Point2Mm in = Theta1Gradient(g, start);
  // Outward, and slanted 60 degrees off outward.
  for (const double turn : {0.0, 1.05, -1.05}) {
    SCOPED_TRACE(turn);
    const Point2Mm d{-in.x_mm * std::cos(turn) + in.y_mm * std::sin(turn),
                     -in.x_mm * std::sin(turn) - in.y_mm * std::cos(turn)};
    absl::StatusOr<PathCheckResult> r =
        CheckSegment(g, {start, start + 5.0 * d}, {});
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_FALSE(r->inside);
    EXPECT_TRUE(r->starts_at_edge);
    EXPECT_EQ(r->violated_constraint, "theta1 lower limit");
    EXPECT_LT(r->violation_s_mm, 0.01);
    EXPECT_NEAR(r->start_clearance, 1e-9, 1e-10);
    EXPECT_NEAR(Dot(r->inward_direction, in), 1.0, 1e-6);
    EXPECT_THAT(r->message,
                HasSubstr("the path starts at the theta1 lower limit"));
    EXPECT_THAT(r->message, HasSubstr("theta1 increasing"));
  }
}

TEST(PathCheckEdgeTest, AStartFartherBeyondAnEdgeThanTheHoldMarginIsRefused) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint start = OnTheta1LowerLimit(g, -2 * kEdgeHoldMarginRad);
  const ToolPoint end = start + 10.0 * Theta1Gradient(g, start);
  absl::StatusOr<PathCheckResult> r = CheckSegment(g, {start, end}, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->inside);
  EXPECT_EQ(r->violation_s_mm, 0.0);
  EXPECT_NEAR(r->violation_amount, 2 * kEdgeHoldMarginRad, 1e-9);
}

TEST(PathCheckEdgeTest, APathToAPointOnAnEdgeIsCertifiedButNotBeyondIt) {
  const RobotGeometry g = PaperGeometry();
  const ToolPoint from{0.0, -150.0};
  for (const double offset : {0.0, 1e-9, 0.5 * kEdgeZoneRad}) {
    const ToolPoint on = OnTheta1LowerLimit(g, offset);
    absl::StatusOr<PathCheckResult> r = CheckSegment(g, {from, on}, {});
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->inside) << offset << ": " << r->message;
  }
  const ToolPoint beyond = OnTheta1LowerLimit(g, -1e-7);
  absl::StatusOr<PathCheckResult> r = CheckSegment(g, {from, beyond}, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->inside);
  EXPECT_EQ(r->violated_constraint, "theta1 lower limit");
  EXPECT_FALSE(r->starts_at_edge);
}

TEST(PathCheckEdgeTest, APathMayNotEndBeyondAnEdgeItStartedOn) {
  const RobotGeometry g = PaperGeometry();
  // Both ends on the theta1-limit curve, the far one 5e-7 rad beyond it
  // (within the path tolerance, but further out than the start).
  const ToolPoint start = ForwardKinematics(g, {-M_PI / 2, 0.3}).value().tool;
  const ToolPoint end =
      ForwardKinematics(g, {-M_PI / 2 - 5e-7, 0.35}).value().tool;
  absl::StatusOr<PathCheckResult> r = CheckSegment(g, {start, end}, {});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->inside);
  EXPECT_EQ(r->violated_constraint, "theta1 lower limit");
}

// Every kind of edge: from (0, -150) along rays in 16 directions, bisect
// (with the public reachability check) to the last reachable point, then a
// line back to (0, -150) is certified and one 2 mm further out is refused
// naming the edge the start is on. Wider margins make the reach (Type-1)
// and Type-2 edges part of the boundary (within the default joint limits
// the default margins always hold).
TEST(PathCheckEdgeTest, EveryKindOfEdgeCanBeLeftInwardAndNotCrossed) {
  const RobotGeometry g = PaperGeometry();
  SingularityMargins wide_type1, wide_type2;
  wide_type1.type1_rad = 0.6;
  wide_type2.type2_rad = 0.45;
  const ToolPoint centre{0.0, -150.0};
  std::set<std::string> edges;
  for (const SingularityMargins& m :
       {SingularityMargins(), wide_type1, wide_type2}) {
    ASSERT_TRUE(Reachable(g, centre, m));
    PathCheckOptions options;
    options.margins = m;
    for (int i = 0; i < 16; ++i) {
      SCOPED_TRACE(absl::StrCat("type1 ", m.type1_rad, " type2 ", m.type2_rad,
                                " ray ", i));
      const Point2Mm d{std::cos(i * M_PI / 8), std::sin(i * M_PI / 8)};
      double in = 0.0, out = 400.0;
      for (int k = 0; k < 200; ++k) {
        const double mid = 0.5 * (in + out);
        (Reachable(g, centre + mid * d, m) ? in : out) = mid;
      }
      const ToolPoint edge = centre + in * d;
      absl::StatusOr<PathCheckResult> back =
          CheckSegment(g, {edge, centre}, options);
      ASSERT_TRUE(back.ok()) << back.status();
      // A ray may first cross a hole of the workspace on its way out; only
      // edges the straight way back certifies are the boundary seen from
      // the centre.
      absl::StatusOr<PathCheckResult> outward =
          CheckSegment(g, {centre, edge}, options);
      if (!outward->inside) continue;
      EXPECT_TRUE(back->inside) << back->message;
      absl::StatusOr<PathCheckResult> further =
          CheckSegment(g, {edge, edge + 2.0 * d}, options);
      ASSERT_TRUE(further.ok()) << further.status();
      EXPECT_FALSE(further->inside);
      EXPECT_TRUE(further->starts_at_edge) << further->message;
      EXPECT_GT(Dot(further->inward_direction, -1.0 * d), 0.0);
      edges.insert(further->violated_constraint);
    }
  }
  const std::string seen = ::testing::PrintToString(edges);
  EXPECT_THAT(seen, HasSubstr("limit")) << seen;
  EXPECT_THAT(seen, HasSubstr("reach")) << seen;
  EXPECT_THAT(seen, HasSubstr("Type-2")) << seen;
}

TEST(PathCheckEdgeTest, APathFromAnEdgeRunsAtMostThePathToleranceBeyondIt) {
  // Random segments from points on the theta1-limit curve, each either
  // certified (then dense sampling finds theta1 never more than the path
  // tolerance below the limit) or refused.
  const RobotGeometry g = PaperGeometry();
  SeededRandom rng(20);
  D2_TRACE_SEED(rng);
  int certified = 0, refused = 0;
  for (int i = 0; i < 200; ++i) {
    const ToolPoint start =
        ForwardKinematics(
            g, {-M_PI / 2 + rng.Uniform(-1e-6, 1e-6), rng.Uniform(0.0, 0.6)})
            .value()
            .tool;
    const double a = rng.Uniform(-M_PI, M_PI);
    const ToolPoint end =
        start + rng.Uniform(0.001, 20.0) * Point2Mm{std::cos(a), std::sin(a)};
    absl::StatusOr<PathCheckResult> r = CheckSegment(g, {start, end}, {});
    ASSERT_TRUE(r.ok()) << r.status();
    if (!r->inside) {
      ++refused;
      continue;
    }
    ++certified;
    const double floor =
        std::min(0.0, Theta1Of(g, start) + M_PI / 2) - kEdgePathToleranceRad;
    for (int k = 0; k <= 2000; ++k) {
      const ToolPoint p = start + (k / 2000.0) * (end - start);
      ASSERT_GE(Theta1Of(g, p) + M_PI / 2, floor - 1e-12) << i << " " << k;
    }
  }
  // About half of all directions lead inward.
  EXPECT_GT(certified, 50);
  EXPECT_GT(refused, 50);
}

}  // namespace
}  // namespace d2delta::core
