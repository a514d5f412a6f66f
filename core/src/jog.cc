#include "d2delta/core/jog.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "approach.h"
#include "constraint_model.h"
#include "d2delta/core/batch_kinematics.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Constraint;
using internal::ConstraintName;
using internal::Num;

// Below these a jog axis is at rest (the approach lands on zero up to
// rounding).
constexpr double kRestVelocity = 1e-9;
constexpr double kRestAcceleration = 1e-6;
// A joint jog must stay in the configured working mode: IK of its tool
// point gives back its joints.
constexpr double kSameModeRad = 1e-6;
// Longest braking simulation (cycles); far beyond any valid limits' stop.
constexpr int kMaxBrakeCycles = 100000;
constexpr int kBrakeCheckEvery = 4;
// Rounding allowance below a start value that is the floor (mm or rad): far
// above IK(FK(q)) noise (1e-15), far below the path tolerance (1e-6).
constexpr double kStartRounding = 1e-9;
// Held cycles between refreshes of the way out (JogHold::inward).
constexpr int kInwardRefreshCycles = 50;

static_assert(internal::kNumConstraints == 9, "JogMotion::floor_ size");

// FK of one joint pair, allocation-free (the loop's). False when the distal
// links do not meet.
bool ToolOf(const RobotGeometry& g, JointAngles q, ToolPoint* tool) {
  BatchStatus status;
  return ForwardKinematicsBatch(g, absl::MakeConstSpan(&q, 1),
                                absl::MakeSpan(tool, 1),
                                absl::MakeSpan(&status, 1))
             .ok() &&
         status == BatchStatus::kOk;
}

double Clamp1(double f) {
  return std::isfinite(f) ? std::clamp(f, -1.0, 1.0) : 0.0;
}

}  // namespace

const char* ToString(JogEndReason r) {
  switch (r) {
    case JogEndReason::kNone:
      return "running";
    case JogEndReason::kClientEnded:
      return "client ended the jog";
    case JogEndReason::kDeadman:
      return "deadman: no jog command within the timeout";
    case JogEndReason::kStopRequested:
      return "stop requested";
    case JogEndReason::kLeaseLapsed:
      return "lease lapsed";
    case JogEndReason::kLeaseTaken:
      return "lease taken";
    case JogEndReason::kFault:
      return "fault";
    case JogEndReason::kNotReady:
      return "not ready (controller not IDLE, not referenced, or a stop "
             "arrived first)";
  }
  return "unknown";
}

absl::Status JogOptions::Validate() const {
  if (absl::Status s = limits.Validate(); !s.ok()) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat("jog limits: ", s.message())),
        util::kReasonInvalidValue, "limits");
  }
  if (timeout_ns <= 0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            "jog timeout = ", Num(static_cast<double>(timeout_ns) * 1e-6),
            " ms must be > 0")),
        util::kReasonInvalidValue, "timeout");
  }
  if (geometry == nullptr) {
    return absl::InvalidArgumentError("jog geometry is missing");
  }
  return margins.Validate();
}

JogMotion::JogMotion(const JogOptions& options, double period_s)
    : options_(options),
      period_s_(period_s),
      model_(std::make_unique<internal::ConstraintModel>(*options.geometry,
                                                         options.margins)) {}

JogMotion::~JogMotion() = default;

bool JogMotion::Start(JointAngles joints) {
  joints_ = joints;
  hold_ = {};
  Axis axes[2];
  if (options_.mode == JogMode::kJoint) {
    axes[0].p = joints.theta1_rad;
    axes[1].p = joints.theta4_rad;
  } else {
    ToolPoint tool;
    if (!ToolOf(*options_.geometry, joints, &tool)) return false;
    axes[0].p = tool.x_mm;
    axes[1].p = tool.y_mm;
  }
  axis_[0] = axes[0];
  axis_[1] = axes[1];
  // The jog holds the hold margin inside every edge (d2delta/core/edges.h),
  // so the rest point at an edge is one the path check treats as on it. A
  // constraint the start is already closer to, or breaks (after a fault,
  // say), may not get worse, so the jog can drive out of it.
  ToolPoint tool{axes[0].p, axes[1].p};
  if (options_.mode == JogMode::kJoint) {
    (void)ToolOf(*options_.geometry, joints, &tool);
  }
  const internal::PointState start = model_->Evaluate(tool);
  for (int k = 0; k < internal::kNumConstraints; ++k) {
    floor_[k] = internal::EdgeHoldMargin(static_cast<Constraint>(k));
    if (std::isfinite(start.g[k]) && start.g[k] < floor_[k]) {
      // Less a rounding allowance: a direction that keeps this margin (a
      // theta4 jog at a theta1 limit) must not be held by the noise of
      // IK(FK(q)).
      floor_[k] = start.g[k] - kStartRounding;
    }
  }
  JointAngles q;
  const char* which = "";
  if (!Valid(axes, &q, &which)) {
    hold_ = {true, which};
    return false;
  }
  joints_ = q;
  return true;
}

