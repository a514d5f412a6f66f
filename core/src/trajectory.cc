#include "d2delta/core/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/types/span.h"
#include "d2delta/core/batch_kinematics.h"
#include "d2delta/core/edges.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/path_check.h"
#include "d2delta/util/error_info.h"
#include "format.h"
#include "motion_math.h"
#include "speed_profile.h"

namespace d2delta::core {
namespace {

using internal::Num;

// Joint-space lines are checked by FK at this spacing (rad).
constexpr double kJointLineCheckStepRad = 1e-3;
// Spacing of the grid on which the tool-path limits are derived (mm); the
// verification at the control period then guards the result.
constexpr double kLimitGridStepMm = 0.25;
// Relative slack when comparing a verified sample with a limit (rounding).
constexpr double kLimitSlack = 1e-9;
// Share of the tool acceleration the centripetal part may take at cruise:
// v^2 |kappa| <= a sqrt(3) / 2 leaves at least a / 2 for speeding up.
const double kCentripetalShare = std::sqrt(3.0) / 2.0;
// Each failed verification slows the offending section by this factor.
constexpr double kSlowDown = 0.9;
constexpr int kMaxTimingPasses = 30;
// Largest difference between the joints a tool path starts from and IK of
// its start (rad): far above the 1 um start tolerance (~1e-5 rad), far
// below a mode change (radians).
constexpr double kStartJumpRad = 1e-3;

absl::Status PositiveFinite(const char* field, double value) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            absl::StrCat(field, " = ", Num(value), " must be finite and > 0")),
        util::kReasonInvalidValue, field);
  }
  return absl::OkStatus();
}

struct LimitField {
  const char* name;
  double MotionLimits::*member;
};
constexpr LimitField kLimitFields[] = {
    {"tool_speed_mm_per_s", &MotionLimits::tool_speed_mm_per_s},
    {"tool_acceleration_mm_per_s2", &MotionLimits::tool_acceleration_mm_per_s2},
    {"tool_jerk_mm_per_s3", &MotionLimits::tool_jerk_mm_per_s3},
    {"joint_velocity_rad_per_s", &MotionLimits::joint_velocity_rad_per_s},
    {"joint_acceleration_rad_per_s2",
     &MotionLimits::joint_acceleration_rad_per_s2},
    {"joint_jerk_rad_per_s3", &MotionLimits::joint_jerk_rad_per_s3},
};

double Distance(ToolPoint a, ToolPoint b) {
  return std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm);
}

// The timing limits of one piece of a tool path, from q' = dq/ds and
// q'' = d2q/ds2 on a grid: the speed cap (tool speed, joint velocity,
// curvature, joints' centripetal acceleration) and the path acceleration
// left at that speed (tool and joint acceleration).
struct PieceTiming {
  double max_speed = 0.0;
  double max_acceleration = 0.0;
  const char* binding = "tool speed";
};

