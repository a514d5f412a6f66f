#include "d2delta/core/kinematics.h"

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "arm_math.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::AssemblyOf;
using internal::IntersectCircles;
using internal::JointsFromElbows;
using internal::LeftElbow;
using internal::Num;
using internal::RightElbow;

std::string PointText(ToolPoint p) {
  return absl::StrCat("(x_mm = ", Num(p.x_mm), ", y_mm = ", Num(p.y_mm), ")");
}

// Reach failure of one arm: pivot P (A or B), tool-side joint Q (E or D).
absl::Status ArmReachError(const char* arm, const char* pivot,
                           const char* joint, double arm_mm, double distal_mm,
                           ToolPoint tool,
                           const internal::CircleIntersection& c) {
  if (c.too_far_mm > 0.0) {
    return util::Error(
        absl::OutOfRangeError(absl::StrCat(
            "tool point ", PointText(tool), " is beyond the ", arm,
            " arm's reach: |", joint, " - ", pivot, "| = ", Num(c.distance_mm),
            " mm exceeds arm + distal link = ", Num(arm_mm + distal_mm),
            " mm by ", Num(c.too_far_mm), " mm")),
        util::kReasonBeyondReach,
        {{util::kMetaValue, Num(c.distance_mm)},
         {util::kMetaLimit, Num(arm_mm + distal_mm)}});
  }
  return util::Error(
      absl::OutOfRangeError(absl::StrCat(
          "tool point ", PointText(tool), " is too close to the ", arm,
          " arm's pivot: |", joint, " - ", pivot, "| = ", Num(c.distance_mm),
          " mm is below |arm - distal link| = ",
          Num(std::fabs(arm_mm - distal_mm)), " mm by ", Num(c.too_close_mm),
          " mm")),
      util::kReasonBeyondReach,
      {{util::kMetaValue, Num(c.distance_mm)},
       {util::kMetaLimit, Num(std::fabs(arm_mm - distal_mm))}});
}

absl::Status CheckFinitePoint(ToolPoint tool) {
  absl::Status s = CheckFinite("x_mm", tool.x_mm);
  if (s.ok()) s = CheckFinite("y_mm", tool.y_mm);
  return s;
}

absl::Status CheckFiniteJoints(JointAngles joints) {
  absl::Status s = CheckFinite("theta1_rad", joints.theta1_rad);
  if (s.ok()) s = CheckFinite("theta4_rad", joints.theta4_rad);
  return s;
}

absl::Status LimitError(const char* field, double value, double limit,
                        bool upper) {
  return util::Error(
      absl::OutOfRangeError(absl::StrCat(
          field, " = ", Num(value),
          upper ? " exceeds upper limit " : " is below lower limit ",
          Num(limit), " by ", Num(std::fabs(value - limit)), " rad")),
      util::kReasonJointLimit,
      {{util::kMetaValue, Num(value)}, {util::kMetaLimit, Num(limit)}}, field);
}

}  // namespace

absl::Status CheckFinite(const char* field, double value) {
  if (std::isfinite(value)) return absl::OkStatus();
  return util::WithErrorInfo(
      absl::InvalidArgumentError(
          absl::StrCat(field, " = ", Num(value), " is not a finite number")),
      util::kReasonNotFinite, field);
}

namespace {

// The configuration with known elbows (no trigonometry repeated).
Configuration BuildConfiguration(const RobotGeometry& g, JointAngles joints,
                                 Point2Mm f, Point2Mm c, ToolPoint tool) {
  Configuration out;
  out.joints = joints;
  out.tool = tool;
  const Point2Mm half_bar = internal::HalfBar(g);
  const Point2Mm e = tool - half_bar;
  const Point2Mm d = tool + half_bar;
  out.elbow_left = f;
  out.elbow_right = c;
  out.end_left = e;
  out.end_right = d;
  const Point2Mm fe = e - f;
  const Point2Mm cd = d - c;
  out.theta2_rad = std::atan2(-fe.y_mm, fe.x_mm);
  out.theta3_rad = std::atan2(-cd.y_mm, -cd.x_mm);
  // Mode signs; an exact zero (on a singularity) is given the paper's mode.
  out.working_mode.left =
      Cross(f - g.a(), fe) < 0.0 ? ElbowMode::kIn : ElbowMode::kOut;
  out.working_mode.right =
      Cross(c - g.b(), cd) > 0.0 ? ElbowMode::kIn : ElbowMode::kOut;
  out.assembly_mode = AssemblyOf(g, f, c, tool);
  return out;
}

}  // namespace

