#ifndef D2DELTA_CORE_CONTROLLER_H_
#define D2DELTA_CORE_CONTROLLER_H_

/// @file
/// The motion controller: a fixed-rate servo loop that owns the backend's
/// setpoints, and the state machine around it.
///
///   DISABLED --Enable--> IDLE --motion--> MOVING --end--> IDLE
///   MOVING --stop cat 2 / lease lapse / preempt--> STOPPING --rest--> IDLE
///   MOVING|STOPPING|IDLE --stop cat 1--> (STOPPING) --rest--> DISABLED
///   any --stop cat 0 / emergency stop--> DISABLED (e-stop: FAULT)
///   any --backend fault, following error, lost feedback--> FAULT (holds)
///   FAULT --ResetFaults--> DISABLED
///
/// Each cycle (RunCycle): read the backend, take stop/enable/reset requests
/// and a new motion if one waits (all lock-free or try-lock), sample the
/// trajectory (IK), check following error, write the setpoint, record,
/// publish a snapshot. The cycle never allocates, never waits on a lock a
/// service thread can hold, and reports errors as codes; words come from
/// the ToString functions off the loop.
///
/// These are software functions, not safety functions: a real cell needs
/// its own safety circuit (docs/motion.md).

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "absl/status/status.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/core/jerk_profile.h"
#include "d2delta/core/jog.h"
#include "d2delta/core/loop_timing.h"
#include "d2delta/core/motion.h"
#include "d2delta/core/speed_override.h"

namespace d2delta::core {

enum class ControllerState : uint8_t {
  kDisabled,
  kIdle,
  kMoving,
  kStopping,
  kFault
};
const char* ToString(ControllerState state);

enum class ControllerFault : uint8_t {
  kNone,
  kBackendFault,      ///< The backend's fault word is set.
  kFeedbackLost,      ///< ReadState failed (bus, encoder).
  kWriteFailed,       ///< WriteSetpoint failed.
  kDrivesDropped,     ///< Drives disabled themselves while in use.
  kFollowingError,    ///< |measured - commanded| beyond tolerance.
  kEmergencyStop,     ///< Emergency-stop input.
  kTrajectoryFailed,  ///< The trajectory could not be evaluated (a bug).
};
const char* ToString(ControllerFault fault);

struct ControllerOptions {
  double cycle_hz = 1000.0;
  /// Largest |measured - commanded| per joint before FAULT. After a late
  /// cycle (one starting 1.5 periods or more after the previous), what the
  /// drives ran on at the last velocity feed-forward meanwhile is allowed on
  /// top for the next 100 ms: a stalled computer is not a drive that cannot
  /// follow (docs/motion.md).
  double following_error_rad = 0.02;
  /// Ask for SCHED_FIFO at this priority for the loop thread (1..99); 0
  /// keeps the default scheduler.
  int realtime_priority = 50;
  /// How fast the speed override may change the running motion.
  SpeedOverrideOptions speed_override;
  /// Called first on the loop thread (tests count allocations from there).
  std::function<void()> on_loop_thread_start;

  absl::Status Validate() const;
};

/// What the loop published at the end of its latest cycle.
struct ControllerSnapshot {
  int64_t time_ns = 0;
  uint64_t cycle = 0;
  ControllerState state = ControllerState::kDisabled;
  ControllerFault fault = ControllerFault::kNone;
  uint32_t fault_word = 0;
  bool enabled = false;
  bool referenced = false;
  /// Whether this cycle's feedback was good. When false (lost feedback),
  /// `measured*` are the last good values, read at measured_time_ns.
  bool feedback_valid = false;
  int64_t measured_time_ns = 0;
  JointAngles measured;
  JointRates measured_velocity;
  JointAngles commanded;
  JointRates commanded_velocity;
  ToolPoint commanded_tool;  ///< Valid while a motion runs.
  ToolVelocity commanded_tool_velocity;
  bool has_commanded_tool = false;
  double following_error_rad = 0.0;
  uint64_t active_motion_id = 0;
  uint64_t last_motion_id = 0;
  /// A jog runs (MOVING), or brakes at its end (STOPPING).
  uint64_t active_jog_id = 0;
  /// The constraint a running jog is held at, or "".
  const char* jog_hold = "";
  /// The operator's speed override (0..1) and the scale the running motion
  /// has reached on its way there.
  double speed_override = 1.0;
  double effective_speed_override = 1.0;
};

class Controller {
 public:
  /// @pre options.Validate().ok(); backend opened; both outlive this.
  Controller(const ControllerOptions& options, Backend* backend,
             const Clock* clock);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// Runs RunCycle on a thread at cycle_hz (absolute-time sleeps on the
  /// steady clock), SCHED_FIFO when permitted.
  void Start();
  /// Stops the thread (after a category 1 stop when moving). Idempotent.
  void Shutdown();
  /// "SCHED_FIFO priority 50" or why not ("default scheduler: EPERM ...").
  std::string realtime_report() const;
  /// Whether the loop thread runs under SCHED_FIFO (false before Start()).
  bool realtime() const { return realtime_.load(std::memory_order_acquire); }
  LoopTiming loop_timing() const;
  /// Entries into FAULT since construction with this cause (metrics).
  /// Any thread.
  uint64_t fault_count(ControllerFault fault) const {
    return fault_counts_[static_cast<size_t>(fault)].load(
        std::memory_order_relaxed);
  }

