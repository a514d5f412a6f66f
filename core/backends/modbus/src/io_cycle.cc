// The Modbus backend's I/O thread: one bus cycle at bus_cycle_hz reads
// each drive's feedback, latches faults, steps the drives' CiA 402
// sequencers and writes setpoint and controlword. Bus I/O happens without
// mu_; the decisions and what the callers see are exchanged under it.

#include <modbus/modbus.h>
#include <pthread.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "d2delta/modbus/cia402.h"
#include "d2delta/util/error_info.h"
#include "modbus_backend_impl.h"

namespace d2delta::modbus::internal {

using cia402::State;
using core::kFaultCommTimeout;

namespace {

bool Faulted(State s) {
  return s == State::kFault || s == State::kFaultReactionActive;
}

int32_t ClampToI32(double v) {
  if (!(v == v)) return 0;  // NaN
  const double lo = std::numeric_limits<int32_t>::min();
  const double hi = std::numeric_limits<int32_t>::max();
  return static_cast<int32_t>(std::llround(std::clamp(v, lo, hi)));
}

}  // namespace

void ModbusBackend::IoThread() {
  pthread_setname_np(pthread_self(), "d2modbus-io");
  int64_t next_ns = SteadyNowNs();
  while (true) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (stop_io_) break;
    }
    const int64_t t0 = SteadyNowNs();
    IoCycle();
    const int64_t t1 = SteadyNowNs();
    log_.RecordCycle(static_cast<double>(t1 - t0) * 1e-9);
    next_ns += period_ns_;
    if (next_ns < t1) next_ns = t1;  // late: no burst to catch up
    std::unique_lock<std::mutex> lock(mu_);
    io_cv_.wait_until(lock,
                      std::chrono::steady_clock::time_point(
                          std::chrono::nanoseconds(next_ns)),
                      [&] { return stop_io_; });
    if (stop_io_) break;
  }
  cv_.notify_all();
}

void ModbusBackend::IoCycle() {
  Goal goal_hint;
  bool start_reset = false, retry_homing = false;
  uint64_t reset_seq = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    goal_hint = goal_;
    if (!job_.active && reset_requested_ != reset_done_) {
      start_reset = true;
      reset_seq = reset_requested_;
    }
    if (enable_seen_ != enable_seq_) {
      enable_seen_ = enable_seq_;
      retry_homing = true;
    }
  }
  if (retry_homing) {
    for (DriveIo& d : io_) d.sequencer->RetryHoming();
  }
  if (start_reset) StartReset(reset_seq, goal_hint);

  for (DriveIo& d : io_) ReadDrive(&d, goal_hint);

  // Decide with the latest commands; faults take effect in this cycle.
  Goal goal;
  core::JointSetpoint setpoint;
  bool setpoint_valid;
  uint32_t outputs;
  {
    std::lock_guard<std::mutex> lock(mu_);
    PublishReads();
    EvaluateFaults(clock_->NowNs());
    goal = goal_;
    setpoint = setpoint_;
    setpoint_valid = setpoint_valid_ && enabled_;
    outputs = outputs_;
  }
  // Digital outputs: only on a change (or after a (re)connect), whatever
  // the power state (a gripper may have to open with the drives off).
  if (options_.digital_outputs.count > 0) {
    DriveIo& d = io_[static_cast<size_t>(options_.digital_outputs.drive)];
    if (d.read_ok && d.outputs_written != static_cast<int64_t>(outputs)) {
      if (d.channel->WriteDigitalOutputs(outputs)) {
        d.outputs_written = outputs;
      } else {
        RequestFailed(&d);
      }
    }
  }
  std::array<SequencerOutput, 2> out;
  for (DriveIo& d : io_) {
    if (!d.read_ok) {
      d.ready = false;
      continue;
    }
    SequencerInput in;
    in.goal = goal;
    in.statusword = d.statusword;
    in.mode_display = d.mode_display;
    in.fault_reset = job_.active;
    out[d.index] = d.sequencer->Step(in);
    if (out[d.index].homing_finished) {
      // The drive re-zeroed its counter: unwrap from the new value.
      d.unwrapper.Reset();
      d.counts = d.unwrapper.Update(d.raw_position);
    }
    WriteDrive(&d, out[d.index], setpoint, setpoint_valid);
  }

  {
    std::lock_guard<std::mutex> lock(mu_);
    for (DriveIo& d : io_) {
      DriveView& v = view_[d.index];
      const HomingState before = v.homing;
      v.homing = d.sequencer->homing();
      if (v.homing == HomingState::kFailed && before != HomingState::kFailed) {
        ++v.homing_failures;
      }
      v.ready = d.ready;
      v.referenced = d.sequencer->homed() && v.read_ns != 0;
      v.connected = d.link->connected();
    }
    enabled_ = goal_ == Goal::kEnabled && latched_ == 0 && view_[0].ready &&
               view_[1].ready;
    if (!enabled_) setpoint_valid_ = false;
    FinishResetIfDue(clock_->NowNs());
  }
  cv_.notify_all();
}

