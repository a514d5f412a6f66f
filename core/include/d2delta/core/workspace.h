#ifndef D2DELTA_CORE_WORKSPACE_H_
#define D2DELTA_CORE_WORKSPACE_H_

/// @file
/// Point queries on the joint-limited workspace: reachability with the
/// reason, the four corner extremes and a sampled grid of cells.
/// The boundary polygon and the inscribed rectangle are in
/// workspace_boundary.h; segment and arc certification in path_check.h.

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// Why a point is not usable, in the order the checks run.
enum class ReachFailure {
  kNone,              ///< Reachable.
  kLeftBeyondReach,   ///< |E - A| > L1 + L2.
  kLeftTooClose,      ///< |E - A| < |L1 - L2|.
  kRightBeyondReach,  ///< |D - B| > L4 + L3.
  kRightTooClose,     ///< |D - B| < |L4 - L3|.
  kJointLimit,        ///< The configured working mode's solution is beyond
                      ///< a joint limit.
  kAssemblyMode,      ///< Only reachable in the other assembly mode.
  kType1Margin,       ///< Within the Type-1 margin.
  kType2Margin,       ///< Within the Type-2 margin.
};
const char* ToString(ReachFailure f);

/// The answer to "can the robot, in its configured modes, go there?".
struct Reachability {
  bool reachable = false;
  ReachFailure failure = ReachFailure::kNone;
  /// By how much the failing rule is broken, in `excess_unit` ("mm" for
  /// reach, "rad" for limits and margins).
  double excess = 0.0;
  std::string excess_unit;
  /// Plain words: "theta1_rad = 0.9 exceeds upper limit 0.785398 by 0.1146".
  std::string message;
  /// When both arms reach: the configured working mode's solution and its
  /// singularity measures (also for a failure by limit, mode or margin).
  bool has_solution = false;
  JointAngles joints;
  SingularityMeasures singularity;
};

/// Reachability of `tool` with `margins`. @return INVALID_ARGUMENT for
/// non-finite input or invalid margins.
absl::StatusOr<Reachability> CheckReachability(
    const RobotGeometry& geometry, ToolPoint tool,
    const SingularityMargins& margins);

/// One corner of the joint-limit box and where it puts the tool.
struct CornerExtreme {
  std::string name;  ///< "A", "B", "C", "D" as in the paper's Fig. 14.
  std::string description;
  JointAngles joints;
  bool assembles = false;  ///< FK exists in the configured assembly mode.
  ToolPoint tool;
};

/// The four corners of the joint-limit box, in the paper's order:
/// A (theta1 max, theta4 max: both clockwise), B (both counter-clockwise),
/// C (theta1 max, theta4 min), D (theta1 min, theta4 max: both arms down
/// with the paper's limits).
std::array<CornerExtreme, 4> CornerExtremes(const RobotGeometry& geometry);

/// Axis-aligned rectangle (mm), also used as a bounding box.
struct RectangleMm {
  double x_min_mm = 0.0, x_max_mm = 0.0, y_min_mm = 0.0, y_max_mm = 0.0;
  double width_mm() const { return x_max_mm - x_min_mm; }
  double height_mm() const { return y_max_mm - y_min_mm; }
  double area_mm2() const { return width_mm() * height_mm(); }
};

/// One cell of a sampled grid, evaluated at its centre.
struct GridCell {
  ToolPoint center;
  bool reachable = false;
  ReachFailure failure = ReachFailure::kNone;
  /// Tool-Jacobian condition number, +inf where no solution exists.
  double condition_number = 0.0;
  double type1_rad = 0.0;
  double type2_rad = 0.0;
};

/// A grid of cells over a region, row-major from (x_min, y_min).
struct WorkspaceGrid {
  RectangleMm region;
  double cell_mm = 0.0;
  int columns = 0;
  int rows = 0;
  std::vector<GridCell> cells;  ///< cells[row * columns + column]
  int reachable_cells = 0;
};

/// Samples `region` with square cells of side `cell_mm` (the last row and
/// column may stick out of the region). At most `max_cells` cells.
/// @return INVALID_ARGUMENT for an empty/non-finite region, cell_mm <= 0, or
///   more than max_cells cells (the message says how many were asked).
absl::StatusOr<WorkspaceGrid> SampleWorkspaceGrid(
    const RobotGeometry& geometry, const RectangleMm& region, double cell_mm,
    const SingularityMargins& margins, int max_cells = 1'000'000);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_WORKSPACE_H_
