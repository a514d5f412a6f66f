#ifndef D2DELTA_CORE_SRC_ARM_MATH_H_
#define D2DELTA_CORE_SRC_ARM_MATH_H_

// Internal: per-arm position math shared by kinematics, workspace and path
// checks. No error strings here: callers that need messages build them.

#include <cmath>

#include "circle_math.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/types.h"

namespace d2delta::core::internal {

// Sign conventions (docs/kinematics.md):
//   F = A + L1 (-cos t1, sin t1),  C = B + L4 (cos t4, -sin t4),
//   F' = F + (L6/2, 0),            C' = C - (L6/2, 0).
inline Point2Mm LeftElbow(const RobotGeometry& g, double theta1_rad) {
  return {-0.5 * g.l5_mm() - g.l1_mm() * std::cos(theta1_rad),
          g.l1_mm() * std::sin(theta1_rad)};
}
inline Point2Mm RightElbow(const RobotGeometry& g, double theta4_rad) {
  return {0.5 * g.l5_mm() + g.l4_mm() * std::cos(theta4_rad),
          -g.l4_mm() * std::sin(theta4_rad)};
}

inline Point2Mm HalfBar(const RobotGeometry& g) {
  return {0.5 * g.l6_mm(), 0.0};
}

/// Both elbow candidates of the left arm (circle about A of radius L1 meets
/// circle about E = o - (L6/2, 0) of radius L2).
inline CircleIntersection LeftArmCircles(const RobotGeometry& g, ToolPoint o) {
  return IntersectCircles(g.a(), g.l1_mm(), o - HalfBar(g), g.l2_mm());
}
/// Both elbow candidates of the right arm (about B and D = o + (L6/2, 0)).
inline CircleIntersection RightArmCircles(const RobotGeometry& g, ToolPoint o) {
  return IntersectCircles(g.b(), g.l4_mm(), o + HalfBar(g), g.l3_mm());
}

/// The elbow's side of the line pivot -> tool joint is minus the mode sign:
/// cross(F - A, E - F) = cross(F - A, E - A) = -cross(E - A, F - A).
inline Point2Mm LeftElbowOf(const CircleIntersection& c, ElbowMode mode) {
  return c.Point(-LeftSign(mode));
}
inline Point2Mm RightElbowOf(const CircleIntersection& c, ElbowMode mode) {
  return c.Point(-RightSign(mode));
}

/// Joint angles (theta_joint, offsets removed, wrapped around each range's
/// centre) of the elbow positions F and C.
inline JointAngles JointsFromElbows(const RobotGeometry& g, Point2Mm f,
                                    Point2Mm c) {
  const Point2Mm a = g.a();
  const Point2Mm b = g.b();
  const double t1 = std::atan2(f.y_mm - a.y_mm, -(f.x_mm - a.x_mm));
  const double t4 = std::atan2(-(c.y_mm - b.y_mm), c.x_mm - b.x_mm);
  const GeometrySpec& s = g.spec();
  return {WrapAround(t1 - s.theta1_offset_rad, g.theta1_mid_rad()),
          WrapAround(t4 - s.theta4_offset_rad, g.theta4_mid_rad())};
}

/// Assembly mode of the pose with elbows f, c and tool point o.
inline AssemblyMode AssemblyOf(const RobotGeometry& g, Point2Mm f, Point2Mm c,
                               ToolPoint o) {
  const Point2Mm f_shift = f + HalfBar(g);
  return Cross((c - HalfBar(g)) - f_shift, o - f_shift) > 0.0
             ? AssemblyMode::kUp
             : AssemblyMode::kDown;
}

/// Joint limits are inclusive up to this many radians (1e-10 mm of tool
/// motion), so that an angle solved back from a point on a limit curve is not
/// rejected for its last bit.
inline constexpr double kLimitToleranceRad = 1e-12;

inline bool WithinLimits(const JointLimits& lim, JointAngles q) {
  constexpr double t = kLimitToleranceRad;
  return q.theta1_rad >= lim.theta1_min_rad - t &&
         q.theta1_rad <= lim.theta1_max_rad + t &&
         q.theta4_rad >= lim.theta4_min_rad - t &&
         q.theta4_rad <= lim.theta4_max_rad + t;
}

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_ARM_MATH_H_
