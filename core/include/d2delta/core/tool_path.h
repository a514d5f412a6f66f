#ifndef D2DELTA_CORE_TOOL_PATH_H_
#define D2DELTA_CORE_TOOL_PATH_H_

/// @file
/// Geometric paths of the tool point, parameterised by arc length s (mm):
/// lines, circular arcs, full circles, and waypoint polylines whose corners
/// are rounded by tangent arcs. Each answers position, unit tangent and
/// signed curvature at s; time parameterisation comes on top (issue 4).

#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/path_check.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// The path at one arc length.
struct PathPoint {
  ToolPoint position;
  Point2Mm tangent;         ///< Unit vector along the motion.
  double curvature_per_mm;  ///< Signed: positive turning left (CCW).
};

class ToolPath {
 public:
  /// A straight segment. @return INVALID_ARGUMENT for non-finite or equal
  /// end points.
  static absl::StatusOr<ToolPath> Line(ToolPoint start, ToolPoint end);
  /// An arc (CircularArc's conventions: start angle from +x, signed sweep).
  /// @return INVALID_ARGUMENT for radius <= 0, zero sweep or non-finite input.
  static absl::StatusOr<ToolPath> Arc(const CircularArc& arc);
  /// A full circle, `turns` times (negative: clockwise).
  static absl::StatusOr<ToolPath> Circle(ToolPoint center, double radius_mm,
                                         double start_angle_rad, double turns);
  /// Straight lines through `waypoints`, each inner corner rounded by the
  /// tangent arc that leaves each line `blend_mm` before the corner (clamped
  /// to half of the shorter neighbouring segment; 0 keeps a sharp corner,
  /// which a motion must stop at). @return INVALID_ARGUMENT for fewer than
  /// two points, repeated points, a full reversal at a corner, a negative or
  /// non-finite blend; the message names the waypoint.
  static absl::StatusOr<ToolPath> Waypoints(
      const std::vector<ToolPoint>& waypoints, double blend_mm);

  double length_mm() const { return length_mm_; }
  /// Arc length at each waypoint of a Waypoints path, the first (0) and the
  /// last (the length) included; at a rounded corner the middle of its blend
  /// arc (the path's nearest point to the corner). Other paths: start, end.
  const std::vector<double>& vertex_arc_lengths_mm() const {
    return vertex_s_mm_;
  }
  /// The path at arc length s (clamped to [0, length]).
  PathPoint At(double s_mm) const;
  /// Arc lengths where the curvature jumps (piece boundaries), ascending,
  /// without 0 and the length.
  std::vector<double> Breakpoints() const;
  /// For CheckPath: the certified workspace check of the whole path.
  UnitSpeedPath AsUnitSpeedPath() const;

 private:
  struct Piece {
    bool is_arc = false;
    ToolPoint start;         // lines
    Point2Mm direction;      // lines: unit
    ToolPoint center;        // arcs
    double radius_mm = 0.0;  // arcs
    double start_angle_rad = 0.0;
    double sign = 1.0;  // arcs: +1 CCW
    double length_mm = 0.0;
    double s0_mm = 0.0;  // arc length at the piece's start
  };
  void Add(Piece piece);

  std::vector<Piece> pieces_;
  std::vector<double> vertex_s_mm_;
  double length_mm_ = 0.0;
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_TOOL_PATH_H_