absl::StatusOr<PieceTiming> TimePiece(const RobotGeometry& g,
                                      const ToolPath& path, double s0,
                                      double s1, const MotionLimits& limits) {
  const double qd_max = limits.joint_velocity_rad_per_s;
  const double qdd_max = limits.joint_acceleration_rad_per_s2;
  const double a_tool = limits.tool_acceleration_mm_per_s2;
  const double len = s1 - s0;
  const int n =
      std::max(2, static_cast<int>(std::ceil(len / kLimitGridStepMm)));
  std::vector<internal::PathDerivatives> grid;
  grid.reserve(static_cast<size_t>(n) + 1);
  PieceTiming out;
  double v = limits.tool_speed_mm_per_s;
  double kappa_max = 0.0;
  for (int k = 0; k <= n; ++k) {
    // Stay inside the piece: its own curvature, not the neighbour's.
    const double s = s0 + len * (1e-9 + (1.0 - 2e-9) * k / n);
    absl::StatusOr<internal::PathDerivatives> d =
        internal::JointPathDerivatives(g, path.At(s));
    if (!d.ok()) return d.status();  // excluded by CheckPath's margins
    grid.push_back(*d);
    kappa_max = std::max(kappa_max, std::fabs(d->curvature_per_mm));
    for (int i = 0; i < 2; ++i) {
      const double q1 = std::fabs(d->q1[i]);
      if (q1 * v > qd_max) {
        v = qd_max / q1;
        out.binding =
            i == 0 ? "joint velocity theta1" : "joint velocity theta4";
      }
    }
  }
  if (kappa_max > 0.0 && v * v * kappa_max > kCentripetalShare * a_tool) {
    v = std::sqrt(kCentripetalShare * a_tool / kappa_max);
    out.binding = "curvature (tool acceleration)";
  }
  // The path acceleration left over by the centripetal terms; if the joints'
  // centripetal part alone eats more than half their limit, slow down until
  // it does not.
  double a = 0.0;
  for (int pass = 0; pass < kMaxTimingPasses; ++pass) {
    a = std::sqrt(
        std::max(0.0, a_tool * a_tool - std::pow(v * v * kappa_max, 2)));
    bool slowed = false;
    for (const internal::PathDerivatives& d : grid) {
      for (int i = 0; i < 2; ++i) {
        const double centripetal = std::fabs(d.q2[i]) * v * v;
        if (centripetal > 0.5 * qdd_max) {
          v *= std::sqrt(0.5 * qdd_max / centripetal) * 0.999;
          out.binding = i == 0 ? "joint acceleration theta1"
                               : "joint acceleration theta4";
          slowed = true;
          break;
        }
        const double q1 = std::fabs(d.q1[i]);
        if (q1 > 0.0) a = std::min(a, (qdd_max - centripetal) / q1);
      }
      if (slowed) break;
    }
    if (!slowed) break;
  }
  out.max_speed = v;
  out.max_acceleration = a;
  return out;
}

}  // namespace

absl::Status MotionLimits::Validate() const {
  for (const LimitField& f : kLimitFields) {
    if (absl::Status s = PositiveFinite(f.name, this->*f.member); !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

absl::Status MotionLimits::Contains(const MotionLimits& request) const {
  if (absl::Status s = request.Validate(); !s.ok()) return s;
  for (const LimitField& f : kLimitFields) {
    if (request.*f.member > this->*f.member) {
      return util::Error(
          absl::OutOfRangeError(absl::StrCat(
              f.name, " = ", Num(request.*f.member),
              " exceeds the configured limit ", Num(this->*f.member))),
          util::kReasonLimitExceeded,
          {{util::kMetaValue, Num(request.*f.member)},
           {util::kMetaLimit, Num(this->*f.member)}},
          f.name);
    }
  }
  return absl::OkStatus();
}

absl::Status PlanOptions::Validate() const {
  if (absl::Status s = margins.Validate(); !s.ok()) return s;
  if (absl::Status s = PositiveFinite("period_s", period_s); !s.ok()) return s;
  if (!std::isfinite(report_interval_s) || report_interval_s < 0.0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "report_interval_s = ", Num(report_interval_s), " must be >= 0")),
        util::kReasonInvalidValue, "report_interval_s");
  }
  if (max_report_samples < 0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "max_report_samples = ", max_report_samples, " must be >= 0")),
        util::kReasonInvalidValue, "max_report_samples");
  }
  return PositiveFinite("start_tolerance_mm", start_tolerance_mm);
}

// ---------------------------------------------------------------------------
// Planning.

