// The Modbus backend's caller side: construction, Open/Close, and the
// Backend methods. The I/O thread is in io_cycle.cc.

#include "d2delta/modbus/modbus_backend.h"

#include <modbus/modbus.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/modbus/cia402.h"
#include "d2delta/util/error_info.h"
#include "modbus_backend_impl.h"

namespace d2delta::modbus {

std::unique_ptr<core::Backend> NewModbusBackend(
    const ModbusBackendOptions& options, const core::Clock* clock) {
  return std::make_unique<internal::ModbusBackend>(options, clock);
}

bool GetBusDiagnostics(const core::Backend& backend, BusDiagnostics* out) {
  const core::BusDiagnosticsSource* source = backend.diagnostics();
  if (source == nullptr) return false;
  *out = source->ReadBusDiagnostics();
  return true;
}

namespace internal {

using cia402::State;
using core::kFaultCommTimeout;

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

namespace {

std::chrono::steady_clock::time_point SteadyAfter(int64_t ns) {
  return std::chrono::steady_clock::now() + std::chrono::nanoseconds(ns);
}

bool Finite(const core::JointSetpoint& sp) {
  return std::isfinite(sp.position.theta1_rad) &&
         std::isfinite(sp.position.theta4_rad) &&
         std::isfinite(sp.velocity_feedforward.theta1_rad_per_s) &&
         std::isfinite(sp.velocity_feedforward.theta4_rad_per_s);
}

bool Faulted(uint16_t statusword) {
  const State s = cia402::Decode(statusword);
  return s == State::kFault || s == State::kFaultReactionActive;
}

std::string Ms(int64_t ns) {
  return absl::StrFormat("%.6g ms", static_cast<double>(ns) * 1e-6);
}

}  // namespace

ModbusBackend::ModbusBackend(const ModbusBackendOptions& options,
                             const core::Clock* clock)
    : options_(options),
      clock_(clock),
      period_ns_(std::max<int64_t>(
          1, std::llround(1e9 / std::max(options.bus_cycle_hz, 1e-3)))) {
  const DriveOptions* drive_options[2] = {&options_.theta1, &options_.theta4};
  const char* names[2] = {"theta1", "theta4"};
  for (int i = 0; i < 2; ++i) {
    io_[i].name = names[i];
    io_[i].index = i;
    io_[i].options = drive_options[i];
    io_[i].sequencer = std::make_unique<DriveSequencer>(
        drive_options[i]->referencing == Referencing::kHoming);
  }
}

ModbusBackend::~ModbusBackend() { Close(); }

core::BackendCapabilities ModbusBackend::capabilities() const {
  core::BackendCapabilities c;
  c.max_cycle_hz = options_.bus_cycle_hz;
  c.max_velocity_rad_per_s = options_.max_velocity_rad_per_s;
  c.max_acceleration_rad_per_s2 = options_.max_acceleration_rad_per_s2;
  c.digital_outputs = options_.digital_outputs.count;
  return c;
}

// ---------------------------------------------------------------------------
// Open / Close.

absl::Status ModbusBackend::CreateLinks() {
  links_.clear();
  if (options_.transport == Transport::kTcp) {
    for (DriveIo& d : io_) {
      auto link = ModbusLink::Tcp(d.options->host, d.options->port,
                                  options_.response_timeout_ns);
      if (!link.ok()) return link.status();
      links_.push_back(*std::move(link));
      d.link = links_.back().get();
    }
  } else {
    auto link = ModbusLink::Rtu(
        options_.serial_device, options_.baud, options_.parity,
        options_.data_bits, options_.stop_bits, options_.response_timeout_ns);
    if (!link.ok()) return link.status();
    links_.push_back(*std::move(link));
    for (DriveIo& d : io_) d.link = links_.back().get();
  }
  for (DriveIo& d : io_) {
    d.channel = std::make_unique<DriveChannel>(
        d.name, d.options->unit_id, options_.registers, d.link, &log_);
  }
  return absl::OkStatus();
}

void ModbusBackend::DestroyLinks() {
  for (DriveIo& d : io_) {
    d.channel.reset();
    d.link = nullptr;
  }
  links_.clear();
}

bool ModbusBackend::ConfigureDrive(DriveIo* d) {
  if (!d->channel->WriteWatchdogMs(
          static_cast<uint16_t>(options_.watchdog_ms)) ||
      !d->channel->WriteModesOfOperation(
          cia402::kModeCyclicSynchronousPosition)) {
    return false;
  }
  d->mode_written = cia402::kModeCyclicSynchronousPosition;
  d->controlword_written = -1;
  d->outputs_written = -1;
  return true;
}

absl::Status ModbusBackend::Open() {
  std::lock_guard<std::mutex> open_lock(open_mu_);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (open_) return absl::OkStatus();
  }
  log_.Clear();
  if (absl::Status s = CreateLinks(); !s.ok()) {
    DestroyLinks();
    return absl::UnavailableError(s.message());
  }
  auto fail = [this](const std::string& message) {
    DestroyLinks();
    return absl::UnavailableError(message);
  };
  for (const auto& link : links_) {
    if (const int e = link->Connect(); e != 0) {
      std::string who;
      for (const DriveIo& d : io_) {
        if (d.link == link.get())
          absl::StrAppend(&who, who.empty() ? "" : "+", d.name);
      }
      const std::string message =
          absl::StrCat(who, ": cannot connect to ", link->endpoint(), " (",
                       link->transport(), "): ", modbus_strerror(e));
      log_.RecordOtherError(message);
      return fail(message);
    }
  }
  for (DriveIo& d : io_) {
    d.unwrapper.Reset();
    d.sequencer->Reset();
    d.hold_counts = 0;
    d.ready = false;
    d.read_ns = 0;
    d.cycles_since_error_code = 0;
    // Configure, then a first reading (so the feedback is fresh the moment
    // Open returns). A lone timeout is retried; each failure is counted.
    std::string error;
    for (int attempt = 0; attempt < kOpenAttempts; ++attempt) {
      if (!ConfigureDrive(&d)) {
        error = absl::StrCat("cannot configure the drive: ",
                             d.channel->last_error());
      } else if (ReadDrive(&d, Goal::kDisabled); !d.read_ok) {
        error =
            absl::StrCat("cannot read the drive: ", d.channel->last_error());
      } else {
        error.clear();
        break;
      }
      if (!d.link->connected()) break;  // lost: no point retrying
    }
    if (!error.empty()) return fail(error);
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    goal_ = Goal::kDisabled;
    enabled_ = false;
    latched_ = 0;
    setpoint_valid_ = false;
    stop_io_ = false;
    job_ = ResetJob{};
    reset_requested_ = reset_done_ = 0;
    enable_seen_ = enable_seq_;
    for (DriveView& v : view_) v = DriveView{};
    PublishReads();
    EvaluateFaults(clock_->NowNs());  // a drive faulted before we came
    open_ = true;
  }
  io_thread_ = std::thread(&ModbusBackend::IoThread, this);
  return absl::OkStatus();
}

void ModbusBackend::Close() {
  std::lock_guard<std::mutex> open_lock(open_mu_);
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!open_) return;
    open_ = false;
    stop_io_ = true;
    goal_ = Goal::kDisabled;
    enabled_ = false;
    setpoint_valid_ = false;
  }
  io_cv_.notify_all();
  cv_.notify_all();
  if (io_thread_.joinable()) io_thread_.join();
  // An orderly stop: power off (a crashed process instead leaves the
  // drives to their watchdog).
  for (DriveIo& d : io_) {
    if (d.link != nullptr && d.link->connected()) {
      d.channel->WriteControlword(cia402::kDisableVoltage);
    }
  }
  DestroyLinks();
  std::lock_guard<std::mutex> lock(mu_);
  for (DriveView& v : view_) v = DriveView{};
  latched_ = 0;
}

