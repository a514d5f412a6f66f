#include "d2delta/core/path_check.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "angles.h"
#include "constraint_model.h"
#include "d2delta/core/kinematics.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Constraint;
using internal::ConstraintModel;
using internal::kNumConstraints;
using internal::Num;
using internal::PointState;

struct Sample {
  double s_mm;
  PointState state;
};

// First violated constraint of a sample (most negative margin), or -1.
int WorstViolation(const PointState& p) {
  int worst = -1;
  for (int k = 0; k < kNumConstraints; ++k) {
    // A reach failure makes the other constraints undefined: report it.
    if (p.g[k] < 0.0 && (worst < 0 || p.g[k] < p.g[worst])) worst = k;
    if (worst >= 0 && worst <= internal::kRightReachInner) break;
  }
  return worst;
}

class Certifier {
 public:
  Certifier(const RobotGeometry& g, const UnitSpeedPath& path,
            const PathCheckOptions& options)
      : model_(g, options.margins), path_(path), options_(options) {
    const JointLimits& lim = g.limits();
    span1_ = lim.theta1_max_rad - lim.theta1_min_rad;
    span4_ = lim.theta4_max_rad - lim.theta4_min_rad;
  }

  PathCheckResult Run() {
    PathCheckResult result;
    Sample a = Evaluate(0.0);
    if (Fail(a, &result)) return Finish(result);
    Sample b = Evaluate(path_.length_mm);
    // Depth-first, left half first, so the first violation found is the
    // earliest along the path (within min_step_mm).
    std::vector<std::pair<Sample, Sample>> stack;
    stack.push_back({a, b});
    while (!stack.empty()) {
      auto [lo, hi] = stack.back();
      stack.pop_back();
      if (Fail(hi, &result)) {
        // A violation at hi: look for an earlier one inside [lo, hi] first.
        if (hi.s_mm - lo.s_mm > options_.min_step_mm && Budget()) {
          stack.clear();
          Split(lo, hi, &stack);
          result = PathCheckResult{};
          continue;
        }
        return Finish(result);
      }
      int blocking = 0;
      if (Certified(lo, hi, &blocking)) {
        ++result.certified_stretches;
        continue;
      }
      if (hi.s_mm - lo.s_mm <= options_.min_step_mm || !Budget()) {
        return Finish(Uncertifiable(lo, hi, static_cast<Constraint>(blocking)));
      }
      Split(lo, hi, &stack);
    }
    result.inside = true;
    result.message = absl::StrCat("path of ", Num(path_.length_mm),
                                  " mm certified inside the workspace with ",
                                  "the given margins");
    return Finish(result);
  }

 private:
  Sample Evaluate(double s_mm) {
    ++evaluations_;
    return {s_mm, model_.Evaluate(path_.point_at(s_mm))};
  }

  bool Budget() const { return evaluations_ < options_.max_evaluations; }

  void Split(const Sample& lo, const Sample& hi,
             std::vector<std::pair<Sample, Sample>>* stack) {
    Sample mid = Evaluate(0.5 * (lo.s_mm + hi.s_mm));
    stack->push_back({mid, hi});  // popped second
    stack->push_back({lo, mid});  // popped first
  }

  // Fills `result` and returns true when `s` violates a constraint.
  bool Fail(const Sample& s, PathCheckResult* result) const {
    const int k = WorstViolation(s.state);
    if (k < 0) return false;
    const Constraint c = static_cast<Constraint>(k);
    result->inside = false;
    result->violation_s_mm = s.s_mm;
    result->violation_point = s.state.tool;
    result->violated_constraint = internal::ConstraintName(c);
    result->violation_unit = internal::ConstraintUnit(c);
    result->violation_amount =
        std::isfinite(s.state.g[k]) ? -s.state.g[k] : 0.0;
    result->message = absl::StrCat(
        "path violates the ", result->violated_constraint,
        " at s = ", Num(s.s_mm),
        " mm, tool point (x_mm = ", Num(s.state.tool.x_mm),
        ", y_mm = ", Num(s.state.tool.y_mm), ") by ",
        Num(result->violation_amount), " ", result->violation_unit);
    return true;
  }

  // True when [lo, hi] is proven inside; else `blocking` is the constraint
  // whose lower bound failed.
  bool Certified(const Sample& lo, const Sample& hi, int* blocking) const {
    const double len = hi.s_mm - lo.s_mm;
    // Reach distances are 1-Lipschitz: bound them on the stretch, then the
    // Type-1 angle, then the rates of everything else.
    const double rl_lo = 0.5 * (lo.state.r_left_mm + hi.state.r_left_mm - len);
    const double rl_hi = 0.5 * (lo.state.r_left_mm + hi.state.r_left_mm + len);
    const double rr_lo =
        0.5 * (lo.state.r_right_mm + hi.state.r_right_mm - len);
    const double rr_hi =
        0.5 * (lo.state.r_right_mm + hi.state.r_right_mm + len);
    const auto lipschitz =
        model_.Lipschitz(model_.MinSinType1Left(rl_lo, rl_hi),
                         model_.MinSinType1Right(rr_lo, rr_hi));
    for (int k = 0; k < kNumConstraints; ++k) {
      const double rise = lipschitz[k] * len;
      if (!(0.5 * (lo.state.g[k] + hi.state.g[k] - rise) >= 0.0)) {
        *blocking = k;
        return false;
      }
    }
    // Angles are compared in a wrapped representation: a stretch may only be
    // certified if it cannot have wrapped a whole turn away from the range.
    const double rise1 = lipschitz[internal::kTheta1Min] * len;
    const double rise4 = lipschitz[internal::kTheta4Min] * len;
    *blocking = internal::kTheta1Min;
    return rise1 < internal::kTwoPi - span1_ &&
           rise4 < internal::kTwoPi - span4_;
  }