namespace {

// A plan longer than this is not a motion anyone meant (limits far too small
// for the distance, e.g. a denormal velocity), and sampling it per cycle
// would not fit in memory. Found by the fuzzer (d2fuzz).
constexpr double kMaxMotionDurationS = 24.0 * 3600.0;

absl::Status CheckDuration(double duration_s) {
  if (duration_s <= kMaxMotionDurationS) return absl::OkStatus();
  return util::WithErrorInfo(
      absl::OutOfRangeError(absl::StrCat(
          "the motion would take ", Num(duration_s), " s, more than ",
          Num(kMaxMotionDurationS), " s: the limits are too small for it")),
      util::kReasonLimitExceeded, "limits");
}

// A path that leaves an edge may run the path tolerance beyond a joint limit
// (d2delta/core/edges.h), from a start up to the hold margin beyond it; the
// drives never get a setpoint beyond a limit: such a joint is held at the
// limit (a deviation of at most 1.1e-5 rad). False when a joint lies
// farther beyond.
bool ClampToJointLimits(const JointLimits& lim, JointAngles* q) {
  constexpr double kSlack = kEdgeHoldMarginRad + kEdgePathToleranceRad;
  double* v[2] = {&q->theta1_rad, &q->theta4_rad};
  const double lo[2] = {lim.theta1_min_rad, lim.theta4_min_rad};
  const double hi[2] = {lim.theta1_max_rad, lim.theta4_max_rad};
  for (int i = 0; i < 2; ++i) {
    if (!(*v[i] >= lo[i] - kSlack && *v[i] <= hi[i] + kSlack)) return false;
    *v[i] = std::clamp(*v[i], lo[i], hi[i]);
  }
  return true;
}

// IK of a point of a certified tool path in the configured modes, joints
// clamped as above; the limit-checked IK's error when beyond that.
absl::StatusOr<JointAngles> PathPointJoints(const RobotGeometry& g,
                                            ToolPoint p) {
  absl::StatusOr<JointAngles> q = InverseKinematics(g, p, g.working_mode());
  if (q.ok() && ClampToJointLimits(g.limits(), &*q)) return q;
  return InverseKinematics(g, p);
}

// True when no joint of `to` is further beyond a limit than `from` is, and
// `from` is beyond by at most the hold margin: a rest point a path left
// just past an edge (d2delta/core/edges.h) may stay or move back.
bool NoFurtherOutThanStart(const JointLimits& lim, JointAngles from,
                           JointAngles to) {
  const double beyond_to[] = {
      lim.theta1_min_rad - to.theta1_rad, to.theta1_rad - lim.theta1_max_rad,
      lim.theta4_min_rad - to.theta4_rad, to.theta4_rad - lim.theta4_max_rad};
  const double beyond_from[] = {lim.theta1_min_rad - from.theta1_rad,
                                from.theta1_rad - lim.theta1_max_rad,
                                lim.theta4_min_rad - from.theta4_rad,
                                from.theta4_rad - lim.theta4_max_rad};
  for (int i = 0; i < 4; ++i) {
    if (beyond_to[i] > 0.0 && !(beyond_to[i] <= beyond_from[i] &&
                                beyond_from[i] <= kEdgeHoldMarginRad)) {
      return false;
    }
  }
  return true;
}

// A joint target beyond a limit: when the start is on that limit (within
// the at-edge zone), the refusal says so and names the free direction.
absl::Status JointTargetBeyondLimit(const RobotGeometry& g, JointAngles from,
                                    JointAngles to, const absl::Status& s) {
  const JointLimits& lim = g.limits();
  struct Side {
    bool beyond;
    double start_margin;
    const char* edge;
    const char* inward;
    const char* words;
  };
  const Side sides[] = {
      {to.theta1_rad < lim.theta1_min_rad, from.theta1_rad - lim.theta1_min_rad,
       "theta1 lower limit", "theta1+", "theta1 increasing"},
      {to.theta1_rad > lim.theta1_max_rad, lim.theta1_max_rad - from.theta1_rad,
       "theta1 upper limit", "theta1-", "theta1 decreasing"},
      {to.theta4_rad < lim.theta4_min_rad, from.theta4_rad - lim.theta4_min_rad,
       "theta4 lower limit", "theta4+", "theta4 increasing"},
      {to.theta4_rad > lim.theta4_max_rad, lim.theta4_max_rad - from.theta4_rad,
       "theta4 upper limit", "theta4-", "theta4 decreasing"},
  };
  std::string message = absl::StrCat("target: ", s.message());
  absl::Status out = s;
  for (const Side& side : sides) {
    if (side.beyond && side.start_margin < kEdgeZoneRad &&
        side.start_margin >= -kEdgeHoldMarginRad) {
      absl::StrAppend(&message, "; the start is at the ", side.edge,
                      ": leaving it is free (", side.words, ")");
      out = util::WithErrorMetadata(
          util::WithErrorMetadata(std::move(out), util::kMetaEdge, side.edge),
          util::kMetaInward, side.inward);
      break;
    }
  }
  return util::WithFieldPrefix(util::WithMessage(out, message), "target");
}

}  // namespace

