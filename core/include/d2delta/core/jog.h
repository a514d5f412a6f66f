#ifndef D2DELTA_CORE_JOG_H_
#define D2DELTA_CORE_JOG_H_

/// @file
/// Jogging: moving the robot by hand, one axis velocity command at a time.
///
/// A JogSession is shared between the service thread that feeds it from a
/// client stream and the control loop that runs it (like Motion). Each
/// command sets the wanted velocity of both axes as fractions of the jog
/// speed and re-arms the deadman: when no command arrives for longer than
/// the timeout, the loop brakes to rest on its next cycle.
///
/// JogMotion is the loop's side: per axis a jerk-limited velocity approach
/// (joint mode: theta1 and theta4 in rad; Cartesian: x and y of the tool in
/// mm, robot frame), kept inside the workspace and the singularity margins
/// by look-ahead. Each cycle it takes the step toward the wanted velocity
/// only if braking to rest from the state that step leads to ends, and
/// passes, inside every constraint; otherwise it brakes, a step the cycle
/// before proved safe. So a jog stops at the edge instead of failing, and
/// it can always be driven back. It holds the hold margin of
/// d2delta/core/edges.h inside every edge, so a move from where it held
/// back inside is always accepted. No allocation on the loop.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include "absl/status/status.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/jerk_profile.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/types.h"

namespace d2delta::core {
namespace internal {
class ConstraintModel;
}

enum class JogMode : uint8_t {
  kJoint,      ///< Axes theta1, theta4 (rad).
  kCartesian,  ///< Axes x, y of the tool point in the robot frame (mm).
};

/// Why a jog ended.
enum class JogEndReason : uint8_t {
  kNone,
  kClientEnded,    ///< The stream closed: braked to rest.
  kDeadman,        ///< No command within the timeout: braked to rest.
  kStopRequested,  ///< A stop (any category).
  kLeaseLapsed,
  kFault,
  kNotReady,    ///< Not IDLE, not referenced, a stop after it was made.
  kLeaseTaken,  ///< An admin took the lease over.
};
const char* ToString(JogEndReason reason);

struct JogOptions {
  JogMode mode = JogMode::kJoint;
  /// Per-axis limits (rad/s... for joints, mm/s... for Cartesian). In
  /// Cartesian mode the tool speed, |v|, is at most limits.max_velocity.
  AxisLimits limits;
  /// Deadman: longest gap between commands.
  int64_t timeout_ns = 200'000'000;
  std::shared_ptr<const RobotGeometry> geometry;
  SingularityMargins margins;
  /// @return INVALID_ARGUMENT naming the field.
  absl::Status Validate() const;
};

/// What a JogMotion is held by, if anything: the constraint whose edge it
/// stopped at ("theta1 upper limit", "Type-2 singularity margin", ...), and
/// the way out: the unit direction in the jog's axes (joint: theta1,
/// theta4; Cartesian: x, y of the robot frame) that moves straight inward
/// from that edge ((0, 0) when no single edge says: assembly, working mode).
struct JogHold {
  bool held = false;
  const char* constraint = "";
  double inward[2] = {0.0, 0.0};
};

/// The loop's side of a jog: pure computation, no clock or backend.
class JogMotion {
 public:
  /// @pre options.Validate().ok(); period_s > 0.
  JogMotion(const JogOptions& options, double period_s);
  ~JogMotion();
  JogMotion(const JogMotion&) = delete;
  JogMotion& operator=(const JogMotion&) = delete;

  /// Starts at rest at `joints`. A constraint the start already breaks (a
  /// singularity margin after a fault, say) may not get worse, so the jog
  /// can drive the arm out of it. @return false when `joints` do not
  /// assemble or are in another working mode (the jog never moves).
  bool Start(JointAngles joints);
  /// One cycle toward the wanted axis velocities, fractions in [-1, 1] of
  /// the limit (0, 0 brakes to rest). Writes the setpoint.
  void Step(double fraction1, double fraction2, JointSetpoint* setpoint);
  bool at_rest() const;
  JointAngles joints() const { return joints_; }
  /// Axis positions (rad or mm) and velocities.
  double position(int axis) const { return axis_[axis].p; }
  double velocity(int axis) const { return axis_[axis].v; }
  JogHold hold() const { return hold_; }

