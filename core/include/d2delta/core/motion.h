#ifndef D2DELTA_CORE_MOTION_H_
#define D2DELTA_CORE_MOTION_H_

/// @file
/// One motion handed to the controller: the validated trajectory, its
/// start deadline, and what happened to it (outcome, times, the execution
/// record). Shared between the service threads (which create, wait on and
/// read it) and the control loop (which runs it). The loop writes only
/// atomics and the preallocated record, so it never allocates or locks.

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "absl/types/span.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/trajectory.h"
#include "d2delta/core/types.h"

namespace d2delta::core {

enum class MotionOutcome : uint8_t {
  kQueued,     ///< Handed over, not started yet.
  kRunning,    ///< Moving (or braking).
  kSucceeded,  ///< Reached the end of the trajectory.
  kStopped,    ///< Ended early by a stop (request or lease lapse).
  kPreempted,  ///< Ended early for a newer motion.
  kAborted,    ///< Ended by a fault (backend, following error).
  kRejected,   ///< Never started (deadline passed, controller not ready).
};
const char* ToString(MotionOutcome outcome);
inline bool IsFinal(MotionOutcome o) {
  return o != MotionOutcome::kQueued && o != MotionOutcome::kRunning;
}

/// IEC 60204-1 stop categories.
enum class StopCategory : uint8_t {
  kCategory0 = 0,  ///< Remove power at once.
  kCategory1 = 1,  ///< Controlled stop on the path, then remove power.
  kCategory2 = 2,  ///< Controlled stop on the path, power stays on.
};

/// Why a motion ended (numbers on the loop; words off it).
enum class MotionEndReason : uint8_t {
  kNone,
  kCompleted,
  kStopRequested,
  kLeaseLapsed,
  kPreempted,
  kFault,
  kDeadlineExceeded,
  kNotReady,    ///< Not idle, not referenced, or not at the start.
  kLeaseTaken,  ///< An admin took the lease over (LeaseManager::TakeOver).
};
const char* ToString(MotionEndReason reason);

/// One control cycle of a motion: what was commanded (with the path state,
/// from which the full planned sample is recomputed off the loop) and what
/// was measured.
struct RecordSample {
  int64_t t_ns = 0;  ///< Since the motion started.
  PathState path;
  JointAngles commanded;
  JointRates commanded_velocity;
  JointAngles measured;
  JointRates measured_velocity;
  uint8_t braking = 0;  ///< 1 while stopping.
};

/// A digital output set when the path passes an arc length.
struct OutputEvent {
  double s = 0.0;  ///< Path parameter where it fires (mm of tool path).
  int output = 0;  ///< Digital output index (backend capabilities).
  bool value = true;
};

class Motion {
 public:
  /// @param record_capacity samples preallocated for the execution record;
  ///   the loop records every `record_every`-th cycle until it is full.
  /// @pre trajectory != nullptr; record_every >= 1.
  /// @param stop_epoch Controller::stop_epoch() when it was planned: a stop
  ///   after that cancels it. @param lease_generation the lease it runs under.
  Motion(uint64_t id, std::shared_ptr<const Trajectory> trajectory,
         int64_t start_deadline_ns, size_t record_capacity, int record_every,
         uint64_t stop_epoch = 0, uint64_t lease_generation = 0);

  uint64_t id() const { return id_; }
  const Trajectory& trajectory() const { return *trajectory_; }
  std::shared_ptr<const Trajectory> shared_trajectory() const {
    return trajectory_;
  }
  int64_t start_deadline_ns() const { return start_deadline_ns_; }
  uint64_t stop_epoch() const { return stop_epoch_; }
  uint64_t lease_generation() const { return lease_generation_; }

  MotionOutcome outcome() const {
    return outcome_.load(std::memory_order_acquire);
  }
  MotionEndReason end_reason() const {
    return end_reason_.load(std::memory_order_acquire);
  }
  int64_t started_ns() const {
    return started_ns_.load(std::memory_order_acquire);
  }
  int64_t ended_ns() const { return ended_ns_.load(std::memory_order_acquire); }
  uint32_t fault_word() const {
    return fault_word_.load(std::memory_order_acquire);
  }
  /// Largest |measured - commanded| of either joint while it ran (rad).
  double max_following_error_rad() const {
    return max_following_error_rad_.load(std::memory_order_acquire);
  }
  /// The samples recorded so far (safe while it runs: the loop publishes
  /// each sample before counting it).
  absl::Span<const RecordSample> record() const {
    return absl::MakeConstSpan(record_.data(),
                               record_size_.load(std::memory_order_acquire));
  }
  /// Controller cycle in which a stop began braking this motion (0: none).
  uint64_t stop_cycle() const {
    return stop_cycle_.load(std::memory_order_acquire);
  }
  int record_every() const { return record_every_; }