absl::StatusOr<std::shared_ptr<const Trajectory>> Trajectory::PlanJointMove(
    std::shared_ptr<const RobotGeometry> geometry, JointAngles from,
    JointAngles to, const MotionLimits& limits, const PlanOptions& options,
    PlanReport* report) {
  if (absl::Status s = limits.Validate(); !s.ok()) return s;
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  for (const auto& [field, value] :
       {std::pair<const char*, double>{"target.theta1_rad", to.theta1_rad},
        {"target.theta4_rad", to.theta4_rad},
        {"start.theta1_rad", from.theta1_rad},
        {"start.theta4_rad", from.theta4_rad}}) {
    if (absl::Status s = CheckFinite(field, value); !s.ok()) return s;
  }
  if (absl::Status s = CheckJointLimits(*geometry, to);
      !s.ok() && !NoFurtherOutThanStart(geometry->limits(), from, to)) {
    return JointTargetBeyondLimit(*geometry, from, to, s);
  }
  std::shared_ptr<Trajectory> t(new Trajectory());
  t->kind_ = Kind::kJointLine;
  t->geometry_ = std::move(geometry);
  t->start_joints_ = from;
  t->end_joints_ = to;
  t->length_ = std::max(std::fabs(to.theta1_rad - from.theta1_rad),
                        std::fabs(to.theta4_rad - from.theta4_rad));
  // Assembly and the Type-2 margin along the line, on a fine grid. A start
  // at the margin (d2delta/core/edges.h) is held to a floor the path
  // tolerance beyond it, so leaving the margin is always allowed.
  absl::StatusOr<SingularityMeasures> at_start =
      MeasureSingularity(*t->geometry_, from, options.margins);
  double type2_floor = options.margins.type2_rad;
  bool type2_at_edge = false;
  if (at_start.ok() &&
      at_start->type2_rad < options.margins.type2_rad + kEdgeZoneRad &&
      at_start->type2_rad >= options.margins.type2_rad - kEdgeHoldMarginRad) {
    type2_at_edge = true;
    type2_floor = std::min(options.margins.type2_rad, at_start->type2_rad) -
                  kEdgePathToleranceRad;
  }
  const bool type2_start_at_edge = type2_at_edge;
  const int n =
      static_cast<int>(std::ceil(t->length_ / kJointLineCheckStepRad));
  for (int k = 0; k <= n; ++k) {
    const double u = n > 0 ? static_cast<double>(k) / n : 0.0;
    const JointAngles q{
        from.theta1_rad + u * (to.theta1_rad - from.theta1_rad),
        from.theta4_rad + u * (to.theta4_rad - from.theta4_rad)};
    absl::StatusOr<SingularityMeasures> m =
        MeasureSingularity(*t->geometry_, q, options.margins);
    const double s = u * t->length_;
    if (!m.ok()) {
      return util::WithErrorInfo(
          absl::OutOfRangeError(
              absl::StrCat("joint move does not assemble at s = ", Num(s),
                           " rad (theta1 ", Num(q.theta1_rad), ", theta4 ",
                           Num(q.theta4_rad), "): ", m.status().message())),
          util::kReasonDoesNotAssemble, "target");
    }
    if (m->type2_rad >= options.margins.type2_rad + kEdgeZoneRad) {
      type2_at_edge = false;  // it left the margin's zone: a new approach
    }
    if (m->type2_rad < type2_floor) {
      absl::Status refused = util::WithErrorInfo(
          absl::OutOfRangeError(absl::StrCat(
              type2_at_edge
                  ? absl::StrCat("the joint move starts at the Type-2 margin (",
                                 Num(at_start->type2_rad),
                                 " rad from collinear) and runs further in: ")
                  : std::string(),
              "joint move enters the Type-2 margin at s = ", Num(s),
              " rad (theta1 ", Num(q.theta1_rad), ", theta4 ",
              Num(q.theta4_rad), "): distal links ", Num(m->type2_rad),
              " rad from collinear, margin ", Num(options.margins.type2_rad),
              type2_at_edge ? "; leaving it is free: move the joints so that "
                              "the distal links open up"
                            : "")),
          util::kReasonSingularity, "target");
      if (type2_at_edge) {
        refused = util::WithErrorMetadata(std::move(refused), util::kMetaEdge,
                                          "Type-2 margin / assembly mode");
      }
      return refused;
    }
    // From the margin the move may dip the path tolerance into it, but not
    // end further in than it started (no chain of moves creeps inward).
    if (k == n && type2_start_at_edge &&
        m->type2_rad <
            std::min(options.margins.type2_rad, at_start->type2_rad)) {
      return util::WithErrorMetadata(
          util::WithErrorInfo(
              absl::OutOfRangeError(absl::StrCat(
                  "the joint move starts at the Type-2 margin (",
                  Num(at_start->type2_rad),
                  " rad from collinear) and ends further in (",
                  Num(m->type2_rad), " rad, margin ",
                  Num(options.margins.type2_rad),
                  "); leaving it is free: move the joints so that the distal "
                  "links open up")),
              util::kReasonSingularity, "target"),
          util::kMetaEdge, "Type-2 margin / assembly mode");
    }
  }
  Section section;
  section.s_begin = 0.0;
  section.s_end = t->length_;
  if (t->length_ > 0.0) {
    section.pieces.push_back({t->length_, limits.joint_velocity_rad_per_s});
  }
  section.accel = limits.joint_acceleration_rad_per_s2;
  section.jerk = limits.joint_jerk_rad_per_s3;
  section.binding = "joint limits";
  t->sections_.push_back(section);
  if (absl::Status s = t->TimeSections(limits, options); !s.ok()) return s;
  if (absl::Status s = CheckDuration(t->duration_s_); !s.ok()) return s;
  if (report != nullptr) {
    std::vector<int> over;
    if (absl::Status s = t->Verify(limits, options, report, &over); !s.ok()) {
      return s;
    }
  }
  return std::shared_ptr<const Trajectory>(std::move(t));
}

