#include "constraint_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "arm_math.h"
#include "d2delta/core/edges.h"

namespace d2delta::core::internal {
namespace {

// Reach distance with interior elbow angle gamma (law of cosines).
double ReachAt(double arm_mm, double distal_mm, double gamma_rad) {
  return std::sqrt(
      std::fmax(0.0, arm_mm * arm_mm + distal_mm * distal_mm -
                         2.0 * arm_mm * distal_mm * std::cos(gamma_rad)));
}

// sin of the Type-1 angle for reach distance r: sin(gamma) where
// cos(gamma) = (L1^2 + L2^2 - r^2) / (2 L1 L2).
double SinType1(double arm_mm, double distal_mm, double r_mm) {
  const double c = (arm_mm * arm_mm + distal_mm * distal_mm - r_mm * r_mm) /
                   (2.0 * arm_mm * distal_mm);
  return std::sqrt(std::fmax(0.0, 1.0 - c * c));
}

// sin(gamma) is unimodal in r over [|L1 - L2|, L1 + L2] (gamma is monotone in
// r), so its minimum over an interval is at an end.
double MinSin(double arm_mm, double distal_mm, double r_min, double r_max,
              double r_lo, double r_hi) {
  r_min = std::fmax(r_min, std::fabs(arm_mm - distal_mm));
  r_max = std::fmin(r_max, arm_mm + distal_mm);
  r_lo = std::clamp(r_lo, r_min, r_max);
  r_hi = std::clamp(r_hi, r_min, r_max);
  return std::fmin(SinType1(arm_mm, distal_mm, r_lo),
                   SinType1(arm_mm, distal_mm, r_hi));
}

}  // namespace

ConstraintModel::ConstraintModel(const RobotGeometry& geometry,
                                 const SingularityMargins& margins)
    : geometry_(geometry), margins_(margins) {
  const double m1 = margins.type1_rad;
  left_r_min_ = ReachAt(geometry.l1_mm(), geometry.l2_mm(), m1);
  left_r_max_ = ReachAt(geometry.l1_mm(), geometry.l2_mm(), M_PI - m1);
  right_r_min_ = ReachAt(geometry.l4_mm(), geometry.l3_mm(), m1);
  right_r_max_ = ReachAt(geometry.l4_mm(), geometry.l3_mm(), M_PI - m1);
}

PointState ConstraintModel::Evaluate(ToolPoint tool) const {
  const RobotGeometry& g = geometry_;
  PointState s;
  s.tool = tool;
  const CircleIntersection left = LeftArmCircles(g, tool);
  const CircleIntersection right = RightArmCircles(g, tool);
  s.r_left_mm = left.distance_mm;
  s.r_right_mm = right.distance_mm;
  s.g[kLeftReachOuter] = left_r_max_ - s.r_left_mm;
  s.g[kLeftReachInner] = s.r_left_mm - left_r_min_;
  s.g[kRightReachOuter] = right_r_max_ - s.r_right_mm;
  s.g[kRightReachInner] = s.r_right_mm - right_r_min_;
  s.arms_reach = left.meets && right.meets;
  if (!s.arms_reach) {
    // Undefined beyond reach; the reach constraints already fail there.
    const double nan_free = -std::numeric_limits<double>::infinity();
    for (int k = kTheta1Min; k < kNumConstraints; ++k) s.g[k] = nan_free;
    return s;
  }
  const WorkingMode mode = g.working_mode();
  const Point2Mm f = LeftElbowOf(left, mode.left);
  const Point2Mm c = RightElbowOf(right, mode.right);
  s.joints = JointsFromElbows(g, f, c);
  const JointLimits& lim = g.limits();
  constexpr double t = kLimitToleranceRad;
  s.g[kTheta1Min] = s.joints.theta1_rad - lim.theta1_min_rad + t;
  s.g[kTheta1Max] = lim.theta1_max_rad - s.joints.theta1_rad + t;
  s.g[kTheta4Min] = s.joints.theta4_rad - lim.theta4_min_rad + t;
  s.g[kTheta4Max] = lim.theta4_max_rad - s.joints.theta4_rad + t;
  const Point2Mm v1 = (tool - HalfBar(g)) - f;  // o - F' = E - F
  const Point2Mm v2 = (tool + HalfBar(g)) - c;  // o - C' = D - C
  s.phi_rad = Sign(g.assembly_mode()) * std::atan2(Cross(v1, v2), Dot(v1, v2));
  const double m2 = margins_.type2_rad;
  s.g[kType2] = std::fmin(s.phi_rad - m2, M_PI - m2 - s.phi_rad);
  return s;
}

double ConstraintModel::MinSinType1Left(double r_lo, double r_hi,
                                        double slack_mm) const {
  return MinSin(geometry_.l1_mm(), geometry_.l2_mm(), left_r_min_ - slack_mm,
                left_r_max_ + slack_mm, r_lo, r_hi);
}

double ConstraintModel::MinSinType1Right(double r_lo, double r_hi,
                                         double slack_mm) const {
  return MinSin(geometry_.l4_mm(), geometry_.l3_mm(), right_r_min_ - slack_mm,
                right_r_max_ + slack_mm, r_lo, r_hi);
}

std::array<double, kNumConstraints> ConstraintModel::Lipschitz(
    double sin_left, double sin_right) const {
  const double inf = std::numeric_limits<double>::infinity();
  const double theta1_rate =
      sin_left > 0.0 ? 1.0 / (geometry_.l1_mm() * sin_left) : inf;
  const double theta4_rate =
      sin_right > 0.0 ? 1.0 / (geometry_.l4_mm() * sin_right) : inf;
  // Each distal link end moves at most |o_dot| + L * |theta_dot|; the link
  // has fixed length, so its direction turns at most that over its length.
  const double phi_rate =
      (1.0 + geometry_.l1_mm() * theta1_rate) / geometry_.l2_mm() +
      (1.0 + geometry_.l4_mm() * theta4_rate) / geometry_.l3_mm();
  std::array<double, kNumConstraints> out{};
  out[kLeftReachOuter] = out[kLeftReachInner] = 1.0;
  out[kRightReachOuter] = out[kRightReachInner] = 1.0;
  out[kTheta1Min] = out[kTheta1Max] = theta1_rate;
  out[kTheta4Min] = out[kTheta4Max] = theta4_rate;
  out[kType2] = phi_rate;
  return out;
}

const char* ConstraintName(Constraint c) {
  switch (c) {
    case kLeftReachOuter:
      return "left arm reach (Type-1 margin, stretched)";
    case kLeftReachInner:
      return "left arm reach (Type-1 margin, folded)";
    case kRightReachOuter:
      return "right arm reach (Type-1 margin, stretched)";
    case kRightReachInner:
      return "right arm reach (Type-1 margin, folded)";
    case kTheta1Min:
      return "theta1 lower limit";
    case kTheta1Max:
      return "theta1 upper limit";
    case kTheta4Min:
      return "theta4 lower limit";
    case kTheta4Max:
      return "theta4 upper limit";
    case kType2:
      return "Type-2 margin / assembly mode";
    case kNumConstraints:
      break;
  }
  return "unknown";
}

const char* ConstraintUnit(Constraint c) {
  return c <= kRightReachInner ? "mm" : "rad";
}

double EdgeHoldMargin(Constraint c) {
  return c <= kRightReachInner ? kEdgeHoldMarginMm : kEdgeHoldMarginRad;
}

double EdgeZone(Constraint c) {
  return c <= kRightReachInner ? kEdgeZoneMm : kEdgeZoneRad;
}

double EdgePathTolerance(Constraint c) {
  return c <= kRightReachInner ? kEdgePathToleranceMm : kEdgePathToleranceRad;
}

Point2Mm InwardDirection(const ConstraintModel& model, Constraint c,
                         ToolPoint tool) {
  // g is smooth where defined; a step far above rounding, far below any
  // curvature of the edges.
  constexpr double h = 1e-4;
  const auto g = [&](double dx, double dy) {
    return model.Evaluate({tool.x_mm + dx, tool.y_mm + dy}).g[c];
  };
  const Point2Mm grad{(g(h, 0) - g(-h, 0)) / (2 * h),
                      (g(0, h) - g(0, -h)) / (2 * h)};
  const double n = Norm(grad);
  if (!std::isfinite(n) || !(n > 0.0)) return {0.0, 0.0};
  return (1.0 / n) * grad;
}

const char* InwardJointHint(Constraint c) {
  switch (c) {
    case kTheta1Min:
      return "theta1 increasing";
    case kTheta1Max:
      return "theta1 decreasing";
    case kTheta4Min:
      return "theta4 increasing";
    case kTheta4Max:
      return "theta4 decreasing";
    default:
      return "";
  }
}

}  // namespace d2delta::core::internal
