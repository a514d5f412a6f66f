#include "d2delta/core/motion.h"

#include <algorithm>
#include <utility>

namespace d2delta::core {

const char* ToString(MotionOutcome o) {
  switch (o) {
    case MotionOutcome::kQueued:
      return "queued";
    case MotionOutcome::kRunning:
      return "running";
    case MotionOutcome::kSucceeded:
      return "succeeded";
    case MotionOutcome::kStopped:
      return "stopped";
    case MotionOutcome::kPreempted:
      return "preempted";
    case MotionOutcome::kAborted:
      return "aborted";
    case MotionOutcome::kRejected:
      return "rejected";
  }
  return "unknown";
}

const char* ToString(MotionEndReason r) {
  switch (r) {
    case MotionEndReason::kNone:
      return "none";
    case MotionEndReason::kCompleted:
      return "completed";
    case MotionEndReason::kStopRequested:
      return "stop requested";
    case MotionEndReason::kLeaseLapsed:
      return "lease lapsed";
    case MotionEndReason::kLeaseTaken:
      return "lease taken";
    case MotionEndReason::kPreempted:
      return "preempted by a newer motion";
    case MotionEndReason::kFault:
      return "fault";
    case MotionEndReason::kDeadlineExceeded:
      return "start deadline passed before the controller could start it";
    case MotionEndReason::kNotReady:
      return "controller not ready (not idle, not referenced, or not at the "
             "start)";
  }
  return "unknown";
}

Motion::Motion(uint64_t id, std::shared_ptr<const Trajectory> trajectory,
               int64_t start_deadline_ns, size_t record_capacity,
               int record_every, uint64_t stop_epoch, uint64_t lease_generation)
    : id_(id),
      trajectory_(std::move(trajectory)),
      start_deadline_ns_(start_deadline_ns),
      stop_epoch_(stop_epoch),
      lease_generation_(lease_generation),
      record_every_(record_every < 1 ? 1 : record_every),
      record_(record_capacity) {}

void Motion::MarkStarted(int64_t now_ns) {
  started_ns_.store(now_ns, std::memory_order_release);
  outcome_.store(MotionOutcome::kRunning, std::memory_order_release);
}

void Motion::Finish(MotionOutcome outcome, MotionEndReason reason,
                    int64_t now_ns, uint32_t fault_word) {
  ended_ns_.store(now_ns, std::memory_order_release);
  fault_word_.store(fault_word, std::memory_order_release);
  end_reason_.store(reason, std::memory_order_release);
  // Last: a waiter that sees a final outcome sees everything above.
  outcome_.store(outcome, std::memory_order_release);
}

void Motion::Record(const RecordSample& sample, uint64_t cycle_index) {
  if (cycle_index % static_cast<uint64_t>(record_every_) != 0) return;
  const size_t n = record_size_.load(std::memory_order_relaxed);
  if (n >= record_.size()) {
    record_truncated_.store(true, std::memory_order_release);
    return;
  }
  record_[n] = sample;
  record_size_.store(n + 1, std::memory_order_release);
}

void Motion::SetOutputEvents(std::vector<OutputEvent> events) {
  std::stable_sort(
      events.begin(), events.end(),
      [](const OutputEvent& a, const OutputEvent& b) { return a.s < b.s; });
  events_ = std::move(events);
  fired_ns_ = std::make_unique<std::atomic<int64_t>[]>(events_.size());
  for (size_t i = 0; i < events_.size(); ++i) fired_ns_[i].store(-1);
  next_event_ = 0;
}

void Motion::FireEventsUpTo(double s, int64_t t_ns, Backend* backend) {
  while (next_event_ < events_.size() && events_[next_event_].s <= s) {
    const OutputEvent& e = events_[next_event_];
    // The index was checked when the motion was made: on the loop a
    // failure can only be the backend's, and the time is noted anyway (the
    // state's fault word tells the rest).
    (void)backend->SetDigitalOutput(e.output, e.value);
    fired_ns_[next_event_].store(t_ns, std::memory_order_release);
    ++next_event_;
  }
}

void Motion::NoteFollowingError(double error_rad) {
  if (error_rad > max_following_error_rad_.load(std::memory_order_relaxed)) {
    max_following_error_rad_.store(error_rad, std::memory_order_release);
  }
}

}  // namespace d2delta::core