// ---------------------------------------------------------------------------
// Callers' helpers (mu_ held).

bool ModbusBackend::Stale(const DriveView& v, int64_t now_ns) const {
  return v.read_ns == 0 || now_ns - v.read_ns > options_.stale_feedback_ns;
}

bool ModbusBackend::AnyStale(int64_t now_ns) const {
  return Stale(view_[0], now_ns) || Stale(view_[1], now_ns);
}

bool ModbusBackend::AllHealthy(int64_t now_ns) const {
  for (const DriveView& v : view_) {
    if (!v.connected || Stale(v, now_ns) || Faulted(v.statusword)) {
      return false;
    }
  }
  return true;
}

std::string ModbusBackend::DescribeDrive(int i, int64_t now_ns) const {
  const DriveView& v = view_[i];
  const DriveIo& d = io_[i];
  if (!v.connected) {
    const std::string endpoint =
        options_.transport == Transport::kTcp
            ? absl::StrCat(d.options->host, ":", d.options->port)
            : options_.serial_device;
    return absl::StrCat(d.name, ": no connection to ", endpoint);
  }
  if (Stale(v, now_ns)) {
    return absl::StrCat(
        d.name, ": no feedback for ",
        v.read_ns == 0 ? std::string("ever") : Ms(now_ns - v.read_ns));
  }
  const State s = cia402::Decode(v.statusword);
  if (s == State::kFault || s == State::kFaultReactionActive) {
    return absl::StrFormat("%s: %s (error code 0x%04X)", d.name,
                           cia402::ToString(s), v.error_code);
  }
  if ((latched_ & DriveFaultBit(i)) != 0) {
    return absl::StrCat(d.name, ": fault latched (now ", cia402::ToString(s),
                        ")");
  }
  return "";
}

