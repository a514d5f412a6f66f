#ifndef D2DELTA_CORE_TYPES_H_
#define D2DELTA_CORE_TYPES_H_

/// @file
/// Value types shared by the whole core. Frame and units (docs/kinematics.md):
/// origin at the midpoint of the base bar AB, +x from A toward B, +y up; the
/// workspace lies below the base (y < 0). Millimetres, radians, seconds.

#include <cmath>

namespace d2delta::core {

/// A point or vector in the robot frame, in millimetres. Used for the tool
/// point o and for the mechanism's joints (A, B, F, C, E, D).
struct Point2Mm {
  double x_mm = 0.0;
  double y_mm = 0.0;

  friend Point2Mm operator+(Point2Mm a, Point2Mm b) {
    return {a.x_mm + b.x_mm, a.y_mm + b.y_mm};
  }
  friend Point2Mm operator-(Point2Mm a, Point2Mm b) {
    return {a.x_mm - b.x_mm, a.y_mm - b.y_mm};
  }
  friend Point2Mm operator*(double s, Point2Mm a) {
    return {s * a.x_mm, s * a.y_mm};
  }
  friend bool operator==(Point2Mm a, Point2Mm b) {
    return a.x_mm == b.x_mm && a.y_mm == b.y_mm;
  }
  friend bool operator!=(Point2Mm a, Point2Mm b) { return !(a == b); }
};

/// The tool point o (midpoint of the end-effector bar ED), robot frame.
using ToolPoint = Point2Mm;

/// 2-D cross product u x v = u_x v_y - u_y v_x (the mode-defining sign).
inline double Cross(Point2Mm u, Point2Mm v) {
  return u.x_mm * v.y_mm - u.y_mm * v.x_mm;
}
inline double Dot(Point2Mm u, Point2Mm v) {
  return u.x_mm * v.x_mm + u.y_mm * v.y_mm;
}
inline double Norm(Point2Mm u) { return std::hypot(u.x_mm, u.y_mm); }

/// Active joint angles as the backend reports them (theta_joint: the drive's
/// scaling and zero applied, calibrated offsets NOT applied). theta1 is
/// measured at A from -x, theta4 at B from +x, both positive clockwise. The
/// kinematics adds the calibrated offsets of the geometry in use (theta =
/// theta_joint + offset), so callers never handle offsets themselves.
struct JointAngles {
  double theta1_rad = 0.0;
  double theta4_rad = 0.0;

  friend bool operator==(JointAngles a, JointAngles b) {
    return a.theta1_rad == b.theta1_rad && a.theta4_rad == b.theta4_rad;
  }
  friend bool operator!=(JointAngles a, JointAngles b) { return !(a == b); }
};

/// Joint rates (rad/s) or accelerations (rad/s^2), same layout as JointAngles.
struct JointRates {
  double theta1_rad_per_s = 0.0;
  double theta4_rad_per_s = 0.0;
};
struct JointAccelerations {
  double theta1_rad_per_s2 = 0.0;
  double theta4_rad_per_s2 = 0.0;
};

/// Tool velocity (mm/s) and acceleration (mm/s^2) in the robot frame.
struct ToolVelocity {
  double vx_mm_per_s = 0.0;
  double vy_mm_per_s = 0.0;
};
struct ToolAcceleration {
  double ax_mm_per_s2 = 0.0;
  double ay_mm_per_s2 = 0.0;
};

/// Which of the two forward-kinematics solutions (paper-notes: sign of
/// (C' - F') x (o - F')). kDown (-1) puts o below the line F'C': the paper's.
enum class AssemblyMode { kDown = -1, kUp = +1 };

/// Which of the two inverse-kinematics solutions of one arm. "Out" is the
/// paper's: for the left arm sign((F - A) x (E - F)) = +1, for the right arm
/// sign((C - B) x (D - C)) = -1 (its mirror image).
enum class ElbowMode { kOut, kIn };

/// One of the four working modes: an elbow mode per arm.
struct WorkingMode {
  ElbowMode left = ElbowMode::kOut;
  ElbowMode right = ElbowMode::kOut;

  friend bool operator==(WorkingMode a, WorkingMode b) {
    return a.left == b.left && a.right == b.right;
  }
  friend bool operator!=(WorkingMode a, WorkingMode b) { return !(a == b); }
};

/// All four working modes, in a fixed order (out/out first).
inline constexpr WorkingMode kAllWorkingModes[4] = {
    {ElbowMode::kOut, ElbowMode::kOut},
    {ElbowMode::kOut, ElbowMode::kIn},
    {ElbowMode::kIn, ElbowMode::kOut},
    {ElbowMode::kIn, ElbowMode::kIn},
};

/// The cross-product sign (+1 or -1) that defines each mode.
inline int Sign(AssemblyMode mode) { return static_cast<int>(mode); }
inline int LeftSign(ElbowMode mode) { return mode == ElbowMode::kOut ? 1 : -1; }
inline int RightSign(ElbowMode mode) {
  return mode == ElbowMode::kOut ? -1 : 1;
}

const char* ToString(AssemblyMode mode);
const char* ToString(ElbowMode mode);

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_TYPES_H_