void ModbusBackend::ReadDrive(DriveIo* d, Goal goal_hint) {
  d->read_ok = false;
  if (d->link == nullptr || !d->link->connected()) return;
  DriveChannel& ch = *d->channel;
  uint16_t statusword = 0;
  uint32_t raw = 0;
  int32_t velocity = 0;
  if (!ch.ReadStatusword(&statusword) || !ch.ReadPositionActual(&raw) ||
      !ch.ReadVelocityActual(&velocity)) {
    RequestFailed(d);
    return;
  }
  d->mode_display = -1;
  // The mode matters while enabling (and homing).
  if (goal_hint == Goal::kEnabled && !d->ready &&
      !ch.ReadModesDisplay(&d->mode_display)) {
    RequestFailed(d);
    return;
  }
  const auto& estop = options_.emergency_stop_input;
  if (estop.has_value() && estop->drive == d->index &&
      !ch.ReadDigitalInputs(&d->digital_inputs)) {
    RequestFailed(d);
    return;
  }
  const bool faulted = Faulted(cia402::Decode(statusword));
  if (faulted || ++d->cycles_since_error_code >= kErrorCodeEveryCycles ||
      d->read_ns == 0) {
    uint16_t code = 0;
    if (!ch.ReadErrorCode(&code)) {
      RequestFailed(d);
      return;
    }
    d->error_code = code;
    d->cycles_since_error_code = 0;
    log_.SetDriveErrorCode(d->index, code);
  }
  d->statusword = statusword;
  d->raw_position = raw;
  d->counts = d->unwrapper.Update(raw);
  d->velocity_counts_per_s = velocity;
  d->read_ok = true;
  d->read_ns = clock_->NowNs();
}

void ModbusBackend::RequestFailed(DriveIo* d) {
  d->read_ok = false;
  if (IsConnectionLost(d->channel->last_errno())) {
    // Closed until ResetFaults reconnects (only while disabled).
    d->link->Disconnect();
    d->ready = false;
  }
}

void ModbusBackend::WriteDrive(DriveIo* d, const SequencerOutput& out,
                               const core::JointSetpoint& sp,
                               bool setpoint_valid) {
  DriveChannel& ch = *d->channel;
  if (out.latch_hold) d->hold_counts = d->counts;
  if (out.write_target) {
    int64_t target = d->hold_counts;
    int32_t velocity = 0;
    if (out.ready && setpoint_valid) {
      const AxisScaling& scaling = d->options->scaling;
      const double rad =
          d->index == 0 ? sp.position.theta1_rad : sp.position.theta4_rad;
      const double rad_per_s = d->index == 0
                                   ? sp.velocity_feedforward.theta1_rad_per_s
                                   : sp.velocity_feedforward.theta4_rad_per_s;
      target = scaling.RadToCounts(rad);
      velocity = ClampToI32(scaling.RadPerSecondToCountsPerSecond(rad_per_s));
      d->hold_counts = target;  // a later hold keeps the last command
    }
    if (!ch.WriteTargetPosition(WrapCounts(target)) ||
        !ch.WriteVelocityOffset(velocity)) {
      RequestFailed(d);
      return;
    }
  }
  if (out.mode != d->mode_written) {
    if (out.mode == cia402::kModeHoming &&
        !ch.WriteHomingMethod(static_cast<int8_t>(d->options->homing_method))) {
      RequestFailed(d);
      return;
    }
    if (!ch.WriteModesOfOperation(out.mode)) {
      RequestFailed(d);
      return;
    }
    d->mode_written = out.mode;
  }
  if (out.controlword != d->controlword_written ||
      ++d->cycles_since_controlword >= kControlwordRefreshCycles) {
    if (!ch.WriteControlword(out.controlword)) {
      d->controlword_written = -1;
      RequestFailed(d);
      return;
    }
    d->controlword_written = out.controlword;
    d->cycles_since_controlword = 0;
  }
  d->ready = out.ready;
}

void ModbusBackend::StartReset(uint64_t seq, Goal goal) {
  job_ = ResetJob{};
  job_.active = true;
  job_.seq = seq;
  job_.start_ns = clock_->NowNs();
  job_.start_steady_ns = SteadyNowNs();
  if (goal == Goal::kEnabled) return;  // reconnect only while disabled
  for (const auto& link : links_) {
    if (link->connected()) continue;
    std::string who;
    for (const DriveIo& d : io_) {
      if (d.link == link.get())
        absl::StrAppend(&who, who.empty() ? "" : "+", d.name);
    }
    if (const int e = link->Connect(); e != 0) {
      job_.reconnect_error =
          absl::StrCat(who, ": cannot reconnect to ", link->endpoint(), " (",
                       link->transport(), "): ", modbus_strerror(e));
      log_.RecordOtherError(job_.reconnect_error);
      continue;
    }
    bool configured = true;
    for (DriveIo& d : io_) {
      if (d.link != link.get()) continue;
      if (!ConfigureDrive(&d)) {
        configured = false;
        job_.reconnect_error =
            absl::StrCat("reconnected, but cannot configure the drive: ",
                         d.channel->last_error());
        RequestFailed(&d);
        break;
      }
    }
    if (configured) log_.RecordReconnect();
  }
}