std::string ModbusBackend::DescribeProblems(int64_t now_ns) const {
  std::string out;
  for (int i = 0; i < 2; ++i) {
    const std::string d = DescribeDrive(i, now_ns);
    if (!d.empty()) absl::StrAppend(&out, out.empty() ? "" : "; ", d);
  }
  if (estop_input_active_) {
    const EmergencyStopInput& e = *options_.emergency_stop_input;
    absl::StrAppend(&out, out.empty() ? "" : "; ",
                    "emergency-stop input active (", io_[e.drive].name,
                    " digital_inputs bit ", e.bit,
                    e.active_low ? " low)" : " high)");
  }
  if (out.empty() && latched_ != 0) {
    out = core::FaultWordToString(latched_);
  }
  const BusDiagnostics diag = log_.Snapshot();
  if ((latched_ & kFaultCommTimeout) != 0 && !diag.last_error.empty()) {
    absl::StrAppend(&out, " (last bus error: ", diag.last_error, ")");
  }
  return out;
}

// ---------------------------------------------------------------------------
// Service side.

absl::Status ModbusBackend::Enable() {
  std::unique_lock<std::mutex> lock(mu_);
  if (!open_)
    return absl::FailedPreconditionError("modbus backend is not open");
  const int64_t now = clock_->NowNs();
  const uint32_t faults = latched_ | (AnyStale(now) ? kFaultCommTimeout : 0u);
  if (faults != 0) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "cannot enable the drives: fault ", core::FaultWordToString(faults),
            ": ", DescribeProblems(now))),
        (faults & core::kFaultEmergencyStop) != 0
            ? util::kReasonEmergencyStopActive
            : util::kReasonControllerFault,
        {{util::kMetaFaultWord, absl::StrCat(faults)}});
  }
  if (enabled_) return absl::OkStatus();
  bool homing = false;
  uint64_t homing_failures[2];
  for (int i = 0; i < 2; ++i) {
    homing_failures[i] = view_[i].homing_failures;
    homing |= view_[i].homing != HomingState::kNotNeeded &&
              view_[i].homing != HomingState::kDone;
  }
  goal_ = Goal::kEnabled;
  ++enable_seq_;
  const int64_t timeout_ns =
      options_.enable_timeout_ns + (homing ? options_.homing_timeout_ns : 0);
  const auto deadline = SteadyAfter(timeout_ns);
  io_cv_.notify_all();
  while (true) {
    if (!open_) {
      return absl::FailedPreconditionError(
          "modbus backend was closed during Enable");
    }
    if (enabled_) return absl::OkStatus();
    const int64_t t = clock_->NowNs();
    if (latched_ != 0) {
      goal_ = Goal::kDisabled;
      return util::Error(
          absl::FailedPreconditionError(absl::StrCat(
              "enable failed: fault ", core::FaultWordToString(latched_), ": ",
              DescribeProblems(t))),
          (latched_ & core::kFaultEmergencyStop) != 0
              ? util::kReasonEmergencyStopActive
              : util::kReasonControllerFault,
          {{util::kMetaFaultWord, absl::StrCat(latched_)}});
    }
    for (int i = 0; i < 2; ++i) {
      if (view_[i].homing_failures != homing_failures[i]) {
        goal_ = Goal::kDisabled;
        return util::WithErrorInfo(
            absl::FailedPreconditionError(absl::StrFormat(
                "%s homing failed (method %d; state %s, statusword 0x%04X)",
                io_[i].name, io_[i].options->homing_method,
                cia402::ToString(cia402::Decode(view_[i].statusword)),
                view_[i].statusword)),
            util::kReasonBackendRefused);
      }
    }
    if (goal_ != Goal::kEnabled) {
      return absl::FailedPreconditionError(
          "enable interrupted: the drives were disabled meanwhile");
    }
    if (cv_.wait_until(lock, deadline) == std::cv_status::timeout &&
        !enabled_ && goal_ == Goal::kEnabled && latched_ == 0) {
      goal_ = Goal::kDisabled;  // never left half-enabled
      for (int i = 0; i < 2; ++i) {
        if (view_[i].ready) continue;
        const State s = cia402::Decode(view_[i].statusword);
        std::string homing_note;
        if (view_[i].homing == HomingState::kRunning ||
            view_[i].homing == HomingState::kNeeded) {
          homing_note = absl::StrCat(", ", ToString(view_[i].homing));
        }
        return util::WithErrorInfo(
            absl::DeadlineExceededError(absl::StrCat(
                io_[i].name, " did not reach operation enabled within ",
                Ms(timeout_ns), " (state ", cia402::ToString(s), homing_note,
                ")")),
            util::kReasonStateChangeTimeout);
      }
      return util::WithErrorInfo(
          absl::DeadlineExceededError(absl::StrCat(
              "the drives did not report enabled within ", Ms(timeout_ns))),
          util::kReasonStateChangeTimeout);
    }
  }
}