absl::StatusOr<std::shared_ptr<const Trajectory>> Trajectory::PlanToolPath(
    std::shared_ptr<const RobotGeometry> geometry, JointAngles from,
    ToolPath path, const MotionLimits& limits, const PlanOptions& options,
    PlanReport* report) {
  if (absl::Status s = limits.Validate(); !s.ok()) return s;
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  absl::StatusOr<Configuration> start = ForwardKinematics(*geometry, from);
  if (!start.ok()) return start.status();
  const ToolPoint path_start = path.At(0.0).position;
  const double gap = Distance(start->tool, path_start);
  if (gap > options.start_tolerance_mm) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "the tool is at (", Num(start->tool.x_mm), ", ",
            Num(start->tool.y_mm), "), ", Num(gap),
            " mm from the path's start (", Num(path_start.x_mm), ", ",
            Num(path_start.y_mm), "); tolerance ",
            Num(options.start_tolerance_mm), " mm: move there first")),
        util::kReasonNotAtPathStart,
        {{util::kMetaValue, Num(gap)},
         {util::kMetaLimit, Num(options.start_tolerance_mm)}});
  }
  PathCheckOptions check;
  check.margins = options.margins;
  absl::StatusOr<PathCheckResult> checked =
      CheckPath(*geometry, path.AsUnitSpeedPath(), check);
  if (!checked.ok()) return checked.status();
  if (!checked->inside) {
    const std::string& c = checked->violated_constraint;
    const char* reason =
        c.find("Type-2") != std::string::npos ? util::kReasonSingularity
        : c.find("limit") != std::string::npos
            ? util::kReasonJointLimit
            : util::kReasonBeyondReach;  // reach incl. Type-1 margin
    absl::Status refused = util::WithErrorInfo(
        absl::OutOfRangeError(checked->message), reason, "path");
    if (checked->starts_at_edge) {
      refused = util::WithErrorMetadata(
          util::WithErrorMetadata(std::move(refused), util::kMetaEdge, c),
          util::kMetaInward,
          absl::StrFormat("%.3f, %.3f", checked->inward_direction.x_mm,
                          checked->inward_direction.y_mm));
    }
    return refused;
  }
  std::shared_ptr<Trajectory> t(new Trajectory());
  t->kind_ = Kind::kToolPath;
  t->geometry_ = std::move(geometry);
  t->start_joints_ = from;
  t->length_ = path.length_mm();
  // Sections end at sharp corners (the tangent jumps): the motion stops
  // there. Curvature jumps (line to blend arc) keep moving.
  std::vector<double> cuts;
  for (double b : path.Breakpoints()) {
    const Point2Mm t0 = path.At(b - 1e-9).tangent;
    const Point2Mm t1 = path.At(b + 1e-9).tangent;
    if (Dot(t0, t1) < 1.0 - 1e-9) cuts.push_back(b);
  }
  cuts.push_back(t->length_);
  double s0 = 0.0;
  for (double c : cuts) {
    Section section;
    section.s_begin = s0;
    section.s_end = c;
    t->sections_.push_back(section);
    s0 = c;
  }
  t->path_ = std::move(path);
  absl::StatusOr<JointAngles> end =
      PathPointJoints(*t->geometry_, t->path_->At(t->length_).position);
  if (!end.ok()) return end.status();  // excluded by CheckPath
  t->end_joints_ = *end;
  // The first setpoint is IK of the path's start in the configured modes: it
  // must be where the joints are, or the robot would jump (e.g. an arm in
  // the other elbow mode than configured).
  absl::StatusOr<JointAngles> first =
      PathPointJoints(*t->geometry_, t->path_->At(0.0).position);
  if (!first.ok()) return first.status();
  const double jump = std::max(std::fabs(first->theta1_rad - from.theta1_rad),
                               std::fabs(first->theta4_rad - from.theta4_rad));
  if (jump > kStartJumpRad) {
    return util::WithErrorInfo(
        absl::FailedPreconditionError(absl::StrCat(
            "the joints (", Num(from.theta1_rad), ", ", Num(from.theta4_rad),
            ") rad are not the configured working mode's solution for the "
            "path's start (",
            Num(first->theta1_rad), ", ", Num(first->theta4_rad), "): a ",
            Num(jump),
            " rad jump; move the arm into the configured mode "
            "with a joint move first")),
        util::kReasonAssemblyMode);
  }
  // Each piece (line or arc between breakpoints) gets its own speed cap;
  // the section's acceleration is the smallest any piece allows at its cap.
  std::vector<double> cuts_all = t->path_->Breakpoints();
  for (Section& sec : t->sections_) {
    std::vector<double> bounds{sec.s_begin};
    for (double b : cuts_all) {
      if (b > sec.s_begin && b < sec.s_end) bounds.push_back(b);
    }
    bounds.push_back(sec.s_end);
    sec.accel = limits.tool_acceleration_mm_per_s2;
    sec.jerk = limits.tool_jerk_mm_per_s3;
    double slowest = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k + 1 < bounds.size(); ++k) {
      if (!(bounds[k + 1] > bounds[k])) continue;
      absl::StatusOr<PieceTiming> piece =
          TimePiece(*t->geometry_, *t->path_, bounds[k], bounds[k + 1], limits);
      if (!piece.ok()) return piece.status();
      sec.pieces.push_back({bounds[k + 1] - bounds[k], piece->max_speed});
      sec.accel = std::min(sec.accel, piece->max_acceleration);
      if (piece->max_speed < slowest) {
        slowest = piece->max_speed;
        sec.binding = piece->binding;
      }
    }
  }
  if (absl::Status s = t->TimeSections(limits, options); !s.ok()) return s;
  if (absl::Status s = CheckDuration(t->duration_s_); !s.ok()) return s;
  if (report != nullptr) {
    std::vector<int> over;
    if (absl::Status s = t->Verify(limits, options, report, &over); !s.ok()) {
      return s;
    }
  }
  return std::shared_ptr<const Trajectory>(std::move(t));
}