  // A stretch that can be neither certified nor refuted at min_step: the
  // path runs tangent to, or just across, a constraint. Probe ahead with
  // growing steps (up to 1 mm) for a proven violation to report; else report
  // the stretch itself. Either way the path is not certified.
  PathCheckResult Uncertifiable(const Sample& lo, const Sample& hi,
                                Constraint blocking) {
    PathCheckResult result;
    const double first_s = lo.s_mm;
    for (double step = options_.min_step_mm;
         step <= 1.0 && hi.s_mm + step <= path_.length_mm && Budget();
         step *= 2.0) {
      const Sample probe = Evaluate(hi.s_mm + step);
      if (Fail(probe, &result)) {
        result.message = absl::StrCat(
            result.message, "; it is certified only up to s = ", Num(first_s),
            " mm");
        return result;
      }
    }
    result.inside = false;
    result.violation_s_mm = first_s;
    result.violation_point = lo.state.tool;
    result.violated_constraint = internal::ConstraintName(blocking);
    result.violation_amount = 0.0;
    result.violation_unit = internal::ConstraintUnit(blocking);
    result.message = absl::StrCat(
        "cannot certify the path beyond s = ", Num(first_s),
        " mm (x_mm = ", Num(lo.state.tool.x_mm),
        ", y_mm = ", Num(lo.state.tool.y_mm), "): it runs within ",
        Num(options_.min_step_mm), " mm of the ", result.violated_constraint,
        Budget() ? "" : " (evaluation budget exhausted)");
    return result;
  }

  PathCheckResult Finish(PathCheckResult result) const {
    result.evaluations = evaluations_;
    return result;
  }

  ConstraintModel model_;
  const UnitSpeedPath& path_;
  const PathCheckOptions& options_;
  double span1_ = 0.0, span4_ = 0.0;
  int evaluations_ = 0;
};

absl::Status CheckFinitePoint(const char* field, ToolPoint p) {
  if (absl::Status s =
          CheckFinite(absl::StrCat(field, ".x_mm").c_str(), p.x_mm);
      !s.ok()) {
    return s;
  }
  return CheckFinite(absl::StrCat(field, ".y_mm").c_str(), p.y_mm);
}

}  // namespace

ToolPoint CircularArc::PointAt(double angle_rad) const {
  return {center.x_mm + radius_mm * std::cos(angle_rad),
          center.y_mm + radius_mm * std::sin(angle_rad)};
}

double CircularArc::length_mm() const {
  return radius_mm * std::fabs(sweep_rad);
}

absl::Status PathCheckOptions::Validate() const {
  if (absl::Status s = margins.Validate(); !s.ok()) return s;
  if (!(min_step_mm > 0.0) || !std::isfinite(min_step_mm)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "min_step_mm = ", Num(min_step_mm), " must be finite and > 0"));
  }
  if (max_evaluations < 2) {
    return absl::InvalidArgumentError(absl::StrCat(
        "max_evaluations = ", max_evaluations, " must be at least 2"));
  }
  return absl::OkStatus();
}

absl::StatusOr<PathCheckResult> CheckPath(const RobotGeometry& geometry,
                                          const UnitSpeedPath& path,
                                          const PathCheckOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (!(path.length_mm >= 0.0) || !std::isfinite(path.length_mm)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "length_mm = ", Num(path.length_mm), " must be finite and >= 0"));
  }
  if (!path.point_at) {
    return absl::InvalidArgumentError("point_at is not set");
  }
  return Certifier(geometry, path, options).Run();
}

absl::StatusOr<PathCheckResult> CheckSegment(const RobotGeometry& geometry,
                                             const LineSegment& segment,
                                             const PathCheckOptions& options) {
  if (absl::Status s = CheckFinitePoint("start", segment.start); !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckFinitePoint("end", segment.end); !s.ok()) return s;
  const Point2Mm d = segment.end - segment.start;
  const double length = Norm(d);
  const double inv = length > 0.0 ? 1.0 / length : 0.0;
  UnitSpeedPath path;
  path.length_mm = length;
  path.point_at = [&segment, d, inv](double s_mm) {
    return segment.start + (s_mm * inv) * d;
  };
  return CheckPath(geometry, path, options);
}

absl::StatusOr<PathCheckResult> CheckArc(const RobotGeometry& geometry,
                                         const CircularArc& arc,
                                         const PathCheckOptions& options) {
  if (absl::Status s = CheckFinitePoint("center", arc.center); !s.ok()) {
    return s;
  }
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"radius_mm", arc.radius_mm},
        {"start_angle_rad", arc.start_angle_rad},
        {"sweep_rad", arc.sweep_rad}}) {
    if (absl::Status s = CheckFinite(field, value); !s.ok()) return s;
  }
  if (!(arc.radius_mm > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("radius_mm = ", Num(arc.radius_mm), " must be > 0"));
  }
  UnitSpeedPath path;
  path.length_mm = arc.length_mm();
  const double direction = arc.sweep_rad >= 0.0 ? 1.0 : -1.0;
  path.point_at = [&arc, direction](double s_mm) {
    return arc.PointAt(arc.start_angle_rad + direction * s_mm / arc.radius_mm);
  };
  return CheckPath(geometry, path, options);
}

}  // namespace d2delta::core
