#ifndef D2DELTA_RUNTIME_MOTION_RUNTIME_H_
#define D2DELTA_RUNTIME_MOTION_RUNTIME_H_

/// @file
/// The motion side of the server, free of gRPC: the backend (created by name
/// from the configuration), the controller and its real-time loop, the
/// lease, and the registry of recent motions with their records. The gRPC
/// adapter (motion_service.cc) converts messages and calls this.

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/backend_registry.h"
#include "d2delta/core/clock.h"
#include "d2delta/core/controller.h"
#include "d2delta/core/jog.h"
#include "d2delta/core/lease.h"
#include "d2delta/core/motion.h"
#include "d2delta/core/trajectory.h"
#include "d2delta/runtime/config.h"
#include "d2delta/runtime/jog_sessions.h"
#include "d2delta/runtime/log.h"

namespace d2delta::runtime {
namespace internal {
class HandOvers;
}  // namespace internal

/// A move as requested, before it is planned from the current position.
struct MoveSpec {
  enum class Kind { kJoints, kLinear, kArc, kPath };
  Kind kind = Kind::kJoints;
  core::JointAngles joint_target;   ///< kJoints
  core::ToolPoint tool_target;      ///< kLinear
  core::ToolPoint center;           ///< kArc
  double sweep_rad = 0.0;           ///< kArc (already from turns if given)
  std::optional<double> radius_mm;  ///< kArc: must match the position
  std::optional<double> start_angle_rad;
  std::vector<core::ToolPoint> waypoints;  ///< kPath, after the position
  double blend_mm = 0.0;
  /// Path-synchronised outputs (tool paths); resolved against the plan.
  struct Event {
    int output = 0;
    bool value = true;
    std::optional<double> arc_length_mm;
    std::optional<int> waypoint;  ///< Index into `waypoints`.
  };
  std::vector<Event> events;
};
const char* ToString(MoveSpec::Kind kind);

/// A motion known to the server.
struct MotionEntry {
  std::shared_ptr<core::Motion> motion;
  MoveSpec::Kind kind = MoveSpec::Kind::kJoints;
};

/// A call waiting for the control loop (a start, Enable, ResetFaults). Made
/// by the caller and handed in, so the caller can cancel it at any time.
class HandOver {
 public:
  /// The caller went away: the call is answered CANCELLED when it next
  /// looks, unless answered already. What it already did stays done: a
  /// motion it preempted stays stopped, one the loop has taken runs.
  void Cancel() { cancelled_.store(true, std::memory_order_release); }
  bool cancelled() const { return cancelled_.load(std::memory_order_acquire); }

 private:
  std::atomic<bool> cancelled_{false};
};

/// Called exactly once, on the runtime's hand-over thread (never inside the
/// call that started the work), with the outcome.
template <typename T>
using Answer = std::function<void(absl::StatusOr<T>)>;
using StatusAnswer = std::function<void(absl::Status)>;

/// A request to start a motion (MotionRuntime::StartMotion).
struct StartRequest {
  MoveSpec spec;
  core::MotionLimits limits;
  std::shared_ptr<const core::RobotGeometry> geometry;
  core::SingularityMargins margins;
  /// Stop a running motion on its path first (it ends PREEMPTED).
  bool preempt = false;
  /// The loop rejects the motion if it cannot start before this (the
  /// call's deadline on the runtime's clock).
  int64_t start_deadline_ns = std::numeric_limits<int64_t>::max();
  std::string lease_id;
};

/// A request to start a jog (MotionRuntime::StartJog): its first command
/// as fractions of the jog limits, robot-frame axes.
struct JogRequest {
  core::JogMode mode = core::JogMode::kJoint;
  double fraction1 = 0.0;
  double fraction2 = 0.0;
  std::shared_ptr<const core::RobotGeometry> geometry;
  core::SingularityMargins margins;
  std::string lease_id;
};

/// Registers further backends (tests); called before the backend is made.
using BackendRegistration = std::function<void(core::BackendRegistry*)>;

class MotionRuntime {
 public:
  /// Creates the backend, opens it, starts the loop thread and the
  /// hand-over thread. `more_backends` may add backends to choose from.
  /// @return the backend's or the controller's error.
  static absl::StatusOr<std::unique_ptr<MotionRuntime>> Create(
      const ServerSettings& settings, const Logger* log,
      const BackendRegistration& more_backends = nullptr);
  ~MotionRuntime();

