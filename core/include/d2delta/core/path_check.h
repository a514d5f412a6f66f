#ifndef D2DELTA_CORE_PATH_CHECK_H_
#define D2DELTA_CORE_PATH_CHECK_H_

/// @file
/// Certified checks that a straight segment or a circular arc of the tool
/// point stays inside the joint-limited workspace, keeps the singularity
/// margins and never changes assembly or working mode.
///
/// The answer is guaranteed, not sampled: every constraint g_k (reach annuli
/// with the Type-1 margin, joint limits, Type-2 margin and assembly mode) has
/// a provable Lipschitz bound Lambda_k along a unit-speed path on any stretch
/// where the reach annuli hold (derivation in docs/kinematics.md). A stretch
/// [a, b] is certified when (g_k(a) + g_k(b) - Lambda_k (b - a)) / 2 >= 0 for
/// every k, which bounds g_k from below on the whole stretch; otherwise it is
/// halved. A sample with g_k < 0 is a proven violation. A stretch that can
/// neither be certified nor refuted at `min_step_mm` is reported as a
/// violation too ("cannot certify"): the check errs on the safe side.
///
/// Edges the start is on (d2delta/core/edges.h): a constraint whose margin at
/// the start is below its at-edge zone (and at most its hold margin beyond
/// the edge) is certified against a floor the path
/// tolerance beyond the edge (or beyond the start, if that is outside), and
/// the path may not end further out than it started: leaving an edge inward
/// is always certified, however close the start is. A path that runs further
/// out from such an edge is refused, and the result names the edge and the
/// inward direction. An edge the end is on (0 <= margin < zone) gets the
/// path tolerance too, so a path to a point exactly on an edge is provable.

#include <functional>
#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// A straight segment of the tool point.
struct LineSegment {
  ToolPoint start;
  ToolPoint end;
};

/// A circular arc of the tool point: centre, radius, start angle (from +x,
/// counter-clockwise positive) and signed sweep (positive counter-clockwise;
/// +-2 pi * turns for full circles).
struct CircularArc {
  ToolPoint center;
  double radius_mm = 0.0;
  double start_angle_rad = 0.0;
  double sweep_rad = 0.0;

  ToolPoint PointAt(double angle_rad) const;
  double length_mm() const;
};

struct PathCheckOptions {
  SingularityMargins margins;
  /// Shortest stretch that is still split; below it "cannot certify".
  double min_step_mm = 1e-6;
  /// Upper bound on constraint evaluations (a guard, never hit in practice:
  /// a 300 mm segment through the default workspace needs a few hundred).
  int max_evaluations = 2'000'000;

  /// @return INVALID_ARGUMENT naming the field when a value is out of range.
  absl::Status Validate() const;
};

/// What a check found.
struct PathCheckResult {
  /// True when the whole path is certified inside.
  bool inside = false;
  /// When not inside: arc length from the start (mm) and point of the first
  /// violation found (the earliest within min_step_mm), the constraint, and by
  /// how much (in `violation_unit`, "mm" or "rad"; 0 for "cannot certify").
  double violation_s_mm = 0.0;
  ToolPoint violation_point;
  std::string violated_constraint;
  double violation_amount = 0.0;
  std::string violation_unit;
  /// Plain-words summary ("segment leaves the workspace at s = 50.2 mm ...").
  std::string message;
  /// When not inside because the path runs further out from an edge its
  /// start is on: true, the start's margin to that edge (violation_unit;
  /// negative beyond it), the unit vector that moves straight inward from it
  /// (robot frame), and the sentence that says so (the start of `message`).
  bool starts_at_edge = false;
  double start_clearance = 0.0;
  Point2Mm inward_direction;
  std::string edge_message;
  /// Work done: constraint evaluations and certified stretches.
  int evaluations = 0;
  int certified_stretches = 0;
};

/// A unit-speed path: point at arc length s in [0, length_mm], with
/// |d point / d s| <= 1.
struct UnitSpeedPath {
  double length_mm = 0.0;
  std::function<ToolPoint(double s_mm)> point_at;
};

/// Certifies a segment. @return INVALID_ARGUMENT for non-finite input or
/// invalid options; the result otherwise.
absl::StatusOr<PathCheckResult> CheckSegment(const RobotGeometry& geometry,
                                             const LineSegment& segment,
                                             const PathCheckOptions& options);

/// Certifies an arc. @return INVALID_ARGUMENT for non-finite input, radius
/// <= 0 or invalid options; the result otherwise.
absl::StatusOr<PathCheckResult> CheckArc(const RobotGeometry& geometry,
                                         const CircularArc& arc,
                                         const PathCheckOptions& options);

/// Certifies any unit-speed path (lines, arcs, blends of the planner).
/// @pre path.point_at is set and |d point/d s| <= 1, else the answer is void.
absl::StatusOr<PathCheckResult> CheckPath(const RobotGeometry& geometry,
                                          const UnitSpeedPath& path,
                                          const PathCheckOptions& options);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_PATH_CHECK_H_