void JogMotion::Advance(Axis* axes, const double* w) const {
  const AxisLimits& lim = options_.limits;
  double want[2] = {w[0] * lim.max_velocity, w[1] * lim.max_velocity};
  if (options_.mode == JogMode::kCartesian) {
    // The tool speed, not each axis, is capped.
    const double n = std::hypot(w[0], w[1]);
    if (n > 1.0) {
      want[0] /= n;
      want[1] /= n;
    }
  }
  // Each axis gets the share of the acceleration and jerk limits that its
  // velocity change needs relative to the other's, so a jog from rest (or a
  // brake) runs on a straight line, in joint space or of the tool; never
  // less than the acceleration it already has, so it can always unwind it.
  const double change[2] = {std::fabs(want[0] - axes[0].v),
                            std::fabs(want[1] - axes[1].v)};
  const double most = std::max(change[0], change[1]);
  const double dt = period_s_;
  for (int i = 0; i < 2; ++i) {
    Axis& x = axes[i];
    const double share =
        std::clamp(std::max(most > 0.0 ? change[i] / most : 0.0,
                            std::fabs(x.a) / lim.max_acceleration),
                   1e-3, 1.0);
    const double j = internal::ApproachRateChange(want[i] - x.v, x.a,
                                                  share * lim.max_acceleration,
                                                  share * lim.max_jerk, dt);
    x.p += x.v * dt + 0.5 * x.a * dt * dt + j * dt * dt * dt / 6.0;
    x.v += x.a * dt + 0.5 * j * dt * dt;
    x.a += j * dt;
    if (want[i] == 0.0 && std::fabs(x.v) < kRestVelocity &&
        std::fabs(x.a) < kRestAcceleration) {
      x.v = 0.0;
      x.a = 0.0;
    }
  }
}

bool JogMotion::Valid(const Axis* axes, JointAngles* joints, const char** which,
                      int* edge) const {
  if (edge != nullptr) *edge = -1;
  const RobotGeometry& g = *options_.geometry;
  ToolPoint tool{axes[0].p, axes[1].p};
  JointAngles q{axes[0].p, axes[1].p};
  if (options_.mode == JogMode::kJoint) {
    if (!ToolOf(g, q, &tool)) {
      *which = "assembly (the distal links do not meet)";
      return false;
    }
  }
  const internal::PointState st = model_->Evaluate(tool);
  for (int k = 0; k < internal::kNumConstraints; ++k) {
    if (!(st.g[k] >= floor_[k])) {
      *which = ConstraintName(static_cast<Constraint>(k));
      if (edge != nullptr) *edge = k;
      return false;
    }
  }
  if (options_.mode == JogMode::kJoint) {
    if (std::fabs(st.joints.theta1_rad - q.theta1_rad) > kSameModeRad ||
        std::fabs(st.joints.theta4_rad - q.theta4_rad) > kSameModeRad) {
      *which = "working mode";
      return false;
    }
    *joints = q;
  } else {
    *joints = st.joints;
  }
  return true;
}

bool JogMotion::CanStop(const Axis* from, const char** which, int* edge) const {
  *edge = -1;
  Axis axes[2] = {from[0], from[1]};
  const double zero[2] = {0.0, 0.0};
  JointAngles q;
  for (int i = 1; i <= kMaxBrakeCycles; ++i) {
    Advance(axes, zero);
    const bool rest = axes[0].v == 0.0 && axes[0].a == 0.0 &&
                      axes[1].v == 0.0 && axes[1].a == 0.0;
    // Every kBrakeCheckEvery-th cycle and the rest point: the brake runs on
    // a straight line, at jog speeds well under a tenth of a millimetre
    // between checks.
    if ((rest || i % kBrakeCheckEvery == 0) && !Valid(axes, &q, which, edge)) {
      return false;
    }
    if (rest) return true;
  }
  *which = "braking did not end";
  return false;
}

