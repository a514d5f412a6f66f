#include "drive_model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "absl/status/status.h"

namespace d2delta::modbus::fake_internal {
namespace {

using cia402::State;

constexpr double kTwoPi = 6.283185307179586476925286766559;
// Quick stop / fault reaction: from max velocity to standstill in this long.
constexpr double kQuickStopTimeS = 0.05;
// "Target reached" in CSP: this close and this slow.
constexpr double kTargetWindowCounts = 10.0;
constexpr double kStandstillCountsPerS = 100.0;
// Steps integrated at most per AdvanceTo (a stalled thread does not make
// the drive jump by more; the rest of the time is skipped).
constexpr int kMaxCatchUpSteps = 400;
constexpr uint16_t kWatchdogErrorCode = 0x8130;
constexpr int kDefaultHomingMethod = 35;

// Register access levels in DriveModel::access_.
constexpr uint8_t kAbsent = 0;
constexpr uint8_t kReadOnly = 1;
constexpr uint8_t kReadWrite = 2;

struct Object {
  int address;
  int width;
  uint8_t access;
};

std::vector<Object> Objects(const RegisterMap& m) {
  std::vector<Object> objects = {
      {m.controlword, 1, kReadWrite},        {m.statusword, 1, kReadOnly},
      {m.modes_of_operation, 1, kReadWrite}, {m.modes_display, 1, kReadOnly},
      {m.target_position, 2, kReadWrite},    {m.velocity_offset, 2, kReadWrite},
      {m.position_actual, 2, kReadOnly},     {m.velocity_actual, 2, kReadOnly},
      {m.error_code, 1, kReadOnly},          {m.homing_method, 1, kReadWrite},
      {m.watchdog_ms, 1, kReadWrite},        {m.digital_inputs, 2, kReadOnly},
      {m.digital_outputs, 2, kReadWrite},
  };
  objects.erase(std::remove_if(objects.begin(), objects.end(),
                               [](const Object& o) { return o.address < 0; }),
                objects.end());
  return objects;
}

int8_t LowByteSigned(uint16_t reg) {
  return static_cast<int8_t>(static_cast<uint8_t>(reg & 0xFFu));
}

int32_t SaturateToInt32(double x) {
  constexpr double kMax = std::numeric_limits<int32_t>::max();
  constexpr double kMin = std::numeric_limits<int32_t>::min();
  if (!(x < kMax)) return std::numeric_limits<int32_t>::max();
  if (!(x > kMin)) return std::numeric_limits<int32_t>::min();
  return static_cast<int32_t>(std::lround(x));
}

// The fake's power state machine (CiA 402 transitions 2..12 and 16; bit 7
// only matters as the fault reset edge, handled by the caller).
State Next(State s, uint16_t cw) {
  const bool disable_voltage = (cw & 0x02) == 0;
  const bool quick_stop = (cw & 0x06) == 0x02;
  const bool shutdown = (cw & 0x07) == 0x06;
  const bool switch_on = (cw & 0x0F) == 0x07;
  const bool enable_operation = (cw & 0x0F) == 0x0F;
  switch (s) {
    case State::kNotReadyToSwitchOn:
      return State::kSwitchOnDisabled;  // 1: by itself.
    case State::kSwitchOnDisabled:
      return shutdown ? State::kReadyToSwitchOn : s;  // 2
    case State::kReadyToSwitchOn:
      if (switch_on || enable_operation) return State::kSwitchedOn;  // 3
      if (disable_voltage || quick_stop) return State::kSwitchOnDisabled;
      return s;
    case State::kSwitchedOn:
      if (enable_operation) return State::kOperationEnabled;  // 4
      if (shutdown) return State::kReadyToSwitchOn;           // 6
      if (disable_voltage || quick_stop) return State::kSwitchOnDisabled;
      return s;
    case State::kOperationEnabled:
      if (switch_on) return State::kSwitchedOn;              // 5
      if (shutdown) return State::kReadyToSwitchOn;          // 8
      if (disable_voltage) return State::kSwitchOnDisabled;  // 9
      if (quick_stop) return State::kQuickStopActive;        // 11
      return s;
    case State::kQuickStopActive:
      if (disable_voltage) return State::kSwitchOnDisabled;   // 12
      if (enable_operation) return State::kOperationEnabled;  // 16
      return s;
    case State::kFaultReactionActive:  // 14: when stopped (Substep).
    case State::kFault:                // 15: on the reset edge (Evaluate).
    case State::kUnknown:
      return s;
  }
  return s;
}

uint16_t StateBits(State s) {
  switch (s) {
    case State::kNotReadyToSwitchOn:
      return 0x0000;
    case State::kSwitchOnDisabled:
      return 0x0040;
    case State::kReadyToSwitchOn:
      return 0x0021;
    case State::kSwitchedOn:
      return 0x0023;
    case State::kOperationEnabled:
      return 0x0027;
    case State::kQuickStopActive:
      return 0x0007;
    case State::kFaultReactionActive:
      return 0x000F;
    case State::kFault:
      return 0x0008;
    case State::kUnknown:
      return 0x0000;
  }
  return 0x0000;
}

bool IsWrite(uint8_t function) {
  return function == 0x06 || function == 0x10 || function == 0x16 ||
         function == 0x17;
}

}  // namespace

absl::StatusOr<std::unique_ptr<DriveModel>> DriveModel::Create(
    const FakeDriveOptions& options, SteadyTime now) {
  int low = 0xFFFF;
  int high = 0;
  for (const Object& o : Objects(options.registers)) {
    low = std::min(low, o.address);
    high = std::max(high, o.address + o.width - 1);
  }
  modbus_mapping_t* mapping = modbus_mapping_new_start_address(
      0, 0, 0, 0, static_cast<unsigned int>(low),
      static_cast<unsigned int>(high - low + 1), 0, 0);
  if (mapping == nullptr) {
    return absl::ResourceExhaustedError(
        "fake_drive: cannot allocate the register mapping");
  }
  return std::unique_ptr<DriveModel>(new DriveModel(options, mapping, now));
}

DriveModel::DriveModel(const FakeDriveOptions& options,
                       modbus_mapping_t* mapping, SteadyTime now)
    : options_(options),
      map_(options_.registers),
      mapping_(mapping),
      access_(static_cast<size_t>(mapping->nb_registers), kAbsent),
      position_(static_cast<double>(options.initial_position_counts)),
      digital_inputs_(options.initial_digital_inputs),
      last_request_(now),
      last_step_(now) {
  for (const Object& o : Objects(map_)) {
    for (int i = 0; i < o.width; ++i) {
      access_[static_cast<size_t>(o.address + i - mapping_->start_registers)] =
          o.access;
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  Write32(map_.target_position, WrapCounts(options.initial_position_counts));
  if (map_.homing_method >= 0) {
    Reg(map_.homing_method) = kDefaultHomingMethod;
  }
  Publish();
}

DriveModel::~DriveModel() { modbus_mapping_free(mapping_); }

uint16_t& DriveModel::Reg(int address) {
  return mapping_->tab_registers[address - mapping_->start_registers];
}

uint16_t DriveModel::Reg(int address) const {
  return mapping_->tab_registers[address - mapping_->start_registers];
}

uint32_t DriveModel::Read32(int address) const {
  const uint16_t words[2] = {Reg(address), Reg(address + 1)};
  return JoinWords(words, map_.word_order);
}

void DriveModel::Write32(int address, uint32_t value) {
  uint16_t words[2];
  SplitWords(value, map_.word_order, words);
  Reg(address) = words[0];
  Reg(address + 1) = words[1];
}

int DriveModel::CheckAccess(const uint8_t* pdu, int length) const {
  auto word = [pdu](int at) { return (pdu[at] << 8) | pdu[at + 1]; };
  auto covered = [this](int address, int count, bool write) {
    const uint8_t needed = write ? kReadWrite : kReadOnly;
    for (int a = address; a < address + count; ++a) {
      const int i = a - mapping_->start_registers;
      if (i < 0 || i >= mapping_->nb_registers) return false;
      if (access_[static_cast<size_t>(i)] < needed) return false;
    }
    return true;
  };
  // A count out of the protocol's range is left to modbus_reply, which
  // answers it with "illegal data value".
  auto check = [&](int address, int count, int max_count, bool write) {
    if (count < 1 || count > max_count) return 0;
    return covered(address, count, write)
               ? 0
               : static_cast<int>(MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
  };
  if (length < 1) return MODBUS_EXCEPTION_ILLEGAL_FUNCTION;
  switch (pdu[0]) {
    case 0x03:
      if (length < 5) break;
      return check(word(1), word(3), MODBUS_MAX_READ_REGISTERS, false);
    case 0x06:
    case 0x16:
      if (length < 5) break;
      return check(word(1), 1, 1, true);
    case 0x10:
      if (length < 5) break;
      return check(word(1), word(3), MODBUS_MAX_WRITE_REGISTERS, true);
    case 0x17: {
      if (length < 9) break;
      const int read =
          check(word(1), word(3), MODBUS_MAX_WR_READ_REGISTERS, false);
      if (read != 0) return read;
      return check(word(5), word(7), MODBUS_MAX_WR_WRITE_REGISTERS, true);
    }
    default:
      return MODBUS_EXCEPTION_ILLEGAL_FUNCTION;
  }
  return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;  // Truncated request.
}

RequestAction DriveModel::Handle(modbus_t* ctx, const uint8_t* req, int length,
                                 int header_length, SteadyTime now) {
  std::lock_guard<std::mutex> lock(mu_);
  ++requests_;
  if (injected_ == FakeFault::kNoResponse) return RequestAction::kDone;
  if (drop_pending_) {
    drop_pending_ = false;
    return RequestAction::kDropConnection;
  }
  if (injected_ == FakeFault::kExceptionResponses) {
    modbus_reply_exception(ctx, req, MODBUS_EXCEPTION_SLAVE_OR_SERVER_FAILURE);
    return RequestAction::kDone;
  }
  last_request_ = now;
  const uint8_t* pdu = req + header_length;
  const int exception = CheckAccess(pdu, length - header_length);
  if (exception != 0) {
    modbus_reply_exception(ctx, req, static_cast<unsigned int>(exception));
    return RequestAction::kDone;
  }
  modbus_reply(ctx, req, length, mapping_);
  if (IsWrite(pdu[0])) {
    Evaluate();
    Publish();
  }
  return RequestAction::kDone;
}

void DriveModel::Evaluate() {
  const uint16_t cw = Reg(map_.controlword);
  const auto rising = static_cast<uint16_t>(cw & ~last_controlword_);
  last_controlword_ = cw;
  if ((rising & cia402::kFaultReset) != 0 && state_ == State::kFault) {
    state_ = State::kSwitchOnDisabled;  // 15
    error_code_ = 0;
  }
  const int8_t requested = LowByteSigned(Reg(map_.modes_of_operation));
  if (requested == 0 || requested == cia402::kModeHoming ||
      requested == cia402::kModeCyclicSynchronousPosition) {
    mode_ = requested;
  }
  for (int i = 0; i < 4; ++i) {
    const State next = Next(state_, cw);
    if (next == state_) break;
    state_ = next;
  }
  if ((rising & cia402::kHomingStart) != 0 &&
      state_ == State::kOperationEnabled && mode_ == cia402::kModeHoming) {
    StartHoming();
  }
}

void DriveModel::StartHoming() {
  const int method = map_.homing_method >= 0
                         ? LowByteSigned(Reg(map_.homing_method))
                         : kDefaultHomingMethod;
  homed_ = false;
  homing_error_ = false;
  if (method == 35 || method == 37) {  // The current position is home.
    position_ = 0.0;
    velocity_ = 0.0;
    homed_ = true;
  } else {
    homing_error_ = true;
  }
}

void DriveModel::EnterFault(uint16_t code) {
  if (state_ == State::kFaultReactionActive || state_ == State::kFault) {
    return;  // The first cause stays.
  }
  error_code_ = code;
  state_ = cia402::PowerOn(state_) ? State::kFaultReactionActive
                                   : State::kFault;  // 13 / 13+14
}

void DriveModel::Substep(double dt_s) {
  const double v_max = options_.max_velocity_counts_per_s;
  auto decelerate = [&] {
    const double dv = v_max / kQuickStopTimeS * dt_s;
    velocity_ = std::abs(velocity_) <= dv
                    ? 0.0
                    : velocity_ - std::copysign(dv, velocity_);
  };
  switch (state_) {
    case State::kOperationEnabled:
      if (mode_ == cia402::kModeCyclicSynchronousPosition) {
        const double wn = kTwoPi * options_.natural_frequency_hz;
        const double feed_forward =
            map_.velocity_offset >= 0
                ? static_cast<int32_t>(Read32(map_.velocity_offset))
                : 0.0;
        const double error = static_cast<double>(TargetLocked()) - position_;
        const double accel = wn * wn * error + 2.0 * options_.damping_ratio *
                                                   wn *
                                                   (feed_forward - velocity_);
        velocity_ = std::clamp(velocity_ + accel * dt_s, -v_max, v_max);
      } else {
        decelerate();  // Homing / no mode: hold.
      }
      break;
    case State::kQuickStopActive:
    case State::kFaultReactionActive:
      decelerate();
      break;
    default:
      velocity_ = 0.0;  // Not powered: braked.
      break;
  }
  position_ += velocity_ * dt_s;
  if (state_ == State::kFaultReactionActive && velocity_ == 0.0) {
    state_ = State::kFault;  // 14
  }
}

void DriveModel::AdvanceTo(SteadyTime now) {
  std::lock_guard<std::mutex> lock(mu_);
  Evaluate();
  const std::chrono::nanoseconds step(options_.step_ns);
  const double dt_s = static_cast<double>(options_.step_ns) * 1e-9;
  int steps = 0;
  while (last_step_ + step <= now) {
    Substep(dt_s);
    last_step_ += step;
    if (++steps >= kMaxCatchUpSteps) {
      last_step_ = now;
      break;
    }
  }
  const int watchdog = Reg(map_.watchdog_ms);
  if (state_ == State::kOperationEnabled && watchdog > 0 &&
      now - last_request_ > std::chrono::milliseconds(watchdog)) {
    EnterFault(kWatchdogErrorCode);
  }
  Publish();
}

int64_t DriveModel::TargetLocked() const {
  const int64_t here = std::llround(position_);
  const uint32_t raw = Read32(map_.target_position);
  return here + static_cast<int32_t>(raw - WrapCounts(here));
}

uint16_t DriveModel::StatuswordLocked() const {
  uint16_t sw = StateBits(state_);
  if (state_ != State::kNotReadyToSwitchOn) sw |= cia402::kStatusVoltageEnabled;
  sw |= cia402::kStatusRemote;
  const bool enabled = state_ == State::kOperationEnabled;
  if (mode_ == cia402::kModeCyclicSynchronousPosition && enabled) {
    sw |= 1u << 12;  // CSP: the drive follows the target.
    const double error = static_cast<double>(TargetLocked()) - position_;
    if (std::abs(error) <= kTargetWindowCounts &&
        std::abs(velocity_) <= kStandstillCountsPerS) {
      sw |= cia402::kStatusTargetReached;
    }
  } else if (mode_ == cia402::kModeHoming) {
    if (homed_) sw |= cia402::kStatusHomingAttained;
    if (homing_error_) sw |= cia402::kStatusHomingError;
    if (homed_ || homing_error_) sw |= cia402::kStatusTargetReached;
  }
  if (state_ == State::kQuickStopActive && velocity_ == 0.0) {
    sw |= cia402::kStatusTargetReached;
  }
  return sw;
}

void DriveModel::Publish() {
  Reg(map_.statusword) = StatuswordLocked();
  Reg(map_.modes_display) = static_cast<uint16_t>(static_cast<int16_t>(mode_));
  Write32(map_.position_actual, WrapCounts(std::llround(position_)));
  Write32(map_.velocity_actual,
          static_cast<uint32_t>(SaturateToInt32(velocity_)));
  Reg(map_.error_code) = error_code_;
  if (map_.digital_inputs >= 0) Write32(map_.digital_inputs, digital_inputs_);
}

void DriveModel::InjectFault(FakeFault fault, uint16_t error_code) {
  std::lock_guard<std::mutex> lock(mu_);
  switch (fault) {
    case FakeFault::kNone:
      injected_ = FakeFault::kNone;
      drop_pending_ = false;
      break;
    case FakeFault::kExceptionResponses:
    case FakeFault::kNoResponse:
      injected_ = fault;
      break;
    case FakeFault::kDropConnection:
      drop_pending_ = true;
      break;
    case FakeFault::kDriveFault:
      EnterFault(error_code);
      Publish();
      break;
  }
}

void DriveModel::SetDigitalInputs(uint32_t bits) {
  std::lock_guard<std::mutex> lock(mu_);
  digital_inputs_ = bits;
  Publish();
}

void DriveModel::ClearFault() {
  std::lock_guard<std::mutex> lock(mu_);
  injected_ = FakeFault::kNone;
  drop_pending_ = false;
}

uint16_t DriveModel::statusword() const {
  std::lock_guard<std::mutex> lock(mu_);
  return StatuswordLocked();
}

int64_t DriveModel::position_counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  return std::llround(position_);
}

int64_t DriveModel::target_counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  return TargetLocked();
}

int8_t DriveModel::mode_display() const {
  std::lock_guard<std::mutex> lock(mu_);
  return mode_;
}

double DriveModel::velocity_counts_per_s() const {
  std::lock_guard<std::mutex> lock(mu_);
  return velocity_;
}

uint32_t DriveModel::digital_outputs() const {
  std::lock_guard<std::mutex> lock(mu_);
  return map_.digital_outputs >= 0 ? Read32(map_.digital_outputs) : 0u;
}

uint16_t DriveModel::error_code() const {
  std::lock_guard<std::mutex> lock(mu_);
  return error_code_;
}

int DriveModel::watchdog_ms() const {
  std::lock_guard<std::mutex> lock(mu_);
  return Reg(map_.watchdog_ms);
}

uint64_t DriveModel::requests() const {
  std::lock_guard<std::mutex> lock(mu_);
  return requests_;
}

}  // namespace d2delta::modbus::fake_internal