 private:
  struct Axis {
    double p = 0.0, v = 0.0, a = 0.0;
  };
  // Advances `axes` one cycle toward wanted velocities w.
  void Advance(Axis* axes, const double* w) const;
  // Joints of an axis state; false (and *which set, *edge the constraint
  // or -1) if outside.
  bool Valid(const Axis* axes, JointAngles* joints, const char** which,
             int* edge = nullptr) const;
  // Whether braking to rest from `axes` stays valid.
  bool CanStop(const Axis* axes, const char** which, int* edge) const;
  // The inward direction from constraint `edge` at the current axes, in the
  // jog's axes (unit; 0, 0 for edge < 0).
  void InwardAxes(int edge, double out[2]) const;

  JogOptions options_;
  double period_s_;
  std::unique_ptr<internal::ConstraintModel> model_;
  Axis axis_[2];
  // Per constraint: the hold margin, or the start value (less a rounding
  // allowance) when that is smaller.
  std::array<double, 9> floor_{};
  JointAngles joints_;
  JogHold hold_;
  // The last edge held at and its inward direction, kept across free cycles
  // (a jog pushing at an edge alternates held and free).
  int inward_edge_ = -1;
  double inward_[2] = {0.0, 0.0};
  int held_cycles_ = 0;
};

/// Shared between the service and the loop. Service side: Command, End.
/// Loop side: everything else. Outcome fields are published with release.
class JogSession {
 public:
  /// @param stop_epoch, lease_generation as for Motion; period_s the
  ///   controller's period (the JogMotion is built here, off the loop).
  /// @pre options.Validate().ok().
  JogSession(uint64_t id, const JogOptions& options, double period_s,
             uint64_t stop_epoch, uint64_t lease_generation);

  uint64_t id() const { return id_; }
  const JogOptions& options() const { return options_; }
  uint64_t stop_epoch() const { return stop_epoch_; }
  uint64_t lease_generation() const { return lease_generation_; }

  /// Wanted axis velocities (fractions, clamped to [-1, 1]; non-finite is
  /// 0) and the deadman re-armed until now_ns + timeout.
  void Command(double fraction1, double fraction2, int64_t now_ns);
  /// The client is done: brake to rest and end.
  void End() { end_requested_.store(true, std::memory_order_release); }

  // Read by anyone.
  bool started() const { return started_.load(std::memory_order_acquire); }
  bool finished() const { return finished_.load(std::memory_order_acquire); }
  JogEndReason end_reason() const {
    return end_reason_.load(std::memory_order_acquire);
  }
  /// The constraint the jog was last held at ("" if never).
  const char* last_hold() const {
    return last_hold_.load(std::memory_order_acquire);
  }
  int hold_count() const { return hold_count_.load(std::memory_order_acquire); }

  // The loop's side.
  double fraction(int axis) const {
    return fraction_[axis].load(std::memory_order_acquire);
  }
  int64_t deadline_ns() const {
    return deadline_ns_.load(std::memory_order_acquire);
  }
  bool end_requested() const {
    return end_requested_.load(std::memory_order_acquire);
  }
  JogMotion& motion() { return motion_; }
  void MarkStarted() { started_.store(true, std::memory_order_release); }
  void NoteHold(const JogHold& hold);
  /// The inward direction of the last hold (JogHold::inward), both axes
  /// from one atomic word, so they always belong together.
  std::array<double, 2> last_hold_inward() const;
  void Finish(JogEndReason reason);

 private:
  const uint64_t id_;
  const JogOptions options_;
  const uint64_t stop_epoch_;
  const uint64_t lease_generation_;
  JogMotion motion_;
  std::atomic<double> fraction_[2];
  std::atomic<int64_t> deadline_ns_{0};
  std::atomic<bool> end_requested_{false};
  std::atomic<bool> started_{false};
  std::atomic<bool> finished_{false};
  std::atomic<JogEndReason> end_reason_{JogEndReason::kNone};
  std::atomic<const char*> last_hold_{""};
  std::atomic<uint64_t> last_inward_{0};  // two floats: axis 0 low, 1 high
  std::atomic<int> hold_count_{0};
  bool was_held_ = false;  // the loop's
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_JOG_H_
