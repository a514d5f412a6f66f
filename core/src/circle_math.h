#ifndef D2DELTA_CORE_SRC_CIRCLE_MATH_H_
#define D2DELTA_CORE_SRC_CIRCLE_MATH_H_

// Internal: the one geometric primitive both FK and IK are built on.

#include <cmath>

#include "angles.h"
#include "d2delta/core/types.h"

namespace d2delta::core::internal {

/// Relative distance within which two circles still count as tangent.
inline constexpr double kTangencyRelative = 1e-12;

/// Both intersections of circle(c0, r0) with circle(c1, r1), as the chord's
/// midpoint plus or minus a perpendicular offset.
struct CircleIntersection {
  /// True when the circles meet (tangent counts).
  bool meets = false;
  /// When they do not meet: by how many mm the centre distance exceeds
  /// r0 + r1 (`too_far_mm` > 0) or falls short of |r0 - r1| (`too_close_mm`
  /// >= 0; zero with coincident centres). Zero otherwise.
  double too_far_mm = 0.0;
  double too_close_mm = 0.0;
  double distance_mm = 0.0;
  Point2Mm chord_mid;   ///< Foot of the chord on the centre line.
  Point2Mm half_chord;  ///< Offset to the +1 side intersection.

  /// The intersection p with sign(cross(c1 - c0, p - c0)) == side (+1/-1).
  Point2Mm Point(int side) const {
    return {chord_mid.x_mm + side * half_chord.x_mm,
            chord_mid.y_mm + side * half_chord.y_mm};
  }
};

/// Intersects two circles with the chord form: a = (r0^2 - r1^2 + d^2) / (2d)
/// along the centre line, h = sqrt((r0 - a)(r0 + a)) across it (the factored
/// form keeps precision when the circles are nearly tangent). No acos/asin.
inline CircleIntersection IntersectCircles(Point2Mm c0, double r0, Point2Mm c1,
                                           double r1) {
  CircleIntersection out;
  const double dx = c1.x_mm - c0.x_mm;
  const double dy = c1.y_mm - c0.y_mm;
  // sqrt of the sum of squares rather than hypot: several times faster, and
  // robot-frame coordinates are far from overflowing a double.
  const double dist = std::sqrt(dx * dx + dy * dy);
  out.distance_mm = dist;
  // Tangency within rounding (a point on the workspace boundary computed by
  // FK, say) counts as meeting: h is then clamped to 0 below.
  const double slack = kTangencyRelative * (r0 + r1);
  if (dist > r0 + r1 + slack) {
    out.too_far_mm = dist - (r0 + r1);
    return out;
  }
  if (dist < std::fabs(r0 - r1) - slack || dist == 0.0) {
    out.too_close_mm = std::fabs(r0 - r1) - dist;
    return out;
  }
  const double a = ((r0 - r1) * (r0 + r1) + dist * dist) / (2.0 * dist);
  const double h2 = (r0 - a) * (r0 + a);
  const double h = h2 > 0.0 ? std::sqrt(h2) : 0.0;
  const double ux = dx / dist;
  const double uy = dy / dist;
  out.chord_mid = {c0.x_mm + a * ux, c0.y_mm + a * uy};
  // perp(u) = (-uy, ux) lies on the +1 side: cross(u, perp(u)) = 1.
  out.half_chord = {-h * uy, h * ux};
  out.meets = true;
  return out;
}

/// Wraps `angle` into [mid - pi, mid + pi).
inline double WrapAround(double angle, double mid) {
  if (angle >= mid - M_PI && angle < mid + M_PI) return angle;  // usual case
  double t = angle - mid + M_PI;
  t -= kTwoPi * std::floor(t / kTwoPi);
  return mid - M_PI + t;
}

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_CIRCLE_MATH_H_
