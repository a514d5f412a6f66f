#include "d2delta/core/tool_path.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "d2delta/core/geometry.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using ::testing::HasSubstr;
using testing::SeededRandom;

// |dp/ds| = 1 and the tangent is dp/ds, checked by central differences;
// position and tangent continuous everywhere (G1).
void ExpectUnitSpeedAndG1(const ToolPath& path) {
  const double h = 1e-5;
  const int n = 2000;
  for (int k = 1; k < n; ++k) {
    const double s = path.length_mm() * k / n;
    const PathPoint p = path.At(s);
    const Point2Mm d =
        (1.0 / (2 * h)) * (path.At(s + h).position - path.At(s - h).position);
    ASSERT_NEAR(Norm(d), 1.0, 1e-6) << "s = " << s;
    ASSERT_NEAR(d.x_mm, p.tangent.x_mm, 1e-6) << "s = " << s;
    ASSERT_NEAR(d.y_mm, p.tangent.y_mm, 1e-6) << "s = " << s;
    ASSERT_NEAR(Norm(p.tangent), 1.0, 1e-12);
  }
  for (double b : path.Breakpoints()) {
    const PathPoint before = path.At(b - 1e-9), after = path.At(b + 1e-9);
    EXPECT_NEAR(Norm(after.position - before.position), 0.0, 1e-8);
    EXPECT_NEAR(Norm(after.tangent - before.tangent), 0.0, 1e-7);
  }
}

TEST(ToolPathTest, LineHasItsLengthAndNoCurvature) {
  const ToolPath p = ToolPath::Line({-10, -150}, {20, -110}).value();
  EXPECT_DOUBLE_EQ(p.length_mm(), 50.0);
  EXPECT_NEAR(p.At(25).position.x_mm, 5.0, 1e-12);
  EXPECT_NEAR(p.At(25).position.y_mm, -130.0, 1e-12);
  EXPECT_EQ(p.At(10).curvature_per_mm, 0.0);
  EXPECT_EQ(p.At(1e9).position, (ToolPoint{20, -110}));  // clamped
}

TEST(ToolPathTest, ThePapersCircleTwice) {
  const ToolPath p = ToolPath::Circle({0, -155}, 20, 0.0, 2.0).value();
  EXPECT_NEAR(p.length_mm(), 80 * M_PI, 1e-12);
  for (double s = 0; s <= p.length_mm(); s += 0.7) {
    const PathPoint q = p.At(s);
    ASSERT_NEAR(Norm(q.position - ToolPoint{0, -155}), 20.0, 1e-12);
    ASSERT_NEAR(Dot(q.tangent, q.position - ToolPoint{0, -155}), 0.0, 1e-9);
    ASSERT_DOUBLE_EQ(q.curvature_per_mm, 1.0 / 20);
  }
  EXPECT_NEAR(Norm(p.At(p.length_mm()).position - ToolPoint{20, -155}), 0.0,
              1e-9);
  ExpectUnitSpeedAndG1(p);
  // Through the certified workspace check, as a planner would use it.
  EXPECT_TRUE(
      CheckPath(RobotGeometry::Default(), p.AsUnitSpeedPath(), {})->inside);
}

TEST(ToolPathTest, ClockwiseArcsCurveRight) {
  const ToolPath p = ToolPath::Arc({{0, -150}, 10, M_PI / 2, -M_PI}).value();
  EXPECT_DOUBLE_EQ(p.At(1).curvature_per_mm, -0.1);
  EXPECT_NEAR(p.At(p.length_mm()).position.y_mm, -160.0, 1e-9);
  ExpectUnitSpeedAndG1(p);
}

// A right-angle corner blended with tangent distance t: radius t (tan 45 deg
// = 1), the path misses the corner by t (sqrt 2 - 1), and is shorter than
// the polyline by 2t - t pi / 2.
TEST(ToolPathTest, BlendedCornerMatchesTheTangentArcGeometry) {
  const double t = 5.0;
  const ToolPath p =
      ToolPath::Waypoints({{-50, -150}, {0, -150}, {0, -100}}, t).value();
  EXPECT_NEAR(p.length_mm(), 100.0 - 2 * t + t * M_PI / 2, 1e-12);
  double closest = 1e9;
  for (double s = 0; s <= p.length_mm(); s += 0.001) {
    closest = std::fmin(closest, Norm(p.At(s).position - ToolPoint{0, -150}));
  }
  EXPECT_NEAR(closest, t * (std::sqrt(2.0) - 1), 1e-5);
  EXPECT_NEAR(p.At(50 - t + 1).curvature_per_mm, 1.0 / t, 1e-12);  // left
  ExpectUnitSpeedAndG1(p);
  ASSERT_EQ(p.Breakpoints().size(), 2u);
  EXPECT_NEAR(p.Breakpoints()[0], 50 - t, 1e-12);
}