void JogMotion::Step(double fraction1, double fraction2,
                     JointSetpoint* setpoint) {
  const double w[2] = {Clamp1(fraction1), Clamp1(fraction2)};
  Axis next[2] = {axis_[0], axis_[1]};
  Advance(next, w);
  JointAngles q;
  const char* which = "";
  int edge = -1;
  if (Valid(next, &q, &which, &edge) && CanStop(next, &which, &edge)) {
    hold_ = {};
  } else {
    // Brake: the cycle before proved this keeps every constraint. The way
    // out is worked out when the edge held at changes, and refreshed every
    // kInwardRefreshCycles held cycles so that it describes where the jog
    // comes to rest (a few evaluations each time).
    if (edge != inward_edge_ || ++held_cycles_ % kInwardRefreshCycles == 0) {
      inward_edge_ = edge;
      InwardAxes(edge, inward_);
    }
    hold_ = {true, which, {inward_[0], inward_[1]}};
    next[0] = axis_[0];
    next[1] = axis_[1];
    const double zero[2] = {0.0, 0.0};
    Advance(next, zero);
    const char* ignored = "";
    if (!Valid(next, &q, &ignored)) q = joints_;  // never expected
  }
  const JointAngles before = joints_;
  axis_[0] = next[0];
  axis_[1] = next[1];
  joints_ = q;
  setpoint->position = q;
  if (options_.mode == JogMode::kJoint) {
    setpoint->velocity_feedforward = {axis_[0].v, axis_[1].v};
  } else {
    setpoint->velocity_feedforward = {
        (q.theta1_rad - before.theta1_rad) / period_s_,
        (q.theta4_rad - before.theta4_rad) / period_s_};
  }
  if (at_rest()) setpoint->velocity_feedforward = {0.0, 0.0};
}

void JogMotion::InwardAxes(int edge, double out[2]) const {
  out[0] = out[1] = 0.0;
  if (edge < 0) return;
  const auto c = static_cast<Constraint>(edge);
  const RobotGeometry& g = *options_.geometry;
  ToolPoint tool{axis_[0].p, axis_[1].p};
  if (options_.mode == JogMode::kCartesian) {
    const Point2Mm d = internal::InwardDirection(*model_, c, tool);
    out[0] = d.x_mm;
    out[1] = d.y_mm;
    return;
  }
  // Joint axes: the margin's gradient in (theta1, theta4), by central
  // differences through FK.
  constexpr double h = 1e-6;
  auto margin = [&](double d1, double d4) {
    ToolPoint t;
    if (!ToolOf(g, {axis_[0].p + d1, axis_[1].p + d4}, &t)) {
      return std::nan("");
    }
    return model_->Evaluate(t).g[c];
  };
  const double g1 = (margin(h, 0) - margin(-h, 0)) / (2 * h);
  const double g4 = (margin(0, h) - margin(0, -h)) / (2 * h);
  const double n = std::hypot(g1, g4);
  if (!std::isfinite(n) || !(n > 0.0)) return;
  out[0] = g1 / n;
  out[1] = g4 / n;
}

bool JogMotion::at_rest() const {
  return axis_[0].v == 0.0 && axis_[0].a == 0.0 && axis_[1].v == 0.0 &&
         axis_[1].a == 0.0;
}

JogSession::JogSession(uint64_t id, const JogOptions& options, double period_s,
                       uint64_t stop_epoch, uint64_t lease_generation)
    : id_(id),
      options_(options),
      stop_epoch_(stop_epoch),
      lease_generation_(lease_generation),
      motion_(options, period_s) {
  fraction_[0].store(0.0);
  fraction_[1].store(0.0);
}

void JogSession::Command(double fraction1, double fraction2, int64_t now_ns) {
  fraction_[0].store(Clamp1(fraction1), std::memory_order_release);
  fraction_[1].store(Clamp1(fraction2), std::memory_order_release);
  deadline_ns_.store(now_ns + options_.timeout_ns, std::memory_order_release);
}

void JogSession::NoteHold(const JogHold& hold) {
  const bool held = hold.held && hold.constraint[0] != '\0';
  if (held) {
    // The way out as one word (a unit direction needs no more than float
    // precision), then the edge it belongs to.
    const float f[2] = {static_cast<float>(hold.inward[0]),
                        static_cast<float>(hold.inward[1])};
    uint64_t word = 0;
    std::memcpy(&word, f, sizeof(word));
    last_inward_.store(word, std::memory_order_release);
    if (!was_held_ || hold.constraint != last_hold_.load()) {
      last_hold_.store(hold.constraint, std::memory_order_release);
    }
    if (!was_held_) hold_count_.fetch_add(1, std::memory_order_acq_rel);
  }
  was_held_ = held;
}

std::array<double, 2> JogSession::last_hold_inward() const {
  const uint64_t word = last_inward_.load(std::memory_order_acquire);
  float f[2];
  std::memcpy(f, &word, sizeof(f));
  return {f[0], f[1]};
}

void JogSession::Finish(JogEndReason reason) {
  end_reason_.store(reason, std::memory_order_release);
  finished_.store(true, std::memory_order_release);
}

}  // namespace d2delta::core
