// The Modbus backend against two fake drives on loopback TCP (and once on
// an RTU line through a socat pty pair): the CiA 402 enable sequence,
// scaling, 32-bit wrap, injected bus and drive faults, fault reset and
// reconnect, the drives' watchdog, and homing. Every wait is bounded.

#include "d2delta/modbus/modbus_backend.h"

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "d2delta/core/sim_backend.h"
#include "d2delta/modbus/cia402.h"
#include "d2delta/modbus/fake_drive.h"
#include "d2delta/util/error_info.h"
#include "tests/modbus/pty_pair.h"
#include "tests/skip_or_fail.h"

namespace d2delta::modbus {
namespace {

using cia402::State;
using core::JointSetpoint;
using core::JointState;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Polls `done` every 2 ms for up to `timeout_ms`.
bool WaitFor(const std::function<bool()>& done, int timeout_ms) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

void SleepMs(int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

// The scaling formula of register_map.h, spelled out independently:
// counts = zero + direction * rad * cpr * gear / (2 pi), rounded.
int64_t ExpectedCounts(const AxisScaling& s, double rad) {
  return s.zero_offset_counts +
         std::llround(s.direction * rad *
                      static_cast<double>(s.counts_per_revolution) *
                      s.gear_ratio / kTwoPi);
}
double ExpectedRad(const AxisScaling& s, int64_t counts) {
  return s.direction * static_cast<double>(counts - s.zero_offset_counts) *
         kTwoPi / (static_cast<double>(s.counts_per_revolution) * s.gear_ratio);
}

State StateOf(const FakeDrive& f) { return cia402::Decode(f.statusword()); }

FakeDriveOptions FakeOptions(int unit_id, int64_t initial_counts) {
  FakeDriveOptions o;
  o.unit_id = unit_id;
  o.initial_position_counts = initial_counts;
  return o;
}

// A port nobody listens on (bound, then closed again).
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

// ---------------------------------------------------------------------------
// Options.

ModbusBackendOptions ValidOptions() {
  ModbusBackendOptions o;
  o.theta1.unit_id = 1;
  o.theta4.unit_id = 2;
  return o;
}

TEST(ModbusOptionsTest, DefaultsWithDistinctUnitsAreValid) {
  EXPECT_TRUE(ValidOptions().Validate().ok()) << ValidOptions().Validate();
}

TEST(ModbusOptionsTest, MessagesNameTheField) {
  struct Case {
    std::function<void(ModbusBackendOptions*)> change;
    std::string message;
    std::string field;
  };
  const std::vector<Case> cases = {
      {[](ModbusBackendOptions* o) { o->theta4.unit_id = 0; },
       "theta4.unit_id = 0 must be in [1, 247]", "theta4.unit_id"},
      {[](ModbusBackendOptions* o) { o->theta1.unit_id = 248; },
       "theta1.unit_id = 248 must be in [1, 247]", "theta1.unit_id"},
      {[](ModbusBackendOptions* o) { o->theta1.port = 0; },
       "theta1.port = 0 must be in [1, 65535]", "theta1.port"},
      {[](ModbusBackendOptions* o) { o->bus_cycle_hz = 0.0; },
       "bus_cycle_hz = 0 must be in (0, 1000]", "bus_cycle_hz"},
      {[](ModbusBackendOptions* o) { o->bus_cycle_hz = 2000.0; },
       "bus_cycle_hz = 2000 must be in (0, 1000]", "bus_cycle_hz"},
      {[](ModbusBackendOptions* o) { o->response_timeout_ns = 0; },
       "response_timeout_ns = 0 must be > 0", "response_timeout_ns"},
      {[](ModbusBackendOptions* o) { o->stale_feedback_ns = -1; },
       "stale_feedback_ns = -1 must be > 0", "stale_feedback_ns"},
      {[](ModbusBackendOptions* o) { o->enable_timeout_ns = 0; },
       "enable_timeout_ns = 0 must be > 0", "enable_timeout_ns"},
      {[](ModbusBackendOptions* o) { o->homing_timeout_ns = 0; },
       "homing_timeout_ns = 0 must be > 0", "homing_timeout_ns"},
      {[](ModbusBackendOptions* o) {
         o->transport = Transport::kRtu;
         o->parity = 'X';
       },
       "parity = 'X' must be 'N', 'E' or 'O'", "parity"},
      {[](ModbusBackendOptions* o) {
         o->transport = Transport::kRtu;
         o->theta4.unit_id = 1;
       },
       "theta4.unit_id = 1 must differ from theta1.unit_id on one RTU line",
       "theta4.unit_id"},
      {[](ModbusBackendOptions* o) { o->theta1.scaling.gear_ratio = 0.0; },
       "theta1.scaling.gear_ratio = 0 must be finite and > 0", ""},
      {[](ModbusBackendOptions* o) { o->theta4.scaling.direction = 0; },
       "theta4.scaling.direction = 0 must be +1 or -1", ""},
      {[](ModbusBackendOptions* o) { o->registers.statusword = 0x6064; },
       "register_map: position_actual (0x6064..0x6065) overlaps statusword "
       "(0x6064)",
       ""},
      {[](ModbusBackendOptions* o) { o->stale_feedback_ns = 5'000'000; },
       "stale_feedback_ns = 5000000 must be at least two bus cycles (10 ms at "
       "bus_cycle_hz = 200)",
       "stale_feedback_ns"},
      {[](ModbusBackendOptions* o) { o->watchdog_ms = 5; },
       "watchdog_ms = 5 must be 0 (off) or at least two bus cycles (10 ms at "
       "bus_cycle_hz = 200)",
       "watchdog_ms"},
      {[](ModbusBackendOptions* o) { o->watchdog_ms = -1; },
       "watchdog_ms = -1 must be in [0, 65535]", "watchdog_ms"},
      {[](ModbusBackendOptions* o) {
         o->emergency_stop_input = EmergencyStopInput{};
         o->emergency_stop_input->bit = 32;
       },
       "emergency_stop_input.bit = 32 must be in [0, 31]",
       "emergency_stop_input.bit"},
      {[](ModbusBackendOptions* o) {
         o->emergency_stop_input = EmergencyStopInput{};
         o->emergency_stop_input->drive = 2;
       },
       "emergency_stop_input.drive = 2 must be in [0, 1]",
       "emergency_stop_input.drive"},
      {[](ModbusBackendOptions* o) { o->digital_outputs.count = 33; },
       "digital_outputs.count = 33 must be in [0, 32]",
       "digital_outputs.count"},
      {[](ModbusBackendOptions* o) {
         o->digital_outputs.count = 2;
         o->registers.digital_outputs = -1;
       },
       "registers.digital_outputs = -1: digital_outputs.count > 0 needs the "
       "drive's digital outputs register",
       "registers.digital_outputs"},
      {[](ModbusBackendOptions* o) {
         o->emergency_stop_input = EmergencyStopInput{};
         o->registers.digital_inputs = -1;
       },
       "registers.digital_inputs = -1: an emergency_stop_input needs the "
       "drive's digital inputs register",
       "registers.digital_inputs"},
  };
  for (const Case& c : cases) {
    ModbusBackendOptions o = ValidOptions();
    c.change(&o);
    const absl::Status s = o.Validate();
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(s.message(), c.message);
    if (!c.field.empty()) {
      EXPECT_EQ(util::ErrorField(s), c.field) << s;
    }
  }
}

TEST(ModbusOptionsTest, RtuLineSettingsAreCheckedOnlyForRtu) {
  ModbusBackendOptions o = ValidOptions();
  o.parity = 'X';
  o.theta4.unit_id = 1;
  o.theta4.port = 503;  // another drive, same unit id: fine on TCP
  EXPECT_TRUE(o.Validate().ok()) << o.Validate();
}

TEST(ModbusOptionsTest, GetBusDiagnosticsIsFalseForOtherBackends) {
  core::SteppedClock clock;
  core::SimBackend sim(core::SimOptions{}, &clock);
  BusDiagnostics d;
  EXPECT_FALSE(GetBusDiagnostics(sim, &d));
}

// ---------------------------------------------------------------------------
// Against two fake drives on loopback TCP.

class ModbusBackendTest : public ::testing::Test {
 protected:
  void StartFakes(int64_t counts1 = 0, int64_t counts4 = 0) {
    FakeDriveOptions o1 = FakeOptions(1, counts1), o4 = FakeOptions(2, counts4);
    o1.registers = o4.registers = options_.registers;  // the same map
    auto f1 = FakeDrive::Start(o1);
    ASSERT_TRUE(f1.ok()) << f1.status();
    auto f4 = FakeDrive::Start(o4);
    ASSERT_TRUE(f4.ok()) << f4.status();
    fake1_ = *std::move(f1);
    fake4_ = *std::move(f4);
    options_.theta1.port = fake1_->port();
    options_.theta1.unit_id = 1;
    options_.theta4.port = fake4_->port();
    options_.theta4.unit_id = 2;
    // Generous for a loaded 2-core machine: a short response timeout would
    // see scheduling stalls of the fake's thread as bus timeouts, which
    // latch a communication fault (and break the tests that count no
    // errors). 500 ms is more than any stall under the documented load (two
    // CPU burners, VM pauses of up to ~30 ms); the tests of timeouts use
    // drives that do not answer at all.
    options_.bus_cycle_hz = 100.0;
    options_.response_timeout_ns = 500'000'000;
    options_.stale_feedback_ns = 300'000'000;
    options_.watchdog_ms = 500;
  }
  void Open() {
    ASSERT_TRUE(options_.Validate().ok()) << options_.Validate();
    backend_ = NewModbusBackend(options_, &clock_);
    const absl::Status s = backend_->Open();
    ASSERT_TRUE(s.ok()) << s;
  }
  void OpenAndEnable() {
    ASSERT_NO_FATAL_FAILURE(Open());
    const absl::Status s = backend_->Enable();
    ASSERT_TRUE(s.ok()) << s;
  }
  absl::StatusOr<JointState> Read() {
    JointState s;
    const absl::StatusCode c = backend_->ReadState(&s);
    if (c != absl::StatusCode::kOk) return absl::Status(c, "read failed");
    return s;
  }
  // The fault word even while ReadState reports UNAVAILABLE.
  uint32_t FaultWord() {
    JointState s;
    backend_->ReadState(&s);
    return s.fault_word;
  }
  BusDiagnostics Diag() {
    BusDiagnostics d;
    EXPECT_TRUE(GetBusDiagnostics(*backend_, &d));
    return d;
  }
  absl::StatusCode Write(double t1, double t4) {
    return backend_->WriteSetpoint(JointSetpoint{{t1, t4}, {0.0, 0.0}});
  }

  core::SteadyClock clock_;
  std::unique_ptr<FakeDrive> fake1_, fake4_;
  ModbusBackendOptions options_;
  std::unique_ptr<core::Backend> backend_;  // destroyed before the fakes
};

TEST_F(ModbusBackendTest, OpenFailsUnavailableNamingDriveAndAddress) {
  StartFakes();
  const int port = FreePort();
  options_.theta4.port = port;
  backend_ = NewModbusBackend(options_, &clock_);
  const absl::Status s = backend_->Open();
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable) << s;
  EXPECT_THAT(
      std::string(s.message()),
      AllOf(HasSubstr("theta4"), HasSubstr("127.0.0.1:" + std::to_string(port)),
            HasSubstr("Connection refused")));
  JointState js;
  EXPECT_EQ(backend_->ReadState(&js), absl::StatusCode::kFailedPrecondition);
}

TEST_F(ModbusBackendTest, OpenConfiguresWatchdogAndCspAndIsIdempotent) {
  StartFakes();
  options_.watchdog_ms = 250;
  ASSERT_NO_FATAL_FAILURE(Open());
  EXPECT_EQ(fake1_->watchdog_ms(), 250);
  EXPECT_EQ(fake4_->watchdog_ms(), 250);
  EXPECT_EQ(fake1_->mode_of_operation(),
            cia402::kModeCyclicSynchronousPosition);
  EXPECT_EQ(fake4_->mode_of_operation(),
            cia402::kModeCyclicSynchronousPosition);
  EXPECT_TRUE(backend_->Open().ok());
  EXPECT_EQ(backend_->name(), "modbus");
  const core::BackendCapabilities caps = backend_->capabilities();
  EXPECT_EQ(caps.max_cycle_hz, options_.bus_cycle_hz);
  EXPECT_EQ(caps.digital_outputs, 0);
  EXPECT_EQ(backend_->SetDigitalOutput(0, true).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(backend_->SetDigitalOutput(-1, true).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(backend_->emergency_stop_active());
  // Absolute encoders: referenced after the first good reading.
  EXPECT_TRUE(backend_->referenced());
  // Disabled: feedback, not enabled, setpoints refused.
  auto s = Read();
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE(s->enabled);
  EXPECT_EQ(s->fault_word, 0u);
  EXPECT_EQ(Write(0.0, 0.0), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(Write(NAN, 0.0), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(StateOf(*fake1_), State::kSwitchOnDisabled);
}

TEST_F(ModbusBackendTest, EnableStepsTheStateMachineBumplessly) {
  StartFakes(5000, -7000);
  ASSERT_NO_FATAL_FAILURE(Open());
  EXPECT_EQ(StateOf(*fake1_), State::kSwitchOnDisabled);
  const absl::Status s = backend_->Enable();
  ASSERT_TRUE(s.ok()) << s;
  EXPECT_EQ(StateOf(*fake1_), State::kOperationEnabled);
  EXPECT_EQ(StateOf(*fake4_), State::kOperationEnabled);
  // The first CSP target is where the drive stood.
  EXPECT_EQ(fake1_->target_counts(), 5000);
  EXPECT_EQ(fake4_->target_counts(), -7000);
  auto js = Read();
  ASSERT_TRUE(js.ok()) << js.status();
  EXPECT_TRUE(js->enabled);
  EXPECT_EQ(js->fault_word, 0u);
  SleepMs(200);
  EXPECT_LE(std::abs(fake1_->position_counts() - (5000)), 1);
  EXPECT_LE(std::abs(fake4_->position_counts() - (-7000)), 1);
  js = Read();
  ASSERT_TRUE(js.ok());
  EXPECT_NEAR(js->position.theta1_rad,
              ExpectedRad(options_.theta1.scaling, 5000), 1e-9);
  EXPECT_NEAR(js->position.theta4_rad,
              ExpectedRad(options_.theta4.scaling, -7000), 1e-9);
  EXPECT_TRUE(backend_->Enable().ok());  // idempotent
  // Disable: power off.
  backend_->Disable();
  EXPECT_TRUE(WaitFor(
      [&] {
        return StateOf(*fake1_) == State::kSwitchOnDisabled &&
               StateOf(*fake4_) == State::kSwitchOnDisabled;
      },
      10000));
  EXPECT_EQ(Write(0.0, 0.0), absl::StatusCode::kFailedPrecondition);
}

TEST_F(ModbusBackendTest, EnableTimesOutNamingTheDriveState) {
  StartFakes();
  options_.enable_timeout_ns = 1'000'000;  // far less than three bus cycles
  ASSERT_NO_FATAL_FAILURE(Open());
  const absl::Status s = backend_->Enable();
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded) << s;
  EXPECT_THAT(std::string(s.message()),
              MatchesRegex("theta[14] did not reach operation "
                           "enabled within 1 ms \\(state .+\\)"));
  // Never left half-enabled.
  SleepMs(100);
  EXPECT_NE(StateOf(*fake1_), State::kOperationEnabled);
  EXPECT_NE(StateOf(*fake4_), State::kOperationEnabled);
}

TEST_F(ModbusBackendTest, SetpointsReachTheDrivesScaled) {
  StartFakes(1000, -2000);
  options_.theta1.scaling = {131072, 3.5, -1, 1000};
  options_.theta4.scaling = {10000, 1.0, 1, -2000};
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  auto js = Read();
  ASSERT_TRUE(js.ok());
  EXPECT_NEAR(js->position.theta1_rad, 0.0, 1e-9);
  EXPECT_NEAR(js->position.theta4_rad, 0.0, 1e-9);
  // Latest wins: only the last of these reaches the drives.
  ASSERT_EQ(Write(0.9, 0.9), absl::StatusCode::kOk);
  ASSERT_EQ(Write(-0.5, 0.5), absl::StatusCode::kOk);
  ASSERT_EQ(Write(0.3, -0.2), absl::StatusCode::kOk);
  const int64_t c1 = ExpectedCounts(options_.theta1.scaling, 0.3);
  const int64_t c4 = ExpectedCounts(options_.theta4.scaling, -0.2);
  EXPECT_EQ(c1, 1000 - 21904);  // -0.3 * 131072 * 3.5 / 2pi = -21903.8
  EXPECT_TRUE(WaitFor(
      [&] {
        return fake1_->target_counts() == c1 && fake4_->target_counts() == c4;
      },
      10000))
      << fake1_->target_counts() << " " << fake4_->target_counts();
  EXPECT_TRUE(WaitFor(
      [&] {
        return std::abs(fake1_->position_counts() - c1) <= 2 &&
               std::abs(fake4_->position_counts() - c4) <= 2;
      },
      10000))
      << fake1_->position_counts() << " " << fake4_->position_counts();
  // Feedback read after that: two more bus cycles, counted (the second
  // began after the drives got there).
  const uint64_t arrived_cycle = Diag().cycles;
  ASSERT_TRUE(
      WaitFor([&] { return Diag().cycles >= arrived_cycle + 2; }, 10000));
  js = Read();
  ASSERT_TRUE(js.ok());
  EXPECT_NEAR(js->position.theta1_rad,
              ExpectedRad(options_.theta1.scaling, fake1_->position_counts()),
              2 * kTwoPi / (131072 * 3.5));
  EXPECT_NEAR(js->position.theta4_rad,
              ExpectedRad(options_.theta4.scaling, fake4_->position_counts()),
              2 * kTwoPi / 10000);
  EXPECT_NEAR(js->position.theta1_rad, 0.3, 1e-3);
  EXPECT_NEAR(js->position.theta4_rad, -0.2, 2e-3);
  EXPECT_GT(js->timestamp_ns, 0);
  const BusDiagnostics d = Diag();
  EXPECT_GE(d.cycles, arrived_cycle + 2);
  EXPECT_GT(d.cycle_time_mean_s, 0.0);
  EXPECT_GE(d.cycle_time_max_s, d.cycle_time_mean_s);
  EXPECT_EQ(d.timeouts + d.exceptions + d.crc_errors + d.other_errors, 0u)
      << d.last_error;
}

TEST_F(ModbusBackendTest, PositionUnwrapsAcrossThe32BitBoundary) {
  const int64_t start = (int64_t{1} << 31) - 3000;
  StartFakes(start, 0);
  options_.theta1.scaling = {131072, 1.0, 1, start};
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  auto js = Read();
  ASSERT_TRUE(js.ok());
  EXPECT_NEAR(js->position.theta1_rad, 0.0, 1e-9);
  const double goal = 6000 * kTwoPi / 131072;  // 3000 counts past 2^31
  ASSERT_EQ(Write(goal, 0.0), absl::StatusCode::kOk);
  const int64_t expected = ExpectedCounts(options_.theta1.scaling, goal);
  EXPECT_EQ(expected, (int64_t{1} << 31) + 3000);
  double last = 0.0, largest_step = 0.0;
  const bool arrived = WaitFor(
      [&] {
        auto s = Read();
        if (!s.ok()) return false;
        largest_step =
            std::max(largest_step, std::fabs(s->position.theta1_rad - last));
        last = s->position.theta1_rad;
        return std::abs(fake1_->position_counts() - expected) <= 2 &&
               std::fabs(last - goal) < 3 * kTwoPi / 131072;
      },
      10000);
  EXPECT_TRUE(arrived) << fake1_->position_counts() << " rad " << last;
  EXPECT_EQ(fake1_->target_counts(), expected);
  EXPECT_LT(largest_step, 0.5) << "a wrap would jump by 2^32 counts";
}

TEST_F(ModbusBackendTest, ExceptionResponsesAreCountedAndFault) {
  StartFakes();
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  fake4_->InjectFault(FakeFault::kExceptionResponses);
  EXPECT_TRUE(WaitFor(
      [&] { return (FaultWord() & core::kFaultCommTimeout) != 0; }, 10000));
  EXPECT_TRUE(WaitFor([&] { return !Read().ok(); }, 10000));
  const BusDiagnostics d = Diag();
  EXPECT_GT(d.exceptions, 0u);
  EXPECT_EQ(d.last_error,
            "theta4 read statusword (0x6041): Slave device or server failure");
  EXPECT_EQ(Write(0.0, 0.0), absl::StatusCode::kUnavailable);
  EXPECT_EQ(backend_->Enable().code(), absl::StatusCode::kFailedPrecondition);
  // The other drive stops.
  EXPECT_TRUE(WaitFor(
      [&] { return StateOf(*fake1_) != State::kOperationEnabled; }, 10000));
}

TEST_F(ModbusBackendTest, NoResponseTimesOutAndFeedbackGoesStale) {
  StartFakes();
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  fake1_->InjectFault(FakeFault::kNoResponse);
  // Stale once the feedback is stale_feedback_ns (300 ms) old, judged by
  // the clock, not by the I/O thread, which waits in a 500 ms response
  // timeout meanwhile. Gated on the backend's own stamps of its feedback
  // (read on the same clock), not on how fast this thread polls:
  // - a reading is never handed out older than 300 ms: when ReadState
  //   answers, its clock is at least the one read just before the call;
  // - it goes stale only past 300 ms: the failing ReadState's clock is at
  //   most the one read just after the call, and theta1's last feedback is
  //   no older than the last reading handed out.
  const int64_t stale_ns = options_.stale_feedback_ns;
  int64_t last_ok_ns = 0, oldest_handed_out_ns = 0, failed_after_ns = 0;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(WaitFor(
      [&] {
        const int64_t before = clock_.NowNs();
        JointState s;
        if (backend_->ReadState(&s) == absl::StatusCode::kOk) {
          last_ok_ns = s.timestamp_ns;
          oldest_handed_out_ns =
              std::max(oldest_handed_out_ns, before - s.timestamp_ns);
          return false;
        }
        failed_after_ns = clock_.NowNs();
        return true;
      },
      10000));
  EXPECT_LE(oldest_handed_out_ns, stale_ns);
  ASSERT_GT(last_ok_ns, 0);
  EXPECT_GT(failed_after_ns - last_ok_ns, stale_ns);
  RecordProperty("stale_after_ms",
                 std::to_string(std::chrono::duration<double, std::milli>(
                                    std::chrono::steady_clock::now() - t0)
                                    .count()));
  JointState js;
  EXPECT_EQ(backend_->ReadState(&js), absl::StatusCode::kUnavailable);
  EXPECT_NE(js.fault_word & core::kFaultCommTimeout, 0u);
  EXPECT_FALSE(js.enabled);
  // The I/O thread's own timeouts come later (500 ms each). The first may
  // be any request the silence caught; then each cycle's first request
  // times out, the statusword read.
  const std::string timed_out =
      "theta1 read statusword (0x6041): Connection timed out";
  EXPECT_TRUE(WaitFor(
      [&] {
        const BusDiagnostics d = Diag();
        return d.timeouts > 0 && d.last_error == timed_out;
      },
      10000))
      << Diag().last_error;
  const BusDiagnostics d = Diag();
  EXPECT_GT(d.timeouts, 0u);
  // While the drive stays silent, the fault persists and says who.
  const absl::Status r = backend_->ResetFaults();
  EXPECT_EQ(r.code(), absl::StatusCode::kFailedPrecondition) << r;
  EXPECT_THAT(std::string(r.message()),
              AllOf(HasSubstr("theta1"), HasSubstr("communication timeout")));
  // Answering again: fresh feedback, the latched bit until ResetFaults.
  fake1_->ClearFault();
  EXPECT_TRUE(WaitFor([&] { return Read().ok(); }, 10000));
  EXPECT_NE(FaultWord() & core::kFaultCommTimeout, 0u);
  const absl::Status r2 = backend_->ResetFaults();
  EXPECT_TRUE(r2.ok()) << r2;
  EXPECT_EQ(FaultWord(), 0u);
  EXPECT_TRUE(backend_->Enable().ok());
}

TEST_F(ModbusBackendTest, DroppedConnectionReconnectsOnlyAfterResetFaults) {
  StartFakes();
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  fake4_->InjectFault(FakeFault::kDropConnection);
  EXPECT_TRUE(WaitFor(
      [&] { return (FaultWord() & core::kFaultCommTimeout) != 0; }, 10000));
  {
    JointState js;
    backend_->ReadState(&js);
    EXPECT_FALSE(js.enabled);
  }
  BusDiagnostics d = Diag();
  EXPECT_GT(d.other_errors, 0u);
  EXPECT_THAT(d.last_error,
              MatchesRegex("theta4 (read|write) [a-z_]+ \\(0x[0-9A-F]{4}\\): "
                           ".+"));
  // No reconnect by itself, however long it waits.
  SleepMs(400);
  EXPECT_FALSE(Read().ok());
  EXPECT_EQ(Diag().reconnects, 0u);
  EXPECT_EQ(backend_->Enable().code(), absl::StatusCode::kFailedPrecondition);
  // The drive lost its client while enabled: its watchdog faulted it.
  EXPECT_TRUE(
      WaitFor([&] { return StateOf(*fake4_) == State::kFault; }, 10000));
  const absl::Status r = backend_->ResetFaults();
  ASSERT_TRUE(r.ok()) << r;
  EXPECT_EQ(Diag().reconnects, 1u);
  auto js = Read();
  ASSERT_TRUE(js.ok()) << js.status();
  EXPECT_EQ(js->fault_word, 0u);
  EXPECT_FALSE(js->enabled);  // re-enable is explicit
  EXPECT_EQ(StateOf(*fake4_), State::kSwitchOnDisabled);
  const absl::Status e = backend_->Enable();
  EXPECT_TRUE(e.ok()) << e;
  EXPECT_EQ(StateOf(*fake4_), State::kOperationEnabled);
}

TEST_F(ModbusBackendTest, DriveFaultIsReportedAndReset) {
  StartFakes(300, 400);
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  fake4_->InjectFault(FakeFault::kDriveFault, 0x5530);
  EXPECT_TRUE(WaitFor(
      [&] { return (FaultWord() & core::kFaultDriveTheta4) != 0; }, 10000));
  EXPECT_EQ(FaultWord() & core::kFaultDriveTheta1, 0u);
  auto js = Read();
  ASSERT_TRUE(js.ok());  // the feedback itself is fine
  EXPECT_FALSE(js->enabled);
  EXPECT_TRUE(
      WaitFor([&] { return Diag().drive_error_code[1] == 0x5530; }, 10000));
  EXPECT_EQ(Write(0.0, 0.0), absl::StatusCode::kFailedPrecondition);
  const absl::Status e = backend_->Enable();
  EXPECT_EQ(e.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(e.message()),
              AllOf(HasSubstr("drive theta4"), HasSubstr("theta4: fault"),
                    HasSubstr("0x5530")));
  // The healthy drive brakes and powers off.
  EXPECT_TRUE(
      WaitFor([&] { return !cia402::PowerOn(StateOf(*fake1_)); }, 10000));
  EXPECT_TRUE(
      WaitFor([&] { return StateOf(*fake4_) == State::kFault; }, 10000));
  const absl::Status r = backend_->ResetFaults();
  ASSERT_TRUE(r.ok()) << r;
  EXPECT_EQ(FaultWord(), 0u);
  EXPECT_EQ(StateOf(*fake4_), State::kSwitchOnDisabled);
  const absl::Status e2 = backend_->Enable();
  EXPECT_TRUE(e2.ok()) << e2;
}

// Sends theta1 towards a far target and waits until it moves fast.
void StartAFastMove(core::Backend* backend, const FakeDrive& fake) {
  JointState js;
  ASSERT_EQ(backend->ReadState(&js), absl::StatusCode::kOk);
  ASSERT_EQ(
      backend->WriteSetpoint(JointSetpoint{
          {js.position.theta1_rad + 20.0, js.position.theta4_rad}, {0.0, 0.0}}),
      absl::StatusCode::kOk);
  // Near its velocity limit, so that its quick-stop ramp (the limit in
  // 50 ms) lasts tens of ms, plus the bus cycle that sees it at rest: a
  // window the 1 ms polls of WatchTheStop see by construction.
  const double fast = 0.9 * FakeDriveOptions{}.max_velocity_counts_per_s;
  ASSERT_TRUE(WaitFor(
      [&] { return std::fabs(fake.velocity_counts_per_s()) > fast; }, 10000));
}

// Polls the fake every millisecond: whether it showed quick stop active
// before it ended switched off, and where it came to rest.
struct StopWatch {
  bool saw_quick_stop = false;
  bool switched_off = false;
};
StopWatch WatchTheStop(const FakeDrive& fake, int timeout_ms) {
  StopWatch w;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    const State s = StateOf(fake);
    w.saw_quick_stop |= s == State::kQuickStopActive;
    if (s == State::kSwitchOnDisabled) {
      w.switched_off = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return w;
}

// QuickStop brakes on the drive's ramp (it stops short of the target it
// was following), then switches the drive off; it is not a fault.
TEST_F(ModbusBackendTest, QuickStopBrakesOnTheDriveRampThenSwitchesOff) {
  StartFakes();
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  ASSERT_NO_FATAL_FAILURE(StartAFastMove(backend_.get(), *fake1_));
  backend_->QuickStop();
  EXPECT_EQ(Write(0.0, 0.0), absl::StatusCode::kFailedPrecondition);
  const StopWatch w = WatchTheStop(*fake1_, 10000);
  EXPECT_TRUE(w.saw_quick_stop);
  EXPECT_TRUE(w.switched_off);
  EXPECT_EQ(fake1_->velocity_counts_per_s(), 0.0);
  EXPECT_GT(std::llabs(fake1_->target_counts() - fake1_->position_counts()),
            100'000);  // braked, did not follow on to the target
  EXPECT_TRUE(WaitFor(
      [&] { return StateOf(*fake4_) == State::kSwitchOnDisabled; }, 10000));
  auto js = Read();
  ASSERT_TRUE(js.ok());
  EXPECT_FALSE(js->enabled);
  EXPECT_EQ(js->fault_word, 0u);
  const absl::Status e = backend_->Enable();
  EXPECT_TRUE(e.ok()) << e;
}

// An emergency-stop input on theta1's digital inputs (bit 16, active low):
// pressed while moving, the backend quick-stops both drives by itself,
// reports it, and refuses Enable and the reset until it is released.
TEST_F(ModbusBackendTest, EmergencyStopInputQuickStopsAndBlocksEnable) {
  StartFakes();
  options_.emergency_stop_input = EmergencyStopInput{};
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  EXPECT_FALSE(backend_->emergency_stop_active());
  ASSERT_NO_FATAL_FAILURE(StartAFastMove(backend_.get(), *fake1_));
  fake1_->SetDigitalInputs(0);  // the button opens the circuit
  const StopWatch w = WatchTheStop(*fake1_, 10000);
  EXPECT_TRUE(w.saw_quick_stop);
  EXPECT_TRUE(w.switched_off);
  EXPECT_TRUE(backend_->emergency_stop_active());
  EXPECT_NE(FaultWord() & core::kFaultEmergencyStop, 0u);
  const absl::Status e = backend_->Enable();
  EXPECT_EQ(e.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(e.message()),
              HasSubstr("emergency-stop input active (theta1 digital_inputs "
                        "bit 16 low)"));
  EXPECT_EQ(backend_->ResetFaults().code(),
            absl::StatusCode::kFailedPrecondition);
  fake1_->SetDigitalInputs(1u << 16);  // released
  EXPECT_TRUE(
      WaitFor([&] { return !backend_->emergency_stop_active(); }, 10000));
  const absl::Status r = backend_->ResetFaults();
  ASSERT_TRUE(r.ok()) << r;
  EXPECT_EQ(FaultWord(), 0u);
  const absl::Status e2 = backend_->Enable();
  EXPECT_TRUE(e2.ok()) << e2;
}

// Digital outputs are bits of one drive's 0x60FE, written by the I/O thread
// after a change, enabled or not; an index beyond the configured count is
// refused naming it.
TEST_F(ModbusBackendTest, DigitalOutputsReachTheDrivesRegister) {
  options_.registers.digital_outputs = 0x2020;  // a vendor-area address
  StartFakes();
  options_.digital_outputs = DigitalOutputs{1, 4};  // theta4's drive
  ASSERT_NO_FATAL_FAILURE(Open());
  EXPECT_EQ(backend_->capabilities().digital_outputs, 4);
  ASSERT_TRUE(backend_->SetDigitalOutput(0, true).ok());
  ASSERT_TRUE(backend_->SetDigitalOutput(3, true).ok());
  EXPECT_TRUE(
      WaitFor([&] { return fake4_->digital_outputs() == 0b1001u; }, 10000));
  ASSERT_TRUE(backend_->SetDigitalOutput(0, false).ok());
  EXPECT_TRUE(
      WaitFor([&] { return fake4_->digital_outputs() == 0b1000u; }, 10000));
  EXPECT_EQ(fake1_->digital_outputs(), 0u);  // the other drive untouched
  const absl::Status bad = backend_->SetDigitalOutput(4, true);
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.message()),
              HasSubstr("digital output 4 does not exist (the modbus backend "
                        "has 4 outputs"));
  EXPECT_EQ(Diag().exceptions, 0u);
}

TEST_F(ModbusBackendTest, FaultedDriveRefusesEnable) {
  StartFakes();
  fake1_->InjectFault(FakeFault::kDriveFault, 0x2310);
  ASSERT_NO_FATAL_FAILURE(Open());
  EXPECT_NE(FaultWord() & core::kFaultDriveTheta1, 0u);
  const absl::Status e = backend_->Enable();
  EXPECT_EQ(e.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(e.message()),
              HasSubstr("theta1: fault (error code 0x2310)"));
  EXPECT_EQ(Diag().drive_error_code[0], 0x2310);
  EXPECT_TRUE(backend_->ResetFaults().ok());
  EXPECT_TRUE(backend_->Enable().ok());
}

TEST_F(ModbusBackendTest, OrderlyCloseDisablesTheDrives) {
  StartFakes();
  options_.watchdog_ms = 200;
  ASSERT_NO_FATAL_FAILURE(OpenAndEnable());
  backend_.reset();
  EXPECT_EQ(StateOf(*fake1_), State::kSwitchOnDisabled);
  EXPECT_EQ(StateOf(*fake4_), State::kSwitchOnDisabled);
  SleepMs(400);  // past the watchdog: nothing to trip it when disabled
  EXPECT_EQ(StateOf(*fake1_), State::kSwitchOnDisabled);
}

// A backend in a process that dies while the drives are enabled (the
// server crashed): the drives' watchdog, configured at Open, stops them.
TEST_F(ModbusBackendTest, DeadServerTripsTheDrivesWatchdog) {
#if defined(__SANITIZE_ADDRESS__)
  // The forked child (a copy of a multi-threaded sanitized process) does
  // not enable in time under ASan; the normal build and
  // tests/python/test_modbus_fake.py (SIGKILL of d2deltad) cover this.
  GTEST_SKIP() << "fork of a sanitized multi-threaded process";
#endif
  StartFakes();
  options_.watchdog_ms = 200;
  ASSERT_TRUE(options_.Validate().ok());
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(ready[0]);
    core::SteadyClock clock;
    std::unique_ptr<core::Backend> b = NewModbusBackend(options_, &clock);
    if (!b->Open().ok()) _exit(2);
    if (!b->Enable().ok()) _exit(3);
    const char c = 'e';
    if (write(ready[1], &c, 1) != 1) _exit(4);
    while (true) pause();
  }
  close(ready[1]);
  pollfd p{ready[0], POLLIN, 0};
  char c = 0;
  const bool enabled = poll(&p, 1, 5000) == 1 && read(ready[0], &c, 1) == 1;
  close(ready[0]);
  EXPECT_TRUE(enabled) << "the child did not enable the drives";
  EXPECT_EQ(StateOf(*fake1_), State::kOperationEnabled);
  EXPECT_EQ(fake1_->watchdog_ms(), 200);
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(WaitFor(
      [&] {
        return StateOf(*fake1_) == State::kFault &&
               StateOf(*fake4_) == State::kFault;
      },
      10000));
  // The watchdog's doing, by its error code (nothing else sets 0x8130);
  // that it trips after watchdog_ms and not before is fake_drive_test's.
  // How long it took (watchdog_ms, the fault reaction's braking, the
  // fake's dynamics step) is reported, not gated.
  EXPECT_EQ(fake1_->error_code(), 0x8130);
  EXPECT_EQ(fake4_->error_code(), 0x8130);
  RecordProperty("watchdog_fault_after_ms",
                 std::to_string(std::chrono::duration<double, std::milli>(
                                    std::chrono::steady_clock::now() - t0)
                                    .count()));
}

TEST_F(ModbusBackendTest, HomingReferencesTheDrive) {
  StartFakes(12345, 777);
  options_.theta1.referencing = Referencing::kHoming;
  options_.theta1.homing_method = 35;  // the current position is home
  ASSERT_NO_FATAL_FAILURE(Open());
  EXPECT_FALSE(backend_->referenced());
  const absl::Status s = backend_->Enable();
  ASSERT_TRUE(s.ok()) << s;
  EXPECT_TRUE(backend_->referenced());
  EXPECT_EQ(fake1_->mode_of_operation(),
            cia402::kModeCyclicSynchronousPosition);
  EXPECT_EQ(StateOf(*fake1_), State::kOperationEnabled);
  // Homed where it stood: counter re-zeroed, held there (no jump back).
  EXPECT_EQ(fake1_->target_counts(), 0);
  SleepMs(100);
  EXPECT_LE(std::abs(fake1_->position_counts() - (0)), 1);
  EXPECT_LE(std::abs(fake4_->position_counts() - (777)), 1);
  auto js = Read();
  ASSERT_TRUE(js.ok());
  EXPECT_NEAR(js->position.theta1_rad, 0.0, 1e-4);
  // Motion in the homed frame.
  ASSERT_EQ(Write(0.1, js->position.theta4_rad), absl::StatusCode::kOk);
  EXPECT_TRUE(WaitFor(
      [&] {
        return fake1_->target_counts() ==
               ExpectedCounts(options_.theta1.scaling, 0.1);
      },
      10000));
  // Homed once: a second Enable does not home again.
  backend_->Disable();
  EXPECT_TRUE(backend_->Enable().ok());
  EXPECT_TRUE(backend_->referenced());
}

TEST_F(ModbusBackendTest, FailedHomingFailsEnable) {
  StartFakes(12345, 0);
  options_.theta1.referencing = Referencing::kHoming;
  options_.theta1.homing_method = 1;  // the fake knows only 35 and 37
  ASSERT_NO_FATAL_FAILURE(Open());
  const absl::Status s = backend_->Enable();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition) << s;
  EXPECT_EQ(util::ErrorReason(s), util::kReasonBackendRefused);
  EXPECT_THAT(std::string(s.message()),
              HasSubstr("theta1 homing failed (method 1"));
  EXPECT_FALSE(backend_->referenced());
  EXPECT_TRUE(WaitFor(
      [&] { return StateOf(*fake1_) != State::kOperationEnabled; }, 10000));
}

// ---------------------------------------------------------------------------
// Both drives on one RTU line: a socat pty pair, the backend at one end,
// the two fakes (one multi-drop line) at the other.

TEST(ModbusBackendRtuTest, BothDrivesOnOneLine) {
  std::string why;
  std::unique_ptr<test_util::PtyPair> pty = test_util::PtyPair::Start(&why);
  if (pty == nullptr) D2DELTA_SKIP_OR_FAIL(why);
  FakeDriveOptions f1 = FakeOptions(1, 100), f4 = FakeOptions(7, -100);
  f1.serial_device = f4.serial_device = pty->second();
  auto fakes = FakeDrive::StartRtuLine({f1, f4});
  ASSERT_TRUE(fakes.ok()) << fakes.status();
  FakeDrive& fake1 = *(*fakes)[0];
  FakeDrive& fake4 = *(*fakes)[1];

  ModbusBackendOptions o;
  o.transport = Transport::kRtu;
  o.serial_device = pty->first();
  o.theta1.unit_id = 1;
  o.theta4.unit_id = 7;
  o.bus_cycle_hz = 50.0;
  // As the fixture's: more than a stall of the fake, of socat or of the I/O
  // thread (each a process or thread of its own here) under load, so the
  // no-errors check below cannot trip on one.
  o.response_timeout_ns = 500'000'000;
  o.stale_feedback_ns = 400'000'000;
  o.watchdog_ms = 500;
  ASSERT_TRUE(o.Validate().ok()) << o.Validate();
  core::SteadyClock clock;
  std::unique_ptr<core::Backend> b = NewModbusBackend(o, &clock);
  const absl::Status open = b->Open();
  ASSERT_TRUE(open.ok()) << open;
  EXPECT_EQ(fake1.watchdog_ms(), 500);
  EXPECT_EQ(fake4.watchdog_ms(), 500);
  const absl::Status enable = b->Enable();
  ASSERT_TRUE(enable.ok()) << enable;
  EXPECT_EQ(cia402::Decode(fake1.statusword()), State::kOperationEnabled);
  EXPECT_EQ(cia402::Decode(fake4.statusword()), State::kOperationEnabled);
  EXPECT_EQ(fake1.target_counts(), 100);
  EXPECT_EQ(fake4.target_counts(), -100);
  ASSERT_EQ(b->WriteSetpoint(JointSetpoint{{0.05, -0.05}, {0.0, 0.0}}),
            absl::StatusCode::kOk);
  const int64_t c1 = ExpectedCounts(o.theta1.scaling, 0.05);
  const int64_t c4 = ExpectedCounts(o.theta4.scaling, -0.05);
  EXPECT_TRUE(WaitFor(
      [&] {
        return fake1.target_counts() == c1 && fake4.target_counts() == c4;
      },
      10000));
  EXPECT_TRUE(WaitFor(
      [&] {
        JointState js;
        return b->ReadState(&js) == absl::StatusCode::kOk &&
               std::fabs(js.position.theta1_rad - 0.05) < 1e-3 &&
               std::fabs(js.position.theta4_rad + 0.05) < 1e-3;
      },
      10000));
  BusDiagnostics d;
  ASSERT_TRUE(GetBusDiagnostics(*b, &d));
  EXPECT_GT(d.cycles, 5u);
  EXPECT_EQ(d.timeouts + d.exceptions + d.crc_errors + d.other_errors, 0u)
      << d.last_error;
  // A silent unit on the line: timeouts, named.
  fake4.InjectFault(FakeFault::kNoResponse);
  EXPECT_TRUE(WaitFor(
      [&] {
        JointState js;
        return b->ReadState(&js) == absl::StatusCode::kUnavailable;
      },
      10000));
  // Stale (400 ms) before the I/O thread's 500 ms timeout ends: wait for
  // it. The first timeout may be any request the silence caught; then each
  // cycle's first request to theta4 times out, the statusword read.
  const std::string timed_out =
      "theta4 read statusword (0x6041): Connection timed out";
  EXPECT_TRUE(WaitFor(
      [&] {
        return GetBusDiagnostics(*b, &d) && d.timeouts > 0 &&
               d.last_error == timed_out;
      },
      10000))
      << d.last_error;
  EXPECT_GT(d.timeouts, 0u);
  b.reset();
}

}  // namespace
}  // namespace d2delta::modbus
