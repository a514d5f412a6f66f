#ifndef D2DELTA_CORE_FRAMES_H_
#define D2DELTA_CORE_FRAMES_H_

/// @file
/// Work frames and the tool offset: the cell's own coordinates. A work frame
/// is a 2-D placement in the robot frame (its origin and the rotation of its
/// x axis, counter-clockwise positive). The tool offset is the tool centre
/// point (TCP) relative to the tool point o: the end-effector bar only
/// translates, so it is one constant vector in the robot frame. Cartesian
/// motion targets are TCP positions in some frame; the planner moves o, so
///   o_robot = frame.ToRobot(tcp_in_frame) - tool_offset.
/// docs/operating.md.

#include <string>

#include "absl/status/status.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

/// A frame's placement in the robot frame: p_robot = origin + R(rotation)
/// p_frame.
struct WorkFrame {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double rotation_rad = 0.0;  ///< Of the frame's x axis from the robot's +x.

  /// A point given in this frame, in the robot frame.
  Point2Mm ToRobot(Point2Mm p_frame) const;
  /// A robot-frame point in this frame (the inverse of ToRobot).
  Point2Mm FromRobot(Point2Mm p_robot) const;
  /// Vectors (velocities, offsets) only rotate.
  Point2Mm VectorToRobot(Point2Mm v_frame) const;
  Point2Mm VectorFromRobot(Point2Mm v_robot) const;

  /// `field` names the frame in messages ("frame.rotation_rad = nan must be
  /// finite"). @return INVALID_ARGUMENT for a non-finite value or a
  /// rotation outside [-2 pi, 2 pi].
  absl::Status Validate(const std::string& field) const;
};

/// The TCP relative to o, robot frame, mm.
struct ToolOffset {
  double x_mm = 0.0;
  double y_mm = 0.0;

  Point2Mm vector() const { return {x_mm, y_mm}; }
  /// @return INVALID_ARGUMENT for a non-finite value or a length above
  ///   1000 mm (a typo, not a tool).
  absl::Status Validate(const std::string& field) const;
};

/// The point o the planner moves for a TCP target given in `frame`.
inline ToolPoint ToolPointForTcp(const WorkFrame& frame, const ToolOffset& tool,
                                 Point2Mm tcp_frame) {
  return frame.ToRobot(tcp_frame) - tool.vector();
}

/// The TCP of tool point o, in `frame`.
inline Point2Mm TcpInFrame(const WorkFrame& frame, const ToolOffset& tool,
                           ToolPoint o) {
  return frame.FromRobot(o + tool.vector());
}

/// Whether `name` may name a taught point or a work frame: 1 to 63
/// characters, lowercase letters, digits, '-' and '_', starting with a
/// letter. @return INVALID_ARGUMENT naming `field`, the value and the rule.
absl::Status ValidateCellName(const std::string& field,
                              const std::string& name);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_FRAMES_H_
