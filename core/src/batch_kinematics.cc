#include "d2delta/core/batch_kinematics.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "angles.h"
#include "arm_math.h"
#include "circle_math.h"
#include "fast_atan2.h"

// The loops below are branch-free on purpose: every point computes every
// step and the status is selected at the end, so the compiler can run two
// points per SSE2 instruction (built with -O3 -fno-math-errno, see
// core/CMakeLists.txt). Same formulas as the scalar path (arm_math.h).

namespace d2delta::core {
namespace {

using internal::kTwoPi;
constexpr double kInvTwoPi = 0.15915494309189535;
// Adding and subtracting 1.5 * 2^52 rounds to the nearest integer without a
// call (valid for |x| < 2^51; angles here are a few turns at most).
constexpr double kRoundMagic = 6755399441055744.0;

inline double RoundNearest(double x) { return (x + kRoundMagic) - kRoundMagic; }

// Wraps into [mid - pi, mid + pi] (the scalar path's half-open interval up
// to a tie exactly at mid + pi, which lies outside any joint range).
inline double Wrap(double angle, double mid) {
  return angle + kTwoPi * RoundNearest((mid - angle) * kInvTwoPi);
}

inline bool Finite(double v) { return v - v == 0.0; }

// Constants of one arm's circle pair: pivot P (radius r0) and the tool-side
// joint at o + shift (radius r1).
struct ArmConstants {
  double px, py, r0, r1, shift_x, k, min_d, max_d;
  double side;  // which intersection: +1 / -1
};

ArmConstants Arm(Point2Mm pivot, double r0, double r1, double shift_x,
                 int side) {
  const double slack = internal::kTangencyRelative * (r0 + r1);
  return {pivot.x_mm,
          pivot.y_mm,
          r0,
          r1,
          shift_x,
          (r0 - r1) * (r0 + r1),
          std::fabs(r0 - r1) - slack,
          r0 + r1 + slack,
          static_cast<double>(side)};
}

// Elbow of one arm for tool point (x, y); `meets` when the circles meet.
inline void SolveArm(const ArmConstants& c, double x, double y, double* ex,
                     double* ey, bool* meets) {
  const double dx = x + c.shift_x - c.px;
  const double dy = y - c.py;
  const double d2 = dx * dx + dy * dy;
  const double d = std::sqrt(d2);
  *meets = (d <= c.max_d) & (d >= c.min_d) & (d > 0.0);
  const double inv = 1.0 / d;
  const double a = (c.k + d2) * 0.5 * inv;
  const double h2 = (c.r0 - a) * (c.r0 + a);
  // max(h2, 0) without a branch: a ?: would let the compiler move the sqrt
  // into a branch and give up vectorising.
  const double h = std::sqrt(0.5 * (h2 + std::fabs(h2)));
  const double ux = dx * inv, uy = dy * inv;
  *ex = c.px + a * ux - c.side * h * uy;
  *ey = c.py + a * uy + c.side * h * ux;
}

}  // namespace

const char* ToString(BatchStatus s) {
  switch (s) {
    case BatchStatus::kOk:
      return "ok";
    case BatchStatus::kNotFinite:
      return "not a finite number";
    case BatchStatus::kUnreachable:
      return "unreachable";
    case BatchStatus::kJointLimit:
      return "beyond a joint limit";
    case BatchStatus::kAssemblyMode:
      return "only in the other assembly mode";
  }
  return "unknown";
}

namespace {

// Everything the kernel needs from the geometry, as plain values.
struct IkConstants {
  ArmConstants left, right;
  double hb, off1, off4, mid1, mid4, min1, max1, min4, max4, asm_sign;
};

IkConstants MakeIkConstants(const RobotGeometry& g) {
  IkConstants k;
  k.hb = 0.5 * g.l6_mm();
  const WorkingMode mode = g.working_mode();
  k.left = Arm(g.a(), g.l1_mm(), g.l2_mm(), -k.hb, -LeftSign(mode.left));
  k.right = Arm(g.b(), g.l4_mm(), g.l3_mm(), k.hb, -RightSign(mode.right));
  const GeometrySpec& spec = g.spec();
  k.off1 = spec.theta1_offset_rad;
  k.off4 = spec.theta4_offset_rad;
  k.mid1 = g.theta1_mid_rad();
  k.mid4 = g.theta4_mid_rad();
  constexpr double tol = internal::kLimitToleranceRad;
  k.min1 = spec.limits.theta1_min_rad - tol;
  k.max1 = spec.limits.theta1_max_rad + tol;
  k.min4 = spec.limits.theta4_min_rad - tol;
  k.max4 = spec.limits.theta4_max_rad + tol;
  k.asm_sign = Sign(g.assembly_mode());
  return k;
}

static_assert(static_cast<int>(BatchStatus::kNotFinite) == 1 &&
              static_cast<int>(BatchStatus::kUnreachable) == 2 &&
              static_cast<int>(BatchStatus::kJointLimit) == 3 &&
              static_cast<int>(BatchStatus::kAssemblyMode) == 4);

// The checked IK of one point, branch-free; writes both angles (0 when
// unreachable) and the status byte. Inlined into the loops below, which the
// compiler vectorises.
[[gnu::always_inline]] inline void IkPoint(const IkConstants k, double x,
                                           double y, double* t1_out,
                                           double* t4_out,
                                           uint8_t* status_out) {
  const bool finite = Finite(x) & Finite(y);
  double fx, fy, cx, cy;
  bool left_meets, right_meets;
  SolveArm(k.left, x, y, &fx, &fy, &left_meets);
  SolveArm(k.right, x, y, &cx, &cy, &right_meets);
  // F - A = L1 (-cos t1, sin t1); C - B = L4 (cos t4, -sin t4).
  const double t1 =
      Wrap(internal::FastAtan2(fy, -(fx - k.left.px)) - k.off1, k.mid1);
  const double t4 =
      Wrap(internal::FastAtan2(-cy, cx - k.right.px) - k.off4, k.mid4);
  const bool reach = finite & left_meets & right_meets;
  const bool limits =
      (t1 >= k.min1) & (t1 <= k.max1) & (t4 >= k.min4) & (t4 <= k.max4);
  // Assembly: cross(C' - F', o - F') > 0 is "up" (as AssemblyOf).
  const double fsx = fx + k.hb, csx = cx - k.hb;
  const double cross = (csx - fsx) * (y - fy) - (cy - fy) * (x - fsx);
  const bool assembly = (cross > 0.0) == (k.asm_sign > 0.0);
  // First failing check wins: 1 not finite, 2 unreachable, 3 limit,
  // 4 assembly mode, 0 ok. Arithmetic on 0/1 values keeps it branch-free.
  const double f = finite ? 1.0 : 0.0, r = reach ? 1.0 : 0.0;
  const double l = limits ? 1.0 : 0.0, s = assembly ? 1.0 : 0.0;
  const double code = (1.0 - f) + 2.0 * f * (1.0 - r) + 3.0 * r * (1.0 - l) +
                      4.0 * r * l * (1.0 - s);
  *status_out = static_cast<uint8_t>(static_cast<int>(code));
  *t1_out = reach ? t1 : 0.0;
  *t4_out = reach ? t4 : 0.0;
}

}  // namespace

// Both entry points write every output in one pass. (An earlier version
// staged status codes in a stack array and converted them in a second pass:
// that made the speed depend on where the caller's arrays lay, 21 to 60 ns a
// point, which points at 4K aliasing between the stack and the arrays.)
absl::Status InverseKinematicsBatch(const RobotGeometry& g,
                                    absl::Span<const ToolPoint> tools,
                                    absl::Span<JointAngles> joints,
                                    absl::Span<BatchStatus> status) {
  if (joints.size() != tools.size() || status.size() != tools.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "output sizes (joints ", joints.size(), ", status ", status.size(),
        ") must equal the number of tool points (", tools.size(), ")"));
  }
  const IkConstants k = MakeIkConstants(g);
  const ToolPoint* __restrict in = tools.data();
  JointAngles* __restrict out = joints.data();
  uint8_t* __restrict st = reinterpret_cast<uint8_t*>(status.data());
  const size_t n = tools.size();
  for (size_t i = 0; i < n; ++i) {
    IkPoint(k, in[i].x_mm, in[i].y_mm, &out[i].theta1_rad, &out[i].theta4_rad,
            &st[i]);
  }
  return absl::OkStatus();
}