void ModbusBackend::Disable() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    goal_ = Goal::kDisabled;
    enabled_ = false;
    setpoint_valid_ = false;
  }
  cv_.notify_all();
}

void ModbusBackend::QuickStop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    // Only drives that are (being) powered can brake; the I/O thread sends
    // the quick stop in its next cycle and disable voltage once at rest.
    if (goal_ == Goal::kEnabled) BeginQuickStop();
  }
  cv_.notify_all();
}

bool ModbusBackend::emergency_stop_active() const {
  std::lock_guard<std::mutex> lock(mu_);
  return estop_input_active_;
}

absl::Status ModbusBackend::ResetFaults() {
  std::unique_lock<std::mutex> lock(mu_);
  if (!open_)
    return absl::FailedPreconditionError("modbus backend is not open");
  if (latched_ == 0 && AllHealthy(clock_->NowNs())) return absl::OkStatus();
  const uint64_t seq = ++reset_requested_;
  io_cv_.notify_all();
  // The window, a reconnect per link and a few cycles of timeouts.
  const int64_t budget_ns = kResetWindowNs + 4 * period_ns_ +
                            int64_t{10} * options_.response_timeout_ns +
                            500'000'000;
  const bool done = cv_.wait_until(lock, SteadyAfter(budget_ns), [&] {
    return reset_done_ >= seq || !open_;
  });
  if (!open_) {
    return absl::FailedPreconditionError(
        "modbus backend was closed during ResetFaults");
  }
  if (!done) {
    return util::WithErrorInfo(
        absl::DeadlineExceededError(absl::StrCat(
            "the fault reset did not finish within ", Ms(budget_ns))),
        util::kReasonStateChangeTimeout);
  }
  return reset_result_;
}

bool ModbusBackend::referenced() const {
  std::lock_guard<std::mutex> lock(mu_);
  return view_[0].referenced && view_[1].referenced;
}

absl::Status ModbusBackend::SetDigitalOutput(int index, bool value) {
  const int count = options_.digital_outputs.count;
  if (index < 0 || index >= count) {
    return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                   "digital output ", index,
                                   " does not exist (the modbus backend has ",
                                   count, count == 1 ? " output" : " outputs",
                                   ": modbus.digital_outputs.count)")),
                               util::kReasonInvalidValue, "index");
  }
  // The loop may call this: a bit under the short lock, no I/O here.
  std::lock_guard<std::mutex> lock(mu_);
  const uint32_t bit = 1u << index;
  outputs_ = value ? (outputs_ | bit) : (outputs_ & ~bit);
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// Loop side: copies under mu_, nothing else.

absl::StatusCode ModbusBackend::ReadState(core::JointState* state) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!open_) return absl::StatusCode::kFailedPrecondition;
  const int64_t now = clock_->NowNs();
  if (AnyStale(now) || !view_[0].connected || !view_[1].connected) {
    // Never stale data as fresh (a lost link's last reading is old at
    // once); the I/O thread stops the drives.
    latched_ |= kFaultCommTimeout;
    enabled_ = false;
    setpoint_valid_ = false;
    state->fault_word = latched_;
    state->enabled = false;
    return absl::StatusCode::kUnavailable;
  }
  state->position = {view_[0].position_rad, view_[1].position_rad};
  state->velocity = {view_[0].velocity_rad_per_s, view_[1].velocity_rad_per_s};
  state->timestamp_ns = std::min(view_[0].read_ns, view_[1].read_ns);
  state->fault_word = latched_;
  state->enabled = enabled_;
  return absl::StatusCode::kOk;
}

absl::StatusCode ModbusBackend::WriteSetpoint(const core::JointSetpoint& sp) {
  if (!Finite(sp)) return absl::StatusCode::kInvalidArgument;
  std::lock_guard<std::mutex> lock(mu_);
  if (!open_) return absl::StatusCode::kFailedPrecondition;
  if (AnyStale(clock_->NowNs()) || (latched_ & kFaultCommTimeout) != 0) {
    return absl::StatusCode::kUnavailable;
  }
  if (!enabled_ || latched_ != 0) return absl::StatusCode::kFailedPrecondition;
  setpoint_ = sp;  // latest wins
  setpoint_valid_ = true;
  return absl::StatusCode::kOk;
}

}  // namespace internal
}  // namespace d2delta::modbus