Configuration ConfigurationOf(const RobotGeometry& g, JointAngles joints,
                              ToolPoint tool) {
  return BuildConfiguration(
      g, joints, LeftElbow(g, g.Theta1FromJoint(joints.theta1_rad)),
      RightElbow(g, g.Theta4FromJoint(joints.theta4_rad)), tool);
}

absl::StatusOr<Configuration> ForwardKinematics(const RobotGeometry& g,
                                                JointAngles joints) {
  return ForwardKinematics(g, joints, g.assembly_mode());
}

absl::StatusOr<Configuration> ForwardKinematics(const RobotGeometry& g,
                                                JointAngles joints,
                                                AssemblyMode assembly_mode) {
  if (absl::Status s = CheckFiniteJoints(joints); !s.ok()) return s;
  const Point2Mm half_bar = internal::HalfBar(g);
  const Point2Mm f = LeftElbow(g, g.Theta1FromJoint(joints.theta1_rad));
  const Point2Mm c = RightElbow(g, g.Theta4FromJoint(joints.theta4_rad));
  const internal::CircleIntersection hit =
      IntersectCircles(f + half_bar, g.l2_mm(), c - half_bar, g.l3_mm());
  if (!hit.meets) {
    const std::string where = absl::StrCat(
        "joint angles (theta1_rad = ", Num(joints.theta1_rad),
        ", theta4_rad = ", Num(joints.theta4_rad),
        ") do not assemble: the distal links' circles about F' and C' are ",
        Num(hit.distance_mm), " mm apart, ");
    if (hit.too_far_mm > 0.0) {
      return util::WithErrorInfo(
          absl::OutOfRangeError(absl::StrCat(
              where, "more than L2 + L3 = ", Num(g.l2_mm() + g.l3_mm()),
              " mm by ", Num(hit.too_far_mm), " mm")),
          util::kReasonDoesNotAssemble);
    }
    return util::WithErrorInfo(absl::OutOfRangeError(absl::StrCat(
                                   where, "less than |L2 - L3| = ",
                                   Num(std::fabs(g.l2_mm() - g.l3_mm())),
                                   " mm by ", Num(hit.too_close_mm), " mm")),
                               util::kReasonDoesNotAssemble);
  }
  Configuration out =
      BuildConfiguration(g, joints, f, c, hit.Point(Sign(assembly_mode)));
  // On the Type-2 boundary both solutions coincide; report the requested one.
  out.assembly_mode = assembly_mode;
  return out;
}

absl::Status CheckJointLimits(const RobotGeometry& g, JointAngles joints) {
  if (absl::Status s = CheckFiniteJoints(joints); !s.ok()) return s;
  const JointLimits& lim = g.limits();
  if (internal::WithinLimits(lim, joints)) return absl::OkStatus();
  if (joints.theta1_rad < lim.theta1_min_rad) {
    return LimitError("theta1_rad", joints.theta1_rad, lim.theta1_min_rad,
                      false);
  }
  if (joints.theta1_rad > lim.theta1_max_rad) {
    return LimitError("theta1_rad", joints.theta1_rad, lim.theta1_max_rad,
                      true);
  }
  if (joints.theta4_rad < lim.theta4_min_rad) {
    return LimitError("theta4_rad", joints.theta4_rad, lim.theta4_min_rad,
                      false);
  }
  if (joints.theta4_rad > lim.theta4_max_rad) {
    return LimitError("theta4_rad", joints.theta4_rad, lim.theta4_max_rad,
                      true);
  }
  return absl::OkStatus();
}