  /// One cycle now. Tests call it with a SteppedClock instead of Start().
  void RunCycle();

  // --- Service side (any thread; none waits for the loop). ---

  /// Powers the drives; the loop then adopts the measured position as the
  /// setpoint (bumpless) and goes IDLE. OK when already enabled.
  /// @return FAILED_PRECONDITION in FAULT, while stopping, or when the
  ///   backend refuses (message says why).
  absl::Status Enable();
  /// Category 1 stop.
  void Disable() { RequestStop(StopCategory::kCategory1); }
  /// In FAULT: clears the backend's latched faults; the loop then goes
  /// DISABLED. @return FAILED_PRECONDITION if not in FAULT or a fault
  ///   persists.
  absl::Status ResetFaults();
  /// Lock-free; read by the loop on its next cycle. Every request also
  /// advances the stop epoch, which cancels any motion planned before it
  /// (Motion::stop_epoch). @return the epoch after this request.
  uint64_t RequestStop(
      StopCategory category,
      MotionEndReason reason = MotionEndReason::kStopRequested);
  /// The number of the loop's latest cycle to start (lock-free). Read right
  /// after RequestStop, the stop is taken by this cycle or the next one:
  /// MotionStatus.stop_cycle is at most one more (the Stop RPC reports it).
  uint64_t started_cycle() const {
    return started_cycle_.load(std::memory_order_acquire);
  }
  /// The current stop epoch: give it to a Motion planned now.
  uint64_t stop_epoch() const {
    return stop_epoch_.load(std::memory_order_acquire);
  }
  /// Hands over a motion; the loop starts it on its next cycle if it is
  /// IDLE at the trajectory's start, referenced, and before the start
  /// deadline, else marks it kRejected. The controller keeps it alive.
  /// @return FAILED_PRECONDITION when another motion is waiting to start.
  absl::Status Submit(std::shared_ptr<Motion> motion);
  /// Hands over a jog; the loop starts it on its next cycle under the same
  /// conditions as a motion (IDLE, referenced, lease, no stop since it was
  /// made), else finishes it with kNotReady or kLeaseLapsed. While it runs,
  /// each cycle steps its JogMotion toward the session's command; a command
  /// older than the timeout, End(), a stop or a lease lapse brake it to
  /// rest (category 1 then powers off), a fault ends it at once. The
  /// controller keeps it alive. @pre jog->Command() called once (it arms
  /// the deadman). @return FAILED_PRECONDITION while another jog runs.
  absl::Status SubmitJog(std::shared_ptr<JogSession> jog);
  /// Time after which a running motion is stopped (category 2, reason
  /// kLeaseLapsed), and a waiting one is rejected; 0 = no deadline.
  void SetLeaseDeadline(int64_t deadline_ns) {
    lease_deadline_ns_.store(deadline_ns, std::memory_order_release);
  }
  /// Which lease is live (changes on every acquire and release): a motion
  /// started under another generation is stopped or rejected.
  void SetLeaseGeneration(uint64_t generation) {
    lease_generation_.store(generation, std::memory_order_release);
  }
  /// Speed override for programmed motions, a fraction in [0, 1]: the
  /// running motion follows it smoothly (SpeedOverrideGovernor); stops,
  /// brakes and jogs are not scaled. Lock-free.
  /// @return INVALID_ARGUMENT outside [0, 1] (message names the value).
  absl::Status SetSpeedOverride(double fraction);
  double speed_override() const {
    return speed_override_.load(std::memory_order_acquire);
  }
  ControllerSnapshot Snapshot() const;
  double period_s() const { return 1.0 / options_.cycle_hz; }
  const Clock& clock() const { return *clock_; }