absl::Status Trajectory::TimeSections(const MotionLimits& limits,
                                      const PlanOptions& options) {
  for (int pass = 0; pass < kMaxTimingPasses; ++pass) {
    double t = 0.0;
    for (Section& sec : sections_) {
      sec.t_begin_s = t;
      sec.profile.reset();
      double fastest = 0.0;
      for (const auto& p : sec.pieces) fastest = std::max(fastest, p.max_speed);
      sec.limits = {fastest > 0.0 ? fastest : 1.0, sec.accel, sec.jerk};
      if (!sec.pieces.empty()) {
        sec.profile = std::make_shared<const internal::SpeedProfile>(
            internal::SpeedProfile::Plan(sec.s_begin, sec.pieces, sec.accel,
                                         sec.jerk));
        t += sec.profile->duration_s();
      }
    }
    duration_s_ = t;
    std::vector<int> over;
    if (absl::Status s = Verify(limits, options, nullptr, &over); !s.ok()) {
      return s;
    }
    if (over.empty()) return absl::OkStatus();
    for (int i : over) {
      Section& sec = sections_[static_cast<size_t>(i)];
      for (auto& p : sec.pieces) p.max_speed *= kSlowDown;
      sec.accel *= kSlowDown * kSlowDown;
    }
  }
  return absl::InternalError(
      absl::StrCat("time parameterisation did not meet the limits after ",
                   kMaxTimingPasses, " passes"));
}

