#include "d2delta/core/workspace_boundary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "d2delta/core/kinematics.h"
#include "d2delta/core/workspace.h"
#include "d2delta/util/error_info.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using testing::PaperGeometry;

bool Reachable(const RobotGeometry& g, ToolPoint p,
               const SingularityMargins& m = {}) {
  return CheckReachability(g, p, m).value().reachable;
}

double DistanceToSegment(ToolPoint p, ToolPoint a, ToolPoint b) {
  const Point2Mm ab = b - a;
  const double len2 = Dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(Dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  return Norm(p - (a + t * ab));
}

double DistanceToPolygon(ToolPoint p, const Polygon& poly) {
  double best = INFINITY;
  const size_t n = poly.vertices.size();
  for (size_t i = 0; i < n; ++i) {
    best = std::fmin(best, DistanceToSegment(p, poly.vertices[i],
                                             poly.vertices[(i + 1) % n]));
  }
  return best;
}

// Away from the boundary (more than `band` mm), "inside the polygon" and
// "reachable" must agree everywhere on a grid.
void ExpectPolygonMatchesReachability(const RobotGeometry& g,
                                      const WorkspaceBoundary& b,
                                      const SingularityMargins& margins,
                                      double step, double band) {
  const RectangleMm box = b.bounding_box;
  int checked = 0;
  for (double x = box.x_min_mm - 3; x <= box.x_max_mm + 3; x += step) {
    for (double y = box.y_min_mm - 3; y <= box.y_max_mm + 3; y += step) {
      const ToolPoint p = {x, y};
      if (DistanceToPolygon(p, b.outer) < band) continue;
      ++checked;
      ASSERT_EQ(b.outer.Contains(p), Reachable(g, p, margins))
          << "at (" << x << ", " << y << ")";
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(WorkspaceBoundaryTest, PaperWorkspaceMatchesReachabilityAndPaperNotes) {
  const RobotGeometry g = PaperGeometry();
  const WorkspaceBoundary b = TraceWorkspaceBoundary(g, {}).value();
  EXPECT_TRUE(b.holes.empty());
  EXPECT_EQ(b.disconnected_regions, 0);
  EXPECT_GT(b.outer.SignedArea(), 0.0);  // counter-clockwise
  // paper-notes: x in [-132.7, 132.7], y in [-208.9, -90.3].
  EXPECT_NEAR(b.bounding_box.x_min_mm, -132.7, 0.05);
  EXPECT_NEAR(b.bounding_box.x_max_mm, 132.7, 0.05);
  EXPECT_NEAR(b.bounding_box.y_min_mm, -208.9, 0.05);
  EXPECT_NEAR(b.bounding_box.y_max_mm, -90.3, 0.05);
  ExpectPolygonMatchesReachability(g, b, {}, 1.0, 0.2);
}

TEST(WorkspaceBoundaryTest, CornerExtremesAreVertices) {
  const RobotGeometry g = PaperGeometry();
  const WorkspaceBoundary b = TraceWorkspaceBoundary(g, {}).value();
  for (const CornerExtreme& c : CornerExtremes(g)) {
    double best = INFINITY;
    for (const ToolPoint& v : b.outer.vertices) {
      best = std::fmin(best, Norm(v - c.tool));
    }
    EXPECT_LT(best, 1e-9) << c.name;
  }
}

TEST(WorkspaceBoundaryTest, VertexSpacingFollowsTheOption) {
  const RobotGeometry g = PaperGeometry();
  BoundaryOptions fine;
  fine.vertex_spacing_mm = 0.5;
  const WorkspaceBoundary b = TraceWorkspaceBoundary(g, fine).value();
  double longest = 0.0;
  const auto& v = b.outer.vertices;
  for (size_t i = 0; i < v.size(); ++i) {
    longest = std::fmax(longest, Norm(v[(i + 1) % v.size()] - v[i]));
  }
  EXPECT_LE(longest, 0.5 * 1.5);
}

TEST(WorkspaceBoundaryTest, AreaAgreesWithAFineReachabilityIntegral) {
  const RobotGeometry g = PaperGeometry();
  BoundaryOptions fine;
  fine.vertex_spacing_mm = 0.25;
  const WorkspaceBoundary b = TraceWorkspaceBoundary(g, fine).value();
  const double cell = 0.25;
  long inside = 0;
  for (double x = -140 + cell / 2; x < 140; x += cell) {
    for (double y = -215 + cell / 2; y < -85; y += cell) {
      inside += Reachable(g, {x, y}) ? 1 : 0;
    }
  }
  const double integral = static_cast<double>(inside) * cell * cell;
  EXPECT_NEAR(b.area_mm2, integral, 0.002 * integral);
}

// Wider limits let the arms pass the stretched position: the Type-1 margin
// then bounds the workspace, and the traced polygon must follow it.
TEST(WorkspaceBoundaryTest, Type1CurvesBindWithWiderLimits) {
  GeometrySpec spec;
  spec.limits = {-2.4, 0.785, -0.785, 2.4};
  const RobotGeometry g = RobotGeometry::Create(spec).value();
  const SingularityMargins margins;
  const WorkspaceBoundary b = TraceWorkspaceBoundary(g, {}).value();
  int on_type1 = 0;
  for (const ToolPoint& v : b.outer.vertices) {
    const Reachability r = CheckReachability(g, v, margins).value();
    if (r.has_solution &&
        std::fabs(r.singularity.type1_rad() - margins.type1_rad) < 1e-6) {
      ++on_type1;
    }
  }
  EXPECT_GT(on_type1, 20);
  ExpectPolygonMatchesReachability(g, b, margins, 1.0, 0.2);
}

TEST(WorkspaceBoundaryTest, RejectsBadOptions) {
  BoundaryOptions bad;
  bad.vertex_spacing_mm = -1;
  EXPECT_EQ(TraceWorkspaceBoundary(PaperGeometry(), bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(InscribedRectangleTest, IsInsideMaximalAndNearTheBruteForceOptimum) {
  const RobotGeometry g = PaperGeometry();
  const WorkspaceBoundary b = TraceWorkspaceBoundary(g, {}).value();
  const RectangleMm r = LargestInscribedRectangle(g, b, {}).value();
  // Inside: dense samples of the edges and the interior are reachable.
  for (double t = 0; t <= 1.0; t += 0.0005) {
    const double x = r.x_min_mm + t * r.width_mm();
    const double y = r.y_min_mm + t * r.height_mm();
    ASSERT_TRUE(Reachable(g, {x, r.y_min_mm}));
    ASSERT_TRUE(Reachable(g, {x, r.y_max_mm}));
    ASSERT_TRUE(Reachable(g, {r.x_min_mm, y}));
    ASSERT_TRUE(Reachable(g, {r.x_max_mm, y}));
  }
  // Maximal: each side pushed out by 0.01 mm meets an unreachable point.
  for (int side = 0; side < 4; ++side) {
    bool blocked = false;
    for (double t = 0; t <= 1.0 && !blocked; t += 0.0002) {
      ToolPoint p;
      if (side == 0) p = {r.x_min_mm - 0.01, r.y_min_mm + t * r.height_mm()};
      if (side == 1) p = {r.x_max_mm + 0.01, r.y_min_mm + t * r.height_mm()};
      if (side == 2) p = {r.x_min_mm + t * r.width_mm(), r.y_min_mm - 0.01};
      if (side == 3) p = {r.x_min_mm + t * r.width_mm(), r.y_max_mm + 0.01};
      blocked = !Reachable(g, p);
    }
    EXPECT_TRUE(blocked) << "side " << side << " could grow";
  }
  // Brute force from reachability alone: the workspace is symmetric about
  // x = 0, so the best rectangle is too. For each row y, w(y) is the half
  // width of the reachable run through x = 0; the best rectangle over rows
  // [i, j] has half width min w.
  std::vector<double> w;
  const double dy = 0.25;
  const double y0 = -208.75;
  for (double y = y0; y <= -90.5; y += dy) {
    double lo = 0.0, hi = 140.0;
    if (!Reachable(g, {0.0, y})) {
      w.push_back(0.0);
      continue;
    }
    while (hi - lo > 1e-3) {
      const double mid = 0.5 * (lo + hi);
      bool ok = true;
      for (double x = 0; x <= mid && ok; x += 0.25) ok = Reachable(g, {x, y});
      (ok && Reachable(g, {mid, y}) ? lo : hi) = mid;
    }
    w.push_back(lo);
  }
  double best = 0.0;
  for (size_t i = 0; i < w.size(); ++i) {
    double m = INFINITY;
    for (size_t j = i; j < w.size(); ++j) {
      m = std::fmin(m, w[j]);
      best = std::fmax(best, 2.0 * m * static_cast<double>(j - i) * dy);
    }
  }
  EXPECT_GE(r.area_mm2(), 0.99 * best);
  EXPECT_LE(r.area_mm2(), 1.01 * best + 1.0);
}

// Margins of 1.2 rad on both singularity types exclude every pose of the
// paper's robot (the Type-2 angle of its whole workspace stays below that):
// the caller asked for too much, so OUT_OF_RANGE naming the margins, not a
// missing resource.
TEST(WorkspaceBoundaryTest, MarginsThatLeaveNoWorkspaceAreOutOfRange) {
  BoundaryOptions options;
  options.margins.type1_rad = 1.2;
  options.margins.type2_rad = 1.2;
  absl::StatusOr<WorkspaceBoundary> b =
      TraceWorkspaceBoundary(PaperGeometry(), options);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_EQ(util::ErrorReason(b.status()), util::kReasonSingularity);
  EXPECT_EQ(util::ErrorField(b.status()), "margins");
  EXPECT_THAT(std::string(b.status().message()),
              ::testing::HasSubstr("type2_rad = 1.2"));
}

}  // namespace
}  // namespace d2delta::core
