// LargestInscribedRectangle: raster search, then certified growth.

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/core/path_check.h"
#include "d2delta/core/workspace_boundary.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

bool InWorkspacePolygon(const WorkspaceBoundary& b, ToolPoint p) {
  if (!b.outer.Contains(p)) return false;
  for (const Polygon& hole : b.holes) {
    if (hole.Contains(p)) return false;
  }
  return true;
}

// Certified: every edge passes CheckSegment and no hole lies inside. With
// the boundary inside the workspace and no hole enclosed, so is the interior.
bool Certified(const RobotGeometry& g, const WorkspaceBoundary& b,
               const PathCheckOptions& options, const RectangleMm& r) {
  if (!(r.width_mm() > 0.0) || !(r.height_mm() > 0.0)) return false;
  const ToolPoint corners[4] = {{r.x_min_mm, r.y_min_mm},
                                {r.x_max_mm, r.y_min_mm},
                                {r.x_max_mm, r.y_max_mm},
                                {r.x_min_mm, r.y_max_mm}};
  for (int k = 0; k < 4; ++k) {
    absl::StatusOr<PathCheckResult> edge =
        CheckSegment(g, {corners[k], corners[(k + 1) % 4]}, options);
    if (!edge.ok() || !edge->inside) return false;
  }
  for (const Polygon& hole : b.holes) {
    for (const ToolPoint& v : hole.vertices) {
      if (v.x_mm >= r.x_min_mm && v.x_mm <= r.x_max_mm &&
          v.y_mm >= r.y_min_mm && v.y_mm <= r.y_max_mm) {
        return false;
      }
    }
  }
  return true;
}

// Largest all-true rectangle in a row-major boolean matrix (histogram method),
// as [col0, col1) x [row0, row1).
struct CellRect {
  int col0 = 0, col1 = 0, row0 = 0, row1 = 0;
  long Area() const { return static_cast<long>(col1 - col0) * (row1 - row0); }
};

CellRect LargestTrueRectangle(const std::vector<bool>& inside, int cols,
                              int rows) {
  std::vector<int> height(cols, 0);
  CellRect best;
  std::vector<int> stack;
  for (int row = 0; row < rows; ++row) {
    for (int c = 0; c < cols; ++c) {
      height[c] =
          inside[static_cast<size_t>(row) * cols + c] ? height[c] + 1 : 0;
    }
    stack.clear();
    for (int c = 0; c <= cols; ++c) {
      const int h = c < cols ? height[c] : 0;
      while (!stack.empty() && height[stack.back()] >= h) {
        const int top = stack.back();
        stack.pop_back();
        const int left = stack.empty() ? 0 : stack.back() + 1;
        const CellRect cand{left, c, row - height[top] + 1, row + 1};
        if (height[top] > 0 && cand.Area() > best.Area()) best = cand;
      }
      stack.push_back(c);
    }
  }
  return best;
}

}  // namespace

absl::StatusOr<RectangleMm> LargestInscribedRectangle(
    const RobotGeometry& g, const WorkspaceBoundary& boundary,
    const BoundaryOptions& options, double cell_mm) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (!(cell_mm > 0.0) || !std::isfinite(cell_mm)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cell_mm = ", Num(cell_mm), " must be finite and > 0"));
  }
  const RectangleMm box = boundary.bounding_box;
  const int cols = static_cast<int>(std::ceil(box.width_mm() / cell_mm));
  const int rows = static_cast<int>(std::ceil(box.height_mm() / cell_mm));
  if (cols <= 0 || rows <= 0 || static_cast<double>(cols) * rows > 4e6) {
    return absl::InvalidArgumentError(
        absl::StrCat("cell_mm = ", Num(cell_mm), " gives ", cols, " x ", rows,
                     " raster cells; choose a cell between the box size and ",
                     Num(std::sqrt(box.area_mm2() / 4e6)), " mm"));
  }
  // A raster cell counts when its corners and centre are inside the polygon.
  std::vector<bool> corner_in(static_cast<size_t>(cols + 1) * (rows + 1));
  for (int r = 0; r <= rows; ++r) {
    for (int c = 0; c <= cols; ++c) {
      corner_in[static_cast<size_t>(r) * (cols + 1) + c] = InWorkspacePolygon(
          boundary, {box.x_min_mm + c * cell_mm, box.y_min_mm + r * cell_mm});
    }
  }
  std::vector<bool> inside(static_cast<size_t>(cols) * rows);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      auto at = [&](int rr, int cc) {
        return corner_in[static_cast<size_t>(rr) * (cols + 1) + cc];
      };
      inside[static_cast<size_t>(r) * cols + c] =
          at(r, c) && at(r, c + 1) && at(r + 1, c) && at(r + 1, c + 1) &&
          InWorkspacePolygon(boundary, {box.x_min_mm + (c + 0.5) * cell_mm,
                                        box.y_min_mm + (r + 0.5) * cell_mm});
    }
  }
  const CellRect cells = LargestTrueRectangle(inside, cols, rows);
  if (cells.Area() == 0) {
    return absl::NotFoundError(absl::StrCat(
        "no rectangle of one ", Num(cell_mm), " mm cell fits the workspace"));
  }
  RectangleMm rect{
      box.x_min_mm + cells.col0 * cell_mm, box.x_min_mm + cells.col1 * cell_mm,
      box.y_min_mm + cells.row0 * cell_mm, box.y_min_mm + cells.row1 * cell_mm};

  PathCheckOptions check;
  check.margins = options.apply_singularity_margins ? options.margins
                                                    : SingularityMargins{0, 0};
  // The polygon's chords may cut a concave part of the true boundary: shrink
  // until the edges certify.
  int shrinks = 0;
  for (; !Certified(g, boundary, check, rect); ++shrinks) {
    if (shrinks == 20 || rect.width_mm() <= 2 * cell_mm ||
        rect.height_mm() <= 2 * cell_mm) {
      return absl::NotFoundError(
          "no certified rectangle found near the raster optimum");
    }
    rect = {rect.x_min_mm + cell_mm, rect.x_max_mm - cell_mm,
            rect.y_min_mm + cell_mm, rect.y_max_mm - cell_mm};
  }
  // Grow each side as far as it stays certified (bisection to 1 um).
  for (int round = 0; round < 2; ++round) {
    for (int side = 0; side < 4; ++side) {
      double lo = 0.0, hi = (shrinks + 2) * cell_mm;
      auto grown = [&](double t) {
        RectangleMm r = rect;
        if (side == 0) r.x_min_mm -= t;
        if (side == 1) r.x_max_mm += t;
        if (side == 2) r.y_min_mm -= t;
        if (side == 3) r.y_max_mm += t;
        return r;
      };
      while (hi - lo > 1e-3) {
        const double mid = 0.5 * (lo + hi);
        if (Certified(g, boundary, check, grown(mid))) {
          lo = mid;
        } else {
          hi = mid;
        }
      }
      rect = grown(lo);
    }
  }
  return rect;
}

}  // namespace d2delta::core