// ---------------------------------------------------------------------------
// Verification at the control period (and the dry-run report).

absl::Status Trajectory::Verify(const MotionLimits& limits,
                                const PlanOptions& options, PlanReport* report,
                                std::vector<int>* over) const {
  const double dt = options.period_s;
  const int n = static_cast<int>(std::ceil(duration_s_ / dt));
  PlanReport local;
  PlanReport& r = report != nullptr ? *report : local;
  r = PlanReport();
  r.duration_s = duration_s_;
  r.length = length_;
  r.sections = section_count();
  for (const Section& s : sections_) r.binding_limits.push_back(s.binding);
  r.min_type1_margin_rad = r.min_type2_margin_rad = M_PI / 2;
  const bool tool = kind_ == Kind::kToolPath;
  int next_report = 0;
  const int report_every =
      options.report_interval_s > 0.0
          ? std::max(1, static_cast<int>(
                            std::lround(options.report_interval_s / dt)))
          : 0;
  std::vector<char> flagged(sections_.size(), 0);
  for (int k = 0; k <= n; ++k) {
    const double t = std::min(k * dt, duration_s_);
    const PathState st = StateAt(t);
    TrajectorySample sample;
    sample.t_s = t;
    if (!Evaluate(st, true, &sample)) {
      return absl::InternalError(absl::StrCat(
          "planned trajectory cannot be evaluated at t = ", Num(t), " s"));
    }
    const double qd[2] = {sample.joint_velocity.theta1_rad_per_s,
                          sample.joint_velocity.theta4_rad_per_s};
    const double qdd[2] = {sample.joint_acceleration.theta1_rad_per_s2,
                           sample.joint_acceleration.theta4_rad_per_s2};
    bool bad = false;
    for (int i = 0; i < 2; ++i) {
      r.peak_joint_velocity_rad_per_s[i] =
          std::max(r.peak_joint_velocity_rad_per_s[i], std::fabs(qd[i]));
      r.peak_joint_acceleration_rad_per_s2[i] =
          std::max(r.peak_joint_acceleration_rad_per_s2[i], std::fabs(qdd[i]));
      bad |= std::fabs(qd[i]) >
             limits.joint_velocity_rad_per_s * (1 + kLimitSlack);
      bad |= std::fabs(qdd[i]) >
             limits.joint_acceleration_rad_per_s2 * (1 + kLimitSlack);
    }
    const double speed = std::hypot(sample.tool_velocity.vx_mm_per_s,
                                    sample.tool_velocity.vy_mm_per_s);
    const double accel = std::hypot(sample.tool_acceleration.ax_mm_per_s2,
                                    sample.tool_acceleration.ay_mm_per_s2);
    r.peak_tool_speed_mm_per_s = std::max(r.peak_tool_speed_mm_per_s, speed);
    r.peak_tool_acceleration_mm_per_s2 =
        std::max(r.peak_tool_acceleration_mm_per_s2, accel);
    if (tool) {
      bad |= speed > limits.tool_speed_mm_per_s * (1 + kLimitSlack);
      bad |= accel > limits.tool_acceleration_mm_per_s2 * (1 + kLimitSlack);
    }
    if (bad && !flagged[static_cast<size_t>(st.section)]) {
      flagged[static_cast<size_t>(st.section)] = 1;
      over->push_back(st.section);
    }
    if (report != nullptr) {
      const SingularityMeasures m = MeasureSingularity(
          *geometry_, ConfigurationOf(*geometry_, sample.joints, sample.tool),
          options.margins);
      r.min_type1_margin_rad = std::min(r.min_type1_margin_rad, m.type1_rad());
      r.min_type2_margin_rad = std::min(r.min_type2_margin_rad, m.type2_rad);
      if (report_every > 0 && (k == next_report || k == n) &&
          static_cast<int>(r.samples.size()) < options.max_report_samples) {
        r.samples.push_back(sample);
        next_report += report_every;
      }
    }
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// Sampling (control loop: no allocation).

PathState Trajectory::StateAt(double t_s) const {
  PathState st;
  if (sections_.empty()) return st;
  t_s = std::clamp(t_s, 0.0, duration_s_);
  size_t i = sections_.size() - 1;
  while (i > 0 && sections_[i].t_begin_s > t_s) --i;
  // Prefer the section that is running (a zero-length one never is).
  while (i > 0 && sections_[i].profile == nullptr) --i;
  const Section& sec = sections_[i];
  st.section = static_cast<int>(i);
  if (sec.profile == nullptr) {
    st.s = sec.s_begin;
    return st;
  }
  const AxisSample a = sec.profile->At(t_s - sec.t_begin_s);
  st.s = a.position;
  st.s_dot = a.velocity;
  st.s_ddot = a.acceleration;
  st.s_dddot = a.jerk;
  return st;
}

bool Trajectory::Evaluate(const PathState& st, bool with_acceleration,
                          TrajectorySample* out) const {
  out->s = st.s;
  out->s_dot = st.s_dot;
  out->s_ddot = st.s_ddot;
  const RobotGeometry& g = *geometry_;
  if (kind_ == Kind::kJointLine) {
    const double u = length_ > 0.0 ? 1.0 / length_ : 0.0;
    const double d1 = (end_joints_.theta1_rad - start_joints_.theta1_rad) * u;
    const double d4 = (end_joints_.theta4_rad - start_joints_.theta4_rad) * u;
    const double s = std::clamp(st.s, 0.0, length_);
    out->joints = {start_joints_.theta1_rad + d1 * s,
                   start_joints_.theta4_rad + d4 * s};
    if (s >= length_) out->joints = end_joints_;
    out->joint_velocity = {d1 * st.s_dot, d4 * st.s_dot};
    out->joint_acceleration = {d1 * st.s_ddot, d4 * st.s_ddot};
    ToolPoint tool;
    BatchStatus status;
    if (!ForwardKinematicsBatch(g, absl::MakeConstSpan(&out->joints, 1),
                                absl::MakeSpan(&tool, 1),
                                absl::MakeSpan(&status, 1))
             .ok() ||
        status != BatchStatus::kOk) {
      return false;
    }
    out->tool = tool;
    const Configuration c = ConfigurationOf(g, out->joints, tool);
    if (!internal::ToolVelocityOf(g, c, out->joint_velocity,
                                  &out->tool_velocity)) {
      return false;
    }
    if (with_acceleration) {
      absl::StatusOr<ToolMotion> m = ForwardMotion(
          g, {out->joints, out->joint_velocity, out->joint_acceleration});
      if (!m.ok()) return false;
      out->tool_acceleration = m->acceleration;
    }
    return true;
  }
  const PathPoint p = path_->At(st.s);
  const Point2Mm n{-p.tangent.y_mm, p.tangent.x_mm};
  const double centripetal = p.curvature_per_mm * st.s_dot * st.s_dot;
  out->tool = p.position;
  out->tool_velocity = {p.tangent.x_mm * st.s_dot, p.tangent.y_mm * st.s_dot};
  out->tool_acceleration = {p.tangent.x_mm * st.s_ddot + n.x_mm * centripetal,
                            p.tangent.y_mm * st.s_ddot + n.y_mm * centripetal};
  BatchStatus status;
  if (!InverseKinematicsBatch(g, absl::MakeConstSpan(&out->tool, 1),
                              absl::MakeSpan(&out->joints, 1),
                              absl::MakeSpan(&status, 1))
           .ok()) {
    return false;
  }
  // A certified path may run the path tolerance beyond a joint limit where
  // it leaves one: the joint is held at the limit instead.
  if (status == BatchStatus::kJointLimit) {
    if (!ClampToJointLimits(g.limits(), &out->joints)) return false;
  } else if (status != BatchStatus::kOk) {
    return false;
  }
  const Configuration c = ConfigurationOf(g, out->joints, out->tool);
  if (!internal::JointVelocityOf(g, c, out->tool_velocity,
                                 &out->joint_velocity)) {
    return false;
  }
  if (with_acceleration) {
    absl::StatusOr<JointMotion> m = InverseMotion(
        g, {out->tool, out->tool_velocity, out->tool_acceleration});
    if (!m.ok()) return false;
    out->joint_acceleration = m->acceleration;
  }
  return true;
}

bool Trajectory::SampleAt(double t_s, bool with_acceleration,
                          TrajectorySample* out) const {
  const PathState st = StateAt(t_s);
  out->t_s = t_s;
  return Evaluate(st, with_acceleration, out);
}

}  // namespace d2delta::core