  /// Path-synchronised outputs, sorted by s (equal s: in the given order).
  /// @pre called before the motion is submitted; indices valid for the
  ///   backend (the loop does not check them).
  void SetOutputEvents(std::vector<OutputEvent> events);
  absl::Span<const OutputEvent> output_events() const { return events_; }
  /// When output event `i` fired, ns since the motion started (-1: not).
  int64_t event_fired_ns(size_t i) const {
    return fired_ns_[i].load(std::memory_order_acquire);
  }
  /// The loop's side: fires, in order, the events up to path parameter `s`
  /// through `backend` and notes `t_ns` (since start). No allocation.
  void FireEventsUpTo(double s, int64_t t_ns, Backend* backend);
  bool record_truncated() const {
    return record_truncated_.load(std::memory_order_acquire);
  }
  /// How far it got: the path parameter s (mm, or rad for joint lines; 0
  /// before it started) and the plan time executed (s), as of the last
  /// cycle that ran it.
  double progress_s() const {
    return progress_s_.load(std::memory_order_acquire);
  }
  double progress_time_s() const {
    return progress_time_s_.load(std::memory_order_acquire);
  }
  /// Asks the loop to stop this motion and no other (CancelMotion): a stop
  /// of `category` if it runs when the loop next looks, a rejection if it
  /// is still waiting to start, nothing if it has ended. A stronger
  /// (lower-numbered) request is never weakened. Any thread; lock-free.
  void RequestCancel(StopCategory category) {
    const int want = static_cast<int>(category);
    int current = cancel_.load(std::memory_order_acquire);
    while ((current < 0 || want < current) &&
           !cancel_.compare_exchange_weak(current, want,
                                          std::memory_order_acq_rel)) {
    }
  }
  /// Whether a cancel was requested (the loop has not necessarily seen it).
  bool cancel_requested() const {
    return cancel_.load(std::memory_order_acquire) >= 0;
  }
  /// The loop's side: the requested cancel's category, taken once (-1: none).
  int TakeCancel() { return cancel_.exchange(-1, std::memory_order_acq_rel); }
  /// Whether a speed override of 0 holds it on its path (the last cycle).
  bool held() const { return held_.load(std::memory_order_acquire); }
  /// The loop's side (no allocation): after each cycle that ran it.
  void NoteProgress(double s, double plan_time_s, bool held) {
    progress_s_.store(s, std::memory_order_release);
    progress_time_s_.store(plan_time_s, std::memory_order_release);
    held_.store(held, std::memory_order_release);
  }

  // The loop's side (no allocation).
  void MarkStarted(int64_t now_ns);
  void Finish(MotionOutcome outcome, MotionEndReason reason, int64_t now_ns,
              uint32_t fault_word);
  void Record(const RecordSample& sample, uint64_t cycle_index);
  void NoteFollowingError(double error_rad);
  void MarkStopping(uint64_t cycle) {
    stop_cycle_.store(cycle, std::memory_order_release);
  }

 private:
  const uint64_t id_;
  const std::shared_ptr<const Trajectory> trajectory_;
  const int64_t start_deadline_ns_;
  const uint64_t stop_epoch_;
  const uint64_t lease_generation_;
  const int record_every_;
  std::vector<RecordSample> record_;  // sized once, never resized
  std::atomic<size_t> record_size_{0};
  std::atomic<bool> record_truncated_{false};
  std::atomic<MotionOutcome> outcome_{MotionOutcome::kQueued};
  std::atomic<MotionEndReason> end_reason_{MotionEndReason::kNone};
  std::atomic<int64_t> started_ns_{0};
  std::atomic<int64_t> ended_ns_{0};
  std::atomic<uint32_t> fault_word_{0};
  std::atomic<double> max_following_error_rad_{0.0};
  std::atomic<uint64_t> stop_cycle_{0};
  std::atomic<double> progress_s_{0.0};
  std::atomic<double> progress_time_s_{0.0};
  std::atomic<bool> held_{false};
  std::atomic<int> cancel_{-1};
  std::vector<OutputEvent> events_;
  std::unique_ptr<std::atomic<int64_t>[]> fired_ns_;
  size_t next_event_ = 0;  // the loop's
};

}  // namespace d2delta::core

#endif  // D2DELTA_CORE_MOTION_H_