  core::Controller& controller() { return *controller_; }
  core::LeaseManager& leases() { return leases_; }
  const core::Clock& clock() const { return clock_; }
  /// The backend's optional capabilities (core/backend.h); null if none.
  core::FaultInjector* fault_injector() { return backend_->fault_injector(); }
  core::SetpointAuditor* setpoint_auditor() {
    return backend_->setpoint_auditor();
  }
  const MotionSettings& settings() const { return settings_; }
  std::string backend_name() const { return backend_->name(); }
  const core::Backend& backend() const { return *backend_; }

  /// Plans `spec` from `from` without moving.
  /// @return INVALID_ARGUMENT (malformed), OUT_OF_RANGE (outside, beyond a
  ///   limit), FAILED_PRECONDITION (not at an arc's stated start).
  absl::StatusOr<std::shared_ptr<const core::Trajectory>> Plan(
      const MoveSpec& spec, core::JointAngles from,
      const core::MotionLimits& limits,
      std::shared_ptr<const core::RobotGeometry> geometry,
      const core::PlanOptions& options, core::PlanReport* report) const;

  /// Plans the request from where the controller holds and hands it to the
  /// loop, under lease `request.lease_id` (checked again). Returns at once;
  /// `answer` gets the motion once the loop has taken it (or after 0.5 s,
  /// still QUEUED). With `preempt`, a running motion (or jog, or a start
  /// that is still waiting for one to stop) is first stopped on its path,
  /// unless the request cannot be planned at all; the request then waits
  /// for the robot to come to rest. Concurrent preempting starts: the last
  /// one wins, each earlier one still waiting is answered ABORTED. A stop
  /// requested meanwhile ends the wait (ABORTED).
  /// @return through `answer`: FAILED_PRECONDITION (lease, state, not
  ///   referenced, running without preempt), the planner's errors,
  ///   DEADLINE_EXCEEDED when it could not start before the deadline,
  ///   ABORTED (superseded, stopped), CANCELLED (HandOver::Cancel while
  ///   waiting), UNAVAILABLE while the server shuts down.
  void StartMotion(StartRequest request, std::shared_ptr<HandOver> handover,
                   Answer<MotionEntry> answer);

  /// Starts a jog with its first command; `answer` gets it once the loop
  /// has taken it. The caller feeds it (JogSession::Command) and ends it.
  /// @return through `answer`: FAILED_PRECONDITION (lease, not IDLE, not
  ///   referenced, a start pose that does not assemble), CANCELLED (the
  ///   jog is ended), UNAVAILABLE while shutting down.
  void StartJog(JogRequest request, std::shared_ptr<HandOver> handover,
                Answer<std::shared_ptr<core::JogSession>> answer);
  /// The jog limits: settings().jog_speed_fraction of the motion limits
  /// (joint: rad/s..., Cartesian: mm/s...).
  core::AxisLimits JogLimits(core::JogMode mode) const;

  /// Enables; `answer` once the loop is IDLE (UNAVAILABLE after 0.5 s).
  void Enable(std::shared_ptr<HandOver> handover, StatusAnswer answer);
  /// Resets faults; `answer` once the loop is DISABLED
  /// (FAILED_PRECONDITION after 0.5 s).
  void ResetFaults(std::shared_ptr<HandOver> handover, StatusAnswer answer);