namespace {

// Both elbow candidates of each arm for `tool`, or why an arm cannot reach.
absl::Status IntersectArms(const RobotGeometry& g, ToolPoint tool,
                           internal::CircleIntersection* left,
                           internal::CircleIntersection* right) {
  if (absl::Status s = CheckFinitePoint(tool); !s.ok()) return s;
  *left = internal::LeftArmCircles(g, tool);
  if (!left->meets) {
    return ArmReachError("left", "A", "E", g.l1_mm(), g.l2_mm(), tool, *left);
  }
  *right = internal::RightArmCircles(g, tool);
  if (!right->meets) {
    return ArmReachError("right", "B", "D", g.l4_mm(), g.l3_mm(), tool, *right);
  }
  return absl::OkStatus();
}

// The elbows F and C for `tool` in `mode`, or the reach error.
absl::Status SolveElbows(const RobotGeometry& g, ToolPoint tool,
                         WorkingMode mode, Point2Mm* f, Point2Mm* c) {
  internal::CircleIntersection left, right;
  if (absl::Status s = IntersectArms(g, tool, &left, &right); !s.ok()) {
    return s;
  }
  *f = internal::LeftElbowOf(left, mode.left);
  *c = internal::RightElbowOf(right, mode.right);
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<JointAngles> InverseKinematics(const RobotGeometry& g,
                                              ToolPoint tool,
                                              WorkingMode working_mode) {
  Point2Mm f, c;
  if (absl::Status s = SolveElbows(g, tool, working_mode, &f, &c); !s.ok()) {
    return s;
  }
  return JointsFromElbows(g, f, c);
}

absl::StatusOr<JointAngles> InverseKinematics(const RobotGeometry& g,
                                              ToolPoint tool) {
  Point2Mm f, c;
  if (absl::Status s = SolveElbows(g, tool, g.working_mode(), &f, &c);
      !s.ok()) {
    return s;
  }
  const JointAngles joints = JointsFromElbows(g, f, c);
  if (!internal::WithinLimits(g.limits(), joints)) {
    return util::WithErrorInfo(absl::OutOfRangeError(absl::StrCat(
                                   "tool point ", PointText(tool), " needs ",
                                   CheckJointLimits(g, joints).message())),
                               util::kReasonJointLimit,
                               util::ErrorField(CheckJointLimits(g, joints)));
  }
  const AssemblyMode assembly = AssemblyOf(g, f, c, tool);
  if (assembly != g.assembly_mode()) {
    return util::WithErrorInfo(
        absl::OutOfRangeError(absl::StrCat(
            "tool point ", PointText(tool), " is reachable in working mode ",
            ToString(g.working_mode().left), "/",
            ToString(g.working_mode().right), " only in assembly mode ",
            ToString(assembly), "; the robot is configured for assembly mode ",
            ToString(g.assembly_mode()),
            " and cannot change mode without crossing a Type-2 singularity")),
        util::kReasonAssemblyMode);
  }
  return joints;
}

absl::StatusOr<AllIkSolutions> InverseKinematicsAll(const RobotGeometry& g,
                                                    ToolPoint tool) {
  internal::CircleIntersection left, right;
  if (absl::Status s = IntersectArms(g, tool, &left, &right); !s.ok()) {
    return s;
  }
  AllIkSolutions out;
  for (const WorkingMode& mode : kAllWorkingModes) {
    IkSolution& sol = out.solutions[out.count++];
    const Point2Mm f = internal::LeftElbowOf(left, mode.left);
    const Point2Mm c = internal::RightElbowOf(right, mode.right);
    sol.working_mode = mode;
    sol.joints = JointsFromElbows(g, f, c);
    sol.within_limits = internal::WithinLimits(g.limits(), sol.joints);
    sol.assembly_mode = AssemblyOf(g, f, c, tool);
  }
  return out;
}

}  // namespace d2delta::core
