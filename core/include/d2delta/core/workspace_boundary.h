#ifndef D2DELTA_CORE_WORKSPACE_BOUNDARY_H_
#define D2DELTA_CORE_WORKSPACE_BOUNDARY_H_

/// @file
/// The joint-limited workspace as a polygon, and the largest axis-aligned
/// rectangle inside it.
///
/// In the configured modes, FK is a bijection between the valid joint region
/// Q (inside the limit box, in the configured working mode, away from the
/// singularity margins) and the workspace W, so the boundary of W is the image
/// of the boundary of Q. Q's boundary is traced in joint space by marching
/// squares over a field whose zero set is made of the limit lines, the Type-1
/// curves (where an arm meets the margin of collinearity with its distal
/// link) and the Type-2 curves. Every vertex is refined by bisection onto the
/// exact curve, and where two curves meet inside a cell (a box corner, a limit
/// meeting a Type-1 curve) the exact meeting point is inserted, so the four
/// corner extremes are vertices of the polygon.

#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/workspace.h"

namespace d2delta::core {

struct BoundaryOptions {
  /// Largest distance between consecutive polygon vertices (approximately:
  /// the joint grid step is chosen from the largest Jacobian norm).
  double vertex_spacing_mm = 1.0;
  /// Trace the boundary of the usable workspace (margins applied) rather
  /// than of the mere joint-limited one.
  bool apply_singularity_margins = true;
  SingularityMargins margins;
  /// Joint-grid cells per axis are clamped to [8, max_cells_per_axis].
  int max_cells_per_axis = 2000;

  absl::Status Validate() const;
};

/// A closed polygon (the first vertex is not repeated at the end).
struct Polygon {
  std::vector<ToolPoint> vertices;
  /// Shoelace area: positive when counter-clockwise.
  double SignedArea() const;
  /// Even-odd point-in-polygon test (boundary points may go either way).
  bool Contains(ToolPoint p) const;
};

struct WorkspaceBoundary {
  /// The outer boundary, counter-clockwise.
  Polygon outer;
  /// Holes (regions inside `outer` that are not workspace), clockwise. None
  /// for the paper's geometry.
  std::vector<Polygon> holes;
  double area_mm2 = 0.0;  ///< Outer minus holes.
  /// Further valid regions outside `outer` (a workspace in several pieces;
  /// the robot cannot move between them). Zero for the paper's geometry.
  int disconnected_regions = 0;
  RectangleMm bounding_box;
  /// Joint-grid cells per axis that were used.
  int cells_theta1 = 0;
  int cells_theta4 = 0;
};

/// Traces the workspace boundary. @return INVALID_ARGUMENT for invalid
/// options; OUT_OF_RANGE with reason SINGULARITY and field "margins" if no
/// valid region exists (margins too wide for the geometry).
absl::StatusOr<WorkspaceBoundary> TraceWorkspaceBoundary(
    const RobotGeometry& geometry, const BoundaryOptions& options);

/// Largest axis-aligned rectangle inside the workspace with the margins of
/// `options`: a raster search on the traced polygon (cells of about
/// `cell_mm`) followed by growing each side while the four edges stay
/// certified by CheckSegment. The result is always certified (each edge
/// passes CheckSegment and no hole lies inside); its area is within the
/// raster and bisection resolution of the optimum.
/// @return INVALID_ARGUMENT for cell_mm <= 0; NOT_FOUND if no rectangle of
///   at least one cell fits.
absl::StatusOr<RectangleMm> LargestInscribedRectangle(
    const RobotGeometry& geometry, const WorkspaceBoundary& boundary,
    const BoundaryOptions& options, double cell_mm = 0.5);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_WORKSPACE_BOUNDARY_H_