 private:
  struct Brake {
    JerkProfile profile;
    int section = 0;
    int64_t t0_ns = 0;  // trajectory time the brake began
    bool disable_after = false;
    MotionEndReason reason = MotionEndReason::kStopRequested;
  };
  void EnterFault(ControllerFault fault, const JointState& js, bool have_js,
                  int64_t now_ns);
  // A refused setpoint write: FAULT, named by the drive's fault word if a
  // read after the refusal shows one (kBackendFault), else kWriteFailed.
  void EnterWriteFault(const JointState& js, bool have_js, int64_t now_ns);
  void FinishActive(MotionOutcome outcome, MotionEndReason reason,
                    int64_t now_ns);
  void BeginBrake(StopCategory category, MotionEndReason reason);
  void TakeNewMotion(int64_t now_ns);
  void TakeNewJog(int64_t now_ns);
  // Ends the running jog's command phase: it brakes to rest.
  void EndJog(JogEndReason reason, bool disable_after);
  void FinishJog(JogEndReason reason);
  // The running jog's setpoint; true when it has come to rest after its end.
  bool JogSetpoint(int64_t now_ns, JointSetpoint* sp);
  bool ComputeSetpoint(int64_t now_ns, JointSetpoint* sp);
  // The running motion's path state with the speed override applied.
  PathState ExecutedState(const Trajectory& traj) const;
  void Publish(int64_t now_ns, const JointState& js, bool have_js);
  // A cycle `gap_ns` after the previous one (late): sets the run-on
  // allowance of the following-error check.
  void NoteLateCycle(int64_t now_ns, int64_t gap_ns);
  void ThreadMain();

  const ControllerOptions options_;
  Backend* const backend_;
  const Clock* const clock_;
  const int64_t period_ns_;

  // Loop-owned state.
  ControllerState state_ = ControllerState::kDisabled;
  ControllerFault fault_ = ControllerFault::kNone;
  uint32_t fault_word_ = 0;
  JointAngles hold_;
  JointSetpoint last_setpoint_;
  TrajectorySample sample_;
  bool has_sample_ = false;
  Motion* active_ = nullptr;
  int64_t motion_t0_ns_ = 0;        // wall time the motion started
  int64_t trajectory_time_ns_ = 0;  // wall time since it started (brakes)
  double plan_time_s_ = 0.0;        // time along its plan (override-scaled)
  SpeedOverrideGovernor override_;
  int64_t last_cycle_ns_ = 0;  // wall time of the previous cycle
  PathState path_state_;
  Brake brake_{JerkProfile::Brake(0.0, 0.0, 0.0, {1.0, 1.0, 1.0})};
  bool braking_ = false;
  JogSession* jog_ = nullptr;
  JogEndReason jog_end_ = JogEndReason::kNone;  // kNone: still commanded
  bool jog_disable_after_ = false;
  double following_error_rad_ = 0.0;
  // What the drives may have run on during the latest late cycles, allowed
  // in the following-error check until run_on_until_ns_.
  JointAngles run_on_rad_;
  int64_t run_on_until_ns_ = 0;
  uint64_t cycle_ = 0;
  uint64_t motion_cycle_ = 0;
  uint64_t last_motion_id_ = 0;
  bool enabled_ = false;

  // Requests from service threads.
  std::atomic<int> stop_request_{-1};  // category | reason << 8, -1 none
  std::atomic<int64_t> enable_request_ns_{0};  // when Enable powered them
  std::atomic<uint64_t> stop_epoch_{0};
  std::atomic<uint64_t> started_cycle_{0};  // cycle_, at each cycle's start
  std::atomic<uint64_t> lease_generation_{0};
  std::atomic<bool> reset_request_{false};
  std::atomic<Motion*> mailbox_{nullptr};
  std::atomic<int64_t> lease_deadline_ns_{0};
  std::atomic<double> speed_override_{1.0};
  std::mutex submit_mu_;  // service side only: keeps motions alive
  std::shared_ptr<Motion> kept_[2];
  std::atomic<JogSession*> jog_mailbox_{nullptr};
  std::shared_ptr<JogSession> kept_jog_[2];

  // Published state.
  mutable std::mutex snapshot_mu_;  // the loop only try_locks it
  ControllerSnapshot snapshot_;
  std::atomic<int> published_state_{
      static_cast<int>(ControllerState::kDisabled)};

  // Real-time thread.
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::string realtime_report_ = "not started";
  std::atomic<bool> realtime_{false};
  LatenessHistogram lateness_;
  // Indexed by ControllerFault; written by the loop only.
  std::array<std::atomic<uint64_t>, 8> fault_counts_{};
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_CONTROLLER_H_