  std::optional<MotionEntry> Find(uint64_t motion_id) const;
  /// Find, or NOT_FOUND (UNKNOWN_ID, field motion_id) saying how many
  /// motions the server keeps.
  absl::StatusOr<MotionEntry> Get(uint64_t motion_id) const;
  /// The jog sessions driven by unary calls (StartJog, UpdateJog, EndJog).
  JogSessions& jog_sessions() { return jog_sessions_; }
  /// An admin takes the lease over (core::LeaseManager::TakeOver): the
  /// running motion or jog brakes on its path with end reason "lease
  /// taken". `*previous_holder`: who held it ("" if nobody).
  absl::StatusOr<core::LeaseInfo> TakeOverLease(const std::string& holder,
                                                int64_t ttl_ns,
                                                std::string* previous_holder);
  /// The motions remembered (the last settings().records_kept), newest
  /// first.
  std::vector<MotionEntry> Motions() const;
  /// Stops motion `motion_id` and no other (core::Motion::RequestCancel).
  /// @return the motion; false in `*cancelled` when it had already ended
  ///   (then nothing is done). NOT_FOUND (UNKNOWN_ID) for an unknown id.
  absl::StatusOr<MotionEntry> Cancel(uint64_t motion_id,
                                     core::StopCategory category,
                                     bool* cancelled);
  /// Calls waiting for the loop (started and not yet answered).
  size_t pending_hand_overs() const;

  /// Refuses new motions, answers waiting calls UNAVAILABLE and requests a
  /// category 1 stop; the loop keeps running so the stop completes while
  /// gRPC drains its calls.
  void BeginShutdown();
  /// Waits until every waiting call has answered, stops the loop (category
  /// 1 stop first) and closes the backend. Calls after it are answered
  /// UNAVAILABLE.
  void Shutdown();

 private:
  struct MotionStart;
  struct JogStart;
  MotionRuntime(const ServerSettings& settings, const Logger* log);
  // Hand-over tasks: each runs on the hand-over thread only.
  bool PollMotionStart(MotionStart& op, int64_t now_ns);
  bool BeginMotionStart(MotionStart& op, int64_t now_ns);
  bool PlanAndSubmit(MotionStart& op, int64_t now_ns);
  bool PollJogStart(JogStart& op, int64_t now_ns);
  // Makes `request` of the controller, then answers once the loop is in
  // one of `states`, or `on_timeout` after 0.5 s.
  void RequestState(std::function<absl::Status()> request,
                    std::vector<core::ControllerState> states,
                    absl::Status on_timeout, std::shared_ptr<HandOver> handover,
                    StatusAnswer answer);
  // What keeps the robot from taking a new motion now: a running motion or
  // jog, one handed over and not yet taken or ended, or a preempting start
  // waiting (other than `self`): FAILED_PRECONDITION with reason
  // MOTION_RUNNING or JOG_RUNNING and the id, its message ending in
  // `advice`; OK when free.
  absl::Status Busy(const core::ControllerSnapshot& snap,
                    const MotionStart* self, absl::string_view advice) const;
  // The live lease, if `lease_id` is it; FAILED_PRECONDITION otherwise.
  absl::StatusOr<core::LeaseInfo> HeldLease(const std::string& lease_id) const;

  const MotionSettings settings_;
  const Logger* log_;
  core::SteadyClock clock_;
  std::unique_ptr<core::Backend> backend_;
  std::unique_ptr<core::Controller> controller_;
  core::LeaseManager leases_;
  // Touched by the hand-over thread only.
  std::shared_ptr<core::Motion> last_motion_;
  std::shared_ptr<core::JogSession> last_jog_;
  MotionStart* preempting_ = nullptr;  // the start waiting for a stop
  uint64_t next_jog_id_ = 0;
  JogSessions jog_sessions_;
  mutable std::mutex registry_mu_;
  std::deque<MotionEntry> registry_;
  uint64_t next_id_ = 0;
  bool shut_down_ = false;
  std::atomic<bool> shutting_down_{false};
  // Last: its thread polls the members above, so it stops first.
  std::unique_ptr<internal::HandOvers> hand_overs_;
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_MOTION_RUNTIME_H_