void ModbusBackend::PublishReads() {
  for (const DriveIo& d : io_) {
    DriveView& v = view_[d.index];
    v.connected = d.link != nullptr && d.link->connected();
    if (!d.read_ok) continue;
    const AxisScaling& scaling = d.options->scaling;
    v.position_rad = scaling.CountsToRad(d.counts);
    v.velocity_rad_per_s = scaling.CountsPerSecondToRadPerSecond(
        static_cast<double>(d.velocity_counts_per_s));
    v.read_ns = d.read_ns;
    v.statusword = d.statusword;
    v.error_code = d.error_code;
    v.referenced = d.sequencer->homed();
    const auto& estop = options_.emergency_stop_input;
    if (estop.has_value() && estop->drive == d.index) {
      const bool high = ((d.digital_inputs >> estop->bit) & 1u) != 0;
      estop_input_active_ = high != estop->active_low;
    }
  }
}

void ModbusBackend::EvaluateFaults(int64_t now_ns) {
  bool dropped = false;
  bool powered = false;
  bool at_rest = true;  // every drive read, unpowered or quick-stopped still
  if (estop_input_active_) latched_ |= core::kFaultEmergencyStop;
  for (const DriveIo& d : io_) {
    if (!d.read_ok) at_rest = false;
    const DriveView& v = view_[d.index];
    if (!v.connected || Stale(v, now_ns)) latched_ |= kFaultCommTimeout;
    if (!d.read_ok) continue;
    const State s = cia402::Decode(d.statusword);
    if (Faulted(s)) latched_ |= DriveFaultBit(d.index);
    // A quick stop nobody asked for: an enabled drive stopped by itself.
    if (s == State::kQuickStopActive && enabled_) {
      latched_ |= DriveFaultBit(d.index);
    }
    if (enabled_ && s != State::kOperationEnabled) dropped = true;
    powered |= cia402::PowerOn(s);
    if (cia402::PowerOn(s) &&
        !(s == State::kQuickStopActive &&
          (d.statusword & cia402::kStatusTargetReached) != 0)) {
      at_rest = false;
    }
  }
  if ((latched_ != 0 || dropped) && goal_ == Goal::kEnabled) {
    // A drive is gone or the emergency stop is pressed: the drives brake on
    // their quick-stop ramps.
    BeginQuickStop();
  } else if (goal_ == Goal::kQuickStop &&
             (!powered || at_rest ||
              SteadyNowNs() - quick_stop_since_ns_ > kQuickStopHoldNs)) {
    goal_ = Goal::kDisabled;
  }
}

void ModbusBackend::BeginQuickStop() {
  goal_ = Goal::kQuickStop;
  quick_stop_since_ns_ = SteadyNowNs();
  enabled_ = false;
  setpoint_valid_ = false;
}

void ModbusBackend::FinishResetIfDue(int64_t now_ns) {
  if (!job_.active) return;
  ++job_.cycles;
  bool good[2];
  bool all_good = true;
  for (int i = 0; i < 2; ++i) {
    const DriveView& v = view_[i];
    good[i] = v.connected && v.read_ns >= job_.start_ns && !Stale(v, now_ns) &&
              !Faulted(cia402::Decode(v.statusword));
    all_good &= good[i];
  }
  if (job_.cycles < kResetMinCycles ||
      (!all_good && SteadyNowNs() - job_.start_steady_ns < kResetWindowNs)) {
    return;
  }
  bool comm_ok = true;
  for (int i = 0; i < 2; ++i) {
    const DriveView& v = view_[i];
    if (good[i]) latched_ &= ~DriveFaultBit(i);
    comm_ok &= v.connected && v.read_ns >= job_.start_ns && !Stale(v, now_ns);
  }
  if (comm_ok) latched_ &= ~kFaultCommTimeout;
  if (!estop_input_active_) latched_ &= ~core::kFaultEmergencyStop;
  if (latched_ == 0) {
    reset_result_ = absl::OkStatus();
  } else {
    std::string message =
        absl::StrCat("fault persists: ", core::FaultWordToString(latched_),
                     ": ", DescribeProblems(now_ns));
    if (!job_.reconnect_error.empty()) {
      absl::StrAppend(&message, " (", job_.reconnect_error, ")");
    }
    reset_result_ =
        util::Error(absl::FailedPreconditionError(message),
                    (latched_ & core::kFaultEmergencyStop) != 0
                        ? util::kReasonEmergencyStopActive
                        : util::kReasonFaultPersists,
                    {{util::kMetaFaultWord, absl::StrCat(latched_)}});
  }
  reset_done_ = job_.seq;
  job_.active = false;
}

}  // namespace d2delta::modbus::internal
