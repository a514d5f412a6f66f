#ifndef D2DELTA_CORE_EDGES_H_
#define D2DELTA_CORE_EDGES_H_

/// @file
/// The edges of the usable workspace and how the service treats a robot that
/// stands on one (docs/motion.md "Edges").
///
/// An edge is one of the scalar constraints g_k >= 0 of the workspace: the
/// reach annuli with the Type-1 margin (mm), the joint limits (rad) and the
/// Type-2 margin with the assembly mode (rad). Three distances, per unit,
/// make "on an edge" exact, so that the service's own holds and its path
/// certification never disagree by rounding:
///  - hold margin: where the service brings the robot to rest at an edge by
///    itself (a jog held there, the brake of a jog stopped there, a
///    calibration pose), the rest point is at least this far inside;
///  - at-edge zone (larger): a start closer to an edge than this counts as on
///    it: a path from there is certified against a floor just beyond the
///    edge (the path tolerance), so a path that moves inward is accepted, and
///    one that runs further out is refused with the edge and its inward
///    direction named;
///  - path tolerance (smaller): how far beyond such an edge a path may run,
///    never more than this beyond where it started. A start may lie up to the
///    hold margin beyond an edge (a rest point of such a path) and still be
///    driven back.
/// A path from a start farther inside than the at-edge zone is certified
/// against the edges themselves (g_k >= 0), as before.

#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// The distances above, for edges measured in mm (reach) and in rad (joint
/// limits, Type-2 margin).
inline constexpr double kEdgeHoldMarginMm = 1e-4;
inline constexpr double kEdgeHoldMarginRad = 1e-5;
inline constexpr double kEdgeZoneMm = 1e-3;
inline constexpr double kEdgeZoneRad = 1e-4;
inline constexpr double kEdgePathToleranceMm = 1e-5;
inline constexpr double kEdgePathToleranceRad = 1e-6;

/// The edge a tool point is closest to, relative to each edge's hold margin.
struct NearestEdge {
  /// The edge's name ("theta1 lower limit", "left arm reach (Type-1 margin,
  /// stretched)", "Type-2 margin / assembly mode", ...).
  std::string name;
  /// Its margin g at the point (negative outside), in `unit` ("mm", "rad").
  double clearance = 0.0;
  std::string unit;
  /// Unit vector of the tool's motion that moves straight inward from this
  /// edge (the gradient of its margin), robot frame.
  Point2Mm inward_direction;
  /// True when every edge's margin is at least its hold margin.
  bool holds_margin = false;
};

/// The edge nearest to `tool` (smallest margin / hold margin) for the
/// configured modes and `margins`.
/// @return OUT_OF_RANGE (BEYOND_REACH) when the arms do not reach `tool`;
///   INVALID_ARGUMENT for non-finite input or invalid margins.
absl::StatusOr<NearestEdge> FindNearestEdge(const RobotGeometry& geometry,
                                            const SingularityMargins& margins,
                                            ToolPoint tool);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_EDGES_H_
