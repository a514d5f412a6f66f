#include "d2delta/core/path_check.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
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

std::string Direction(Point2Mm u) {
  return absl::StrCat("(", absl::StrFormat("%.3f", u.x_mm), ", ",
                      absl::StrFormat("%.3f", u.y_mm), ")");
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
    Sample b = Evaluate(path_.length_mm);
    SetFloors(a, b);
    if (Fail(a, &result)) return Finish(result);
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
          const int stretches = result.certified_stretches;
          result = PathCheckResult{};
          result.certified_stretches = stretches;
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
        PathCheckResult stuck =
            Uncertifiable(lo, hi, static_cast<Constraint>(blocking));
        stuck.certified_stretches = result.certified_stretches;
        return Finish(std::move(stuck));
      }
      Split(lo, hi, &stack);
    }
    // Certified against the floors; the end is checked last so that an
    // earlier violation is the one reported.
    if (EndsFurtherOut(b, &result)) return Finish(result);
    result.inside = true;
    result.message = absl::StrCat("path of ", Num(path_.length_mm),
                                  " mm certified inside the workspace with ",
                                  "the given margins");
    return Finish(result);
  }

 private:
  // What each constraint is certified against (d2delta/core/edges.h): the
  // edge itself, or for an edge the start is on, a floor the path tolerance
  // beyond the edge (or beyond the start, if that is outside already). An
  // edge the end is on (inside it, by less than the zone) gets the path
  // tolerance too, so a path to a point on an edge is provable; an end
  // beyond an edge the start is not on stays refused.
  void SetFloors(const Sample& start, const Sample& end) {
    for (int k = 0; k < kNumConstraints; ++k) {
      const auto c = static_cast<Constraint>(k);
      const double g0 = start.state.g[k];
      const double g1 = end.state.g[k];
      const double zone = internal::EdgeZone(c);
      const double tolerance = internal::EdgePathTolerance(c);
      floor_[k] = 0.0;
      at_edge_[k] = false;
      if (std::isfinite(g0) && g0 < zone &&
          g0 >= -internal::EdgeHoldMargin(c)) {
        at_edge_[k] = true;
        floor_[k] = std::min(0.0, g0) - tolerance;
      } else if (std::isfinite(g1) && g1 >= 0.0 && g1 < zone) {
        floor_[k] = -tolerance;
      }
    }
    // Below minus the Type-2 margin lies the other assembly mode (phi < 0):
    // a floor never reaches into it.
    floor_[internal::kType2] = std::max(
        floor_[internal::kType2],
        std::min(-model_.margins().type2_rad, start.state.g[internal::kType2]));
    start_ = start.state;
  }

  double Margin(const PointState& p, int k) const { return p.g[k] - floor_[k]; }

  // A path from an edge may dip the path tolerance beyond it, but may not
  // end beyond it further than it started: otherwise a chain of moves could
  // creep out, each within the tolerance of its start.
  bool EndsFurtherOut(const Sample& end, PathCheckResult* result) {
    for (int k = 0; k < kNumConstraints; ++k) {
      if (at_edge_[k] && end.state.g[k] < std::min(0.0, start_.g[k])) {
        Report(end, k, "ends beyond", result);
        return true;
      }
    }
    return false;
  }

  // Fills `result` with a refusal at sample `s` by constraint k ("path
  // <verb> the theta1 lower limit at s = ...").
  void Report(const Sample& s, int k, const char* verb,
              PathCheckResult* result) {
    const Constraint c = static_cast<Constraint>(k);
    violated_ = k;
    const int stretches = result->certified_stretches;
    *result = PathCheckResult{};
    result->certified_stretches = stretches;
    result->inside = false;
    result->violation_s_mm = s.s_mm;
    result->violation_point = s.state.tool;
    result->violated_constraint = internal::ConstraintName(c);
    result->violation_unit = internal::ConstraintUnit(c);
    result->violation_amount =
        std::isfinite(s.state.g[k]) ? -s.state.g[k] : 0.0;
    result->message = absl::StrCat(
        "path ", verb, " the ", result->violated_constraint,
        " at s = ", Num(s.s_mm),
        " mm, tool point (x_mm = ", Num(s.state.tool.x_mm),
        ", y_mm = ", Num(s.state.tool.y_mm), ") by ",
        Num(result->violation_amount), " ", result->violation_unit);
  }

  // First violated constraint of a sample (most negative margin), or -1.
  int WorstViolation(const PointState& p) const {
    if (!p.arms_reach) {
      // Beyond the arms' reach (a reach floor can lie past it when the
      // Type-1 margin is 0): the reach constraint that fails is the one.
      int worst = internal::kLeftReachOuter;
      for (int k = internal::kLeftReachOuter; k <= internal::kRightReachInner;
           ++k) {
        if (p.g[k] < p.g[worst]) worst = k;
      }
      return worst;
    }
    int worst = -1;
    for (int k = 0; k < kNumConstraints; ++k) {
      // A reach failure makes the other constraints undefined: report it.
      if (Margin(p, k) < 0.0 &&
          (worst < 0 || Margin(p, k) < Margin(p, worst))) {
        worst = k;
      }
      if (worst >= 0 && worst <= internal::kRightReachInner) break;
    }
    return worst;
  }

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

  // True when the path leaves edge `k`, which its start is on, outward: up
  // to s_mm it never gets clear of the edge's zone.
  bool RunsOutFromStart(int k, double s_mm) {
    if (!at_edge_[k]) return false;
    constexpr int kProbes = 16;
    for (int i = 1; i < kProbes; ++i) {
      if (!Budget()) return false;
      const Sample p = Evaluate(s_mm * i / kProbes);
      if (p.state.g[k] >= internal::EdgeZone(static_cast<Constraint>(k))) {
        return false;
      }
    }
    return true;
  }

  // For a refusal at edge k that the path starts on: the edge named, how
  // far inside the start is, and which way is free.
  void DescribeEdgeStart(int k, PathCheckResult* result) {
    const auto c = static_cast<Constraint>(k);
    result->starts_at_edge = true;
    result->start_clearance = start_.g[k];
    result->inward_direction =
        internal::InwardDirection(model_, c, start_.tool);
    const char* hint = internal::InwardJointHint(c);
    result->edge_message = absl::StrCat(
        "the path starts at the ", internal::ConstraintName(c), " (",
        Num(std::fabs(start_.g[k])), " ", internal::ConstraintUnit(c),
        start_.g[k] >= 0.0 ? " inside" : " beyond",
        " it, tool point (x_mm = ", Num(start_.tool.x_mm),
        ", y_mm = ", Num(start_.tool.y_mm),
        ")) and runs further out; leaving it is free inward, along ",
        Direction(result->inward_direction), " in the robot frame",
        hint[0] != '\0' ? absl::StrCat(" (", hint, ")") : std::string());
  }

  // Fills `result` and returns true when `s` violates a constraint.
  bool Fail(const Sample& s, PathCheckResult* result) {
    const int k = WorstViolation(s.state);
    if (k < 0) return false;
    Report(s, k, "violates", result);
    return true;
  }

  // The message of a final refusal: a path that runs out from an edge its
  // start is on says so first.
  PathCheckResult Explain(PathCheckResult result, Constraint c) {
    if (RunsOutFromStart(c, result.violation_s_mm)) {
      DescribeEdgeStart(c, &result);
      result.message = absl::StrCat(result.edge_message, ": ", result.message);
    }
    return result;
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
    // A floor beyond a reach edge lets the arm go that far past the margin
    // annulus: its sine bound must cover that too.
    const double slack_left = std::max({0.0, -floor_[internal::kLeftReachOuter],
                                        -floor_[internal::kLeftReachInner]});
    const double slack_right =
        std::max({0.0, -floor_[internal::kRightReachOuter],
                  -floor_[internal::kRightReachInner]});
    const auto lipschitz =
        model_.Lipschitz(model_.MinSinType1Left(rl_lo, rl_hi, slack_left),
                         model_.MinSinType1Right(rr_lo, rr_hi, slack_right));
    for (int k = 0; k < kNumConstraints; ++k) {
      const double rise = lipschitz[k] * len;
      if (!(0.5 * (Margin(lo.state, k) + Margin(hi.state, k) - rise) >= 0.0)) {
        *blocking = k;
        return false;
      }
    }
    // Angles are compared in a wrapped representation: a stretch may only be
    // certified if it cannot have wrapped a whole turn away from the range.
    const double rise1 = lipschitz[internal::kTheta1Min] * len;
    const double rise4 = lipschitz[internal::kTheta4Min] * len;
    *blocking = internal::kTheta1Min;
    const double slack1 = -std::min(floor_[internal::kTheta1Min], 0.0) -
                          std::min(floor_[internal::kTheta1Max], 0.0);
    const double slack4 = -std::min(floor_[internal::kTheta4Min], 0.0) -
                          std::min(floor_[internal::kTheta4Max], 0.0);
    return rise1 < internal::kTwoPi - span1_ - slack1 &&
           rise4 < internal::kTwoPi - span4_ - slack4;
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
    violated_ = blocking;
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

  PathCheckResult Finish(PathCheckResult result) {
    if (!result.inside && violated_ >= 0) {
      result = Explain(std::move(result), static_cast<Constraint>(violated_));
    }
    result.evaluations = evaluations_;
    return result;
  }

  ConstraintModel model_;
  const UnitSpeedPath& path_;
  const PathCheckOptions& options_;
  double span1_ = 0.0, span4_ = 0.0;
  int evaluations_ = 0;
  std::array<double, kNumConstraints> floor_{};
  std::array<bool, kNumConstraints> at_edge_{};
  PointState start_;
  int violated_ = -1;  // the constraint of the last refusal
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