TEST(ToolPathTest, RandomBlendedPolylinesAreUnitSpeedAndG1) {
  SeededRandom rng(31);
  D2_TRACE_SEED(rng);
  for (int c = 0; c < 50; ++c) {
    std::vector<ToolPoint> pts;
    for (int i = 0; i < 6; ++i) {
      pts.push_back({rng.Uniform(-100, 100), rng.Uniform(-200, -100)});
    }
    absl::StatusOr<ToolPath> p = ToolPath::Waypoints(pts, rng.Uniform(0, 30));
    ASSERT_TRUE(p.ok()) << p.status();
    ExpectUnitSpeedAndG1(*p);
    EXPECT_EQ(p->At(0).position, pts.front());
    EXPECT_NEAR(Norm(p->At(p->length_mm()).position - pts.back()), 0.0, 1e-9);
  }
}

TEST(ToolPathTest, BlendIsClampedToHalfTheShorterSegment) {
  const ToolPath p =
      ToolPath::Waypoints({{0, -150}, {4, -150}, {4, -100}}, 50.0).value();
  // t = 2 (half of 4): radius 2, the first line keeps 2 mm.
  EXPECT_NEAR(p.Breakpoints()[0], 2.0, 1e-12);
  EXPECT_NEAR(p.At(2.5).curvature_per_mm, 0.5, 1e-12);
}

TEST(ToolPathTest, BadInputNamesTheProblem) {
  EXPECT_EQ(ToolPath::Line({0, 0}, {0, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(ToolPath::Line({NAN, 0}, {1, 0}).status().message()),
              HasSubstr("start.x_mm"));
  EXPECT_THAT(std::string(ToolPath::Arc({{0, 0}, -1, 0, 1}).status().message()),
              HasSubstr("radius_mm"));
  EXPECT_THAT(std::string(ToolPath::Circle({0, 0}, 1, 0, 0).status().message()),
              HasSubstr("turns"));
  EXPECT_THAT(
      std::string(
          ToolPath::Waypoints({{0, 0}, {1, 0}, {0, 0}}, 1).status().message()),
      HasSubstr("reverses at waypoints[1]"));
  EXPECT_THAT(
      std::string(ToolPath::Waypoints({{0, 0}, {0, 0}}, 1).status().message()),
      HasSubstr("waypoints[1] repeats"));
  EXPECT_THAT(std::string(ToolPath::Waypoints({{0, 0}}, 1).status().message()),
              HasSubstr("at least two"));
  EXPECT_THAT(
      std::string(ToolPath::Waypoints({{0, 0}, {1, 0}}, -1).status().message()),
      HasSubstr("blend_mm"));
}

}  // namespace
}  // namespace d2delta::core

namespace d2delta::core {
namespace {

// A right-angle corner rounded with blend 2 mm, worked by hand: the lines
// end 2 mm before the corner, the blend radius is 2 / tan(45 deg) = 2 mm
// and its arc pi mm long; the corner's arc length is the arc's middle,
// 2 (sqrt 2 - 1) mm from the corner.
TEST(ToolPathVertexTest, WaypointArcLengthsByHand) {
  const ToolPath p =
      ToolPath::Waypoints({{0, 0}, {10, 0}, {10, 10}}, 2.0).value();
  const std::vector<double>& v = p.vertex_arc_lengths_mm();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0], 0.0);
  EXPECT_NEAR(v[1], 8.0 + M_PI / 2, 1e-12);
  EXPECT_NEAR(v[2], 8.0 + M_PI + 8.0, 1e-12);
  EXPECT_NEAR(v[2], p.length_mm(), 1e-12);
  const ToolPoint mid = p.At(v[1]).position;
  EXPECT_NEAR(Norm(mid - ToolPoint{10, 0}), 2.0 * (std::sqrt(2.0) - 1.0),
              1e-12);
  // Sharp corners: the corner itself.
  const ToolPath sharp =
      ToolPath::Waypoints({{0, 0}, {3, 4}, {3, 10}}, 0.0).value();
  EXPECT_NEAR(sharp.vertex_arc_lengths_mm()[1], 5.0, 1e-12);
  EXPECT_NEAR(sharp.vertex_arc_lengths_mm()[2], 11.0, 1e-12);
  const ToolPath line = ToolPath::Line({0, 0}, {0, -7}).value();
  EXPECT_EQ(line.vertex_arc_lengths_mm(), (std::vector<double>{0.0, 7.0}));
}

}  // namespace
}  // namespace d2delta::core
