#ifndef D2DELTA_SERVER_MOTION_RUNTIME_H_
#define D2DELTA_SERVER_MOTION_RUNTIME_H_

/// @file
/// The motion side of the server, free of gRPC: the backend (created by name
/// from the configuration), the controller and its real-time loop, the
/// lease, and the registry of recent motions with their records. The gRPC
/// adapter (motion_service.cc) converts messages and calls this.

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/core/controller.h"
#include "d2delta/core/jog.h"
#include "d2delta/core/lease.h"
#include "d2delta/core/motion.h"
#include "d2delta/core/sim_backend.h"
#include "d2delta/core/trajectory.h"
#include "d2delta/server/config.h"
#include "d2delta/server/log.h"

namespace d2delta::server {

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

class MotionRuntime {
 public:
  /// Creates the backend, opens it, starts the loop thread.
  /// @return the backend's or the controller's error.
  static absl::StatusOr<std::unique_ptr<MotionRuntime>> Create(
      const ServerSettings& settings, const Logger* log);
  ~MotionRuntime();

  core::Controller& controller() { return *controller_; }
  core::LeaseManager& leases() { return leases_; }
  const core::Clock& clock() const { return clock_; }
  /// The simulated backend, or nullptr for real hardware.
  core::SimBackend* sim() { return sim_; }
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

  /// Plans from where the controller holds and starts it, under lease
  /// `lease_id` (checked again here). With `preempt`, a running motion is
  /// first stopped on its path (PREEMPTED) unless the request cannot be
  /// planned at all. A stop requested meanwhile cancels it. Returns once
  /// the loop has taken it. @return FAILED_PRECONDITION (lease, state, not
  ///   referenced, running without preempt), the planner's errors,
  ///   DEADLINE_EXCEEDED when it could not start before start_deadline_ns,
  ///   UNAVAILABLE while the server shuts down.
  absl::StatusOr<MotionEntry> StartMotion(
      const MoveSpec& spec, const core::MotionLimits& limits,
      std::shared_ptr<const core::RobotGeometry> geometry,
      const core::SingularityMargins& margins, bool preempt,
      int64_t start_deadline_ns, const std::string& lease_id);

  /// Starts a jog under lease `lease_id` with its first command (fractions
  /// of the jog limits, robot-frame axes) and returns once the loop has
  /// taken it. The caller feeds it (JogSession::Command) and ends it.
  /// @return FAILED_PRECONDITION (lease, not IDLE, not referenced, a start
  ///   pose that does not assemble), UNAVAILABLE while shutting down.
  absl::StatusOr<std::shared_ptr<core::JogSession>> StartJog(
      core::JogMode mode, double fraction1, double fraction2,
      std::shared_ptr<const core::RobotGeometry> geometry,
      const core::SingularityMargins& margins, const std::string& lease_id);
  /// The jog limits: settings().jog_speed_fraction of the motion limits
  /// (joint: rad/s..., Cartesian: mm/s...).
  core::AxisLimits JogLimits(core::JogMode mode) const;

  /// Enables and waits (<= 0.5 s) until IDLE.
  absl::Status Enable();
  /// Resets faults and waits (<= 0.5 s) until DISABLED.
  absl::Status ResetFaults();

  std::optional<MotionEntry> Find(uint64_t motion_id) const;

  /// Refuses new motions and requests a category 1 stop; the loop keeps
  /// running so the stop completes while gRPC drains its calls.
  void BeginShutdown();
  /// Stops the loop (category 1 stop first) and closes the backend.
  void Shutdown();

 private:
  MotionRuntime(const ServerSettings& settings, const Logger* log);
  bool WaitForState(std::initializer_list<core::ControllerState> states,
                    int64_t deadline_ns) const;
  // The live lease, if `lease_id` is it; FAILED_PRECONDITION otherwise.
  absl::StatusOr<core::LeaseInfo> HeldLease(const std::string& lease_id) const;

  const MotionSettings settings_;
  const Logger* log_;
  core::SteadyClock clock_;
  std::unique_ptr<core::Backend> backend_;
  core::SimBackend* sim_ = nullptr;
  std::unique_ptr<core::Controller> controller_;
  core::LeaseManager leases_;
  std::mutex start_mu_;  // one StartMotion at a time
  mutable std::mutex registry_mu_;
  std::deque<MotionEntry> registry_;
  uint64_t next_id_ = 0;
  uint64_t next_jog_id_ = 0;
  bool shut_down_ = false;
  std::atomic<bool> shutting_down_{false};
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_MOTION_RUNTIME_H_