absl::Status InverseKinematicsBatch(const RobotGeometry& g,
                                    absl::Span<const double> x_mm,
                                    absl::Span<const double> y_mm,
                                    absl::Span<double> theta1_rad,
                                    absl::Span<double> theta4_rad,
                                    absl::Span<BatchStatus> status) {
  const size_t n = x_mm.size();
  if (y_mm.size() != n || theta1_rad.size() != n || theta4_rad.size() != n ||
      status.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat(
        "column sizes (y_mm ", y_mm.size(), ", theta1_rad ", theta1_rad.size(),
        ", theta4_rad ", theta4_rad.size(), ", status ", status.size(),
        ") must equal the size of x_mm (", n, ")"));
  }
  const IkConstants k = MakeIkConstants(g);
  const double* __restrict xs = x_mm.data();
  const double* __restrict ys = y_mm.data();
  double* __restrict t1 = theta1_rad.data();
  double* __restrict t4 = theta4_rad.data();
  uint8_t* __restrict st = reinterpret_cast<uint8_t*>(status.data());
  for (size_t i = 0; i < n; ++i)
    IkPoint(k, xs[i], ys[i], &t1[i], &t4[i], &st[i]);
  return absl::OkStatus();
}

absl::Status ForwardKinematicsBatch(const RobotGeometry& g,
                                    absl::Span<const JointAngles> joints,
                                    absl::Span<ToolPoint> tools,
                                    absl::Span<BatchStatus> status) {
  if (tools.size() != joints.size() || status.size() != joints.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "output sizes (tools ", tools.size(), ", status ", status.size(),
        ") must equal the number of joint pairs (", joints.size(), ")"));
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    const JointAngles q = joints[i];
    if (!Finite(q.theta1_rad) || !Finite(q.theta4_rad)) {
      status[i] = BatchStatus::kNotFinite;
      tools[i] = {};
      continue;
    }
    const Point2Mm hb = internal::HalfBar(g);
    const Point2Mm f = internal::LeftElbow(g, g.Theta1FromJoint(q.theta1_rad));
    const Point2Mm c = internal::RightElbow(g, g.Theta4FromJoint(q.theta4_rad));
    const internal::CircleIntersection hit =
        internal::IntersectCircles(f + hb, g.l2_mm(), c - hb, g.l3_mm());
    status[i] = hit.meets ? BatchStatus::kOk : BatchStatus::kUnreachable;
    tools[i] = hit.meets ? hit.Point(Sign(g.assembly_mode())) : ToolPoint{};
  }
  return absl::OkStatus();
}

}  // namespace d2delta::core
