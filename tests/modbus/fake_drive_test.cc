// The fake drive seen from the wire: a plain libmodbus client (TCP, and RTU
// over a socat pty pair) drives its CiA 402 state machine, CSP motion,
// homing, watchdog and injected faults.

#include "d2delta/modbus/fake_drive.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <modbus/modbus.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "d2delta/modbus/cia402.h"
#include "d2delta/modbus/register_map.h"
#include "tests/modbus/pty_pair.h"
#include "tests/skip_or_fail.h"

namespace d2delta::modbus {
namespace {

using cia402::Decode;
using cia402::State;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

// Polls `done` every 2 ms for up to `timeout_ms`: generous by default, so
// that it fails a hang, not a slow machine (it returns as soon as `done`).
template <typename F>
bool WaitUntil(F done, int timeout_ms = 10000) {
  const auto deadline = Clock::now() + std::chrono::milliseconds(timeout_ms);
  while (Clock::now() < deadline) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

void SleepMs(int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

// A raw libmodbus client (what the backend uses, without the backend).
class Client {
 public:
  static std::unique_ptr<Client> Tcp(int port, int unit = 1) {
    auto c = std::unique_ptr<Client>(
        new Client(modbus_new_tcp("127.0.0.1", port), unit));
    if (!c->Connect()) return nullptr;
    return c;
  }
  static std::unique_ptr<Client> Rtu(const std::string& device, int unit) {
    auto c = std::unique_ptr<Client>(
        new Client(modbus_new_rtu(device.c_str(), 115200, 'N', 8, 1), unit));
    if (!c->Connect()) return nullptr;
    return c;
  }
  ~Client() {
    modbus_close(ctx_);
    modbus_free(ctx_);
  }

  bool Connect() { return modbus_connect(ctx_) == 0; }
  bool Reconnect() {
    modbus_close(ctx_);
    return Connect();
  }
  void SetUnit(int unit) { modbus_set_slave(ctx_, unit); }
  modbus_t* ctx() { return ctx_; }
  void SetResponseTimeoutMs(int ms) {
    modbus_set_response_timeout(ctx_, 0, static_cast<uint32_t>(ms) * 1000);
  }

  /// -1 and errno on failure.
  int Read(int address, int count, uint16_t* out) {
    return modbus_read_registers(ctx_, address, count, out);
  }
  int Write(int address, uint16_t value) {
    return modbus_write_register(ctx_, address, value);
  }

  uint16_t ReadOk(int address) {
    uint16_t v = 0;
    EXPECT_EQ(Read(address, 1, &v), 1)
        << "read 0x" << std::hex << address << ": " << modbus_strerror(errno);
    return v;
  }
  void WriteOk(int address, uint16_t value) {
    EXPECT_EQ(Write(address, value), 1)
        << "write 0x" << std::hex << address << ": " << modbus_strerror(errno);
  }
  uint32_t Read32Ok(int address, WordOrder order) {
    uint16_t w[2] = {0, 0};
    EXPECT_EQ(Read(address, 2, w), 2) << modbus_strerror(errno);
    return JoinWords(w, order);
  }
  void Write32Ok(int address, uint32_t value, WordOrder order) {
    uint16_t w[2];
    SplitWords(value, order, w);
    EXPECT_EQ(modbus_write_registers(ctx_, address, 2, w), 2)
        << modbus_strerror(errno);
  }
  State StateOk(const RegisterMap& m) { return Decode(ReadOk(m.statusword)); }

 private:
  Client(modbus_t* ctx, int unit) : ctx_(ctx) {
    modbus_set_slave(ctx_, unit);
    SetResponseTimeoutMs(500);
  }
  modbus_t* ctx_;
};

// Shutdown, switch on, enable operation, checking each step's state.
void EnableOperation(Client& c, const RegisterMap& m) {
  ASSERT_TRUE(WaitUntil([&] {
    return c.StateOk(m) == State::kSwitchOnDisabled;
  })) << cia402::ToString(c.StateOk(m));
  c.WriteOk(m.controlword, cia402::kShutdown);
  EXPECT_EQ(c.StateOk(m), State::kReadyToSwitchOn);
  c.WriteOk(m.controlword, cia402::kSwitchOn);
  EXPECT_EQ(c.StateOk(m), State::kSwitchedOn);
  c.WriteOk(m.controlword, cia402::kEnableOperation);
  ASSERT_EQ(c.StateOk(m), State::kOperationEnabled);
}

std::unique_ptr<FakeDrive> StartOrDie(const FakeDriveOptions& options) {
  absl::StatusOr<std::unique_ptr<FakeDrive>> drive = FakeDrive::Start(options);
  EXPECT_TRUE(drive.ok()) << drive.status();
  return drive.ok() ? std::move(*drive) : nullptr;
}

class FakeDriveTcpTest : public ::testing::Test {
 protected:
  void SetUp() override {
    drive_ = StartOrDie(options_);
    ASSERT_NE(drive_, nullptr);
    ASSERT_GT(drive_->port(), 0);
    client_ = Client::Tcp(drive_->port());
    ASSERT_NE(client_, nullptr) << modbus_strerror(errno);
  }

  FakeDriveOptions options_;
  const RegisterMap& map_ = options_.registers;
  std::unique_ptr<FakeDrive> drive_;
  std::unique_ptr<Client> client_;
};

TEST_F(FakeDriveTcpTest, StandardSequenceEnablesOperation) {
  EnableOperation(*client_, map_);
  const uint16_t sw = client_->ReadOk(map_.statusword);
  EXPECT_NE(sw & cia402::kStatusVoltageEnabled, 0);
  EXPECT_NE(sw & cia402::kStatusRemote, 0);
  EXPECT_EQ(Decode(drive_->statusword()), State::kOperationEnabled);
  EXPECT_GE(drive_->requests(), 7u);

  // Disable operation, shutdown, disable voltage walk back down.
  client_->WriteOk(map_.controlword, cia402::kDisableOperation);
  EXPECT_EQ(client_->StateOk(map_), State::kSwitchedOn);
  client_->WriteOk(map_.controlword, cia402::kShutdown);
  EXPECT_EQ(client_->StateOk(map_), State::kReadyToSwitchOn);
  client_->WriteOk(map_.controlword, cia402::kDisableVoltage);
  EXPECT_EQ(client_->StateOk(map_), State::kSwitchOnDisabled);
  // Enable operation straight from switch on disabled is not a transition.
  client_->WriteOk(map_.controlword, cia402::kEnableOperation);
  EXPECT_EQ(client_->StateOk(map_), State::kSwitchOnDisabled);
}

TEST_F(FakeDriveTcpTest, RejectsRegistersItDoesNotHave) {
  uint16_t w[2];
  EXPECT_EQ(client_->Read(0x6062, 1, w), -1);  // between two objects
  EXPECT_EQ(errno, EMBXILADD);
  EXPECT_EQ(client_->Read(map_.modes_display, 2, w), -1);  // spans a gap
  EXPECT_EQ(errno, EMBXILADD);
  EXPECT_EQ(client_->Write(map_.statusword, 0x27), -1);  // read-only
  EXPECT_EQ(errno, EMBXILADD);
  EXPECT_EQ(client_->Read(map_.controlword, 2, w), 2);  // 0x6040..0x6041
  uint8_t bits[1];
  EXPECT_EQ(modbus_read_bits(client_->ctx(), 0, 1, bits), -1);  // coils
  EXPECT_EQ(errno, EMBXILFUN);
  EXPECT_EQ(client_->Read(map_.controlword, 200, w), -1);  // > 125
  EXPECT_EQ(errno, EMBMDATA);  // refused by the client library itself
}

TEST_F(FakeDriveTcpTest, OtherUnitIdsGetGatewayTargetFailed) {
  client_->SetUnit(5);
  uint16_t v;
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), -1);
  EXPECT_EQ(errno, EMBXGTAR);
  client_->SetUnit(MODBUS_TCP_SLAVE);  // 0xFF: "this device"
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), 1);
  client_->SetUnit(1);
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), 1);
}

TEST_F(FakeDriveTcpTest, HomingAtTheCurrentPositionAttains) {
  EnableOperation(*client_, map_);
  const WordOrder order = map_.word_order;
  client_->WriteOk(map_.modes_of_operation, cia402::kModeHoming);
  EXPECT_EQ(static_cast<int16_t>(client_->ReadOk(map_.modes_display)),
            cia402::kModeHoming);
  // Move away from 0 first: homing has something to do.
  client_->WriteOk(map_.modes_of_operation,
                   cia402::kModeCyclicSynchronousPosition);
  client_->Write32Ok(map_.target_position, 5000, order);
  ASSERT_TRUE(WaitUntil([&] { return drive_->position_counts() == 5000; }));
  client_->WriteOk(map_.modes_of_operation, cia402::kModeHoming);
  uint16_t sw = client_->ReadOk(map_.statusword);
  EXPECT_EQ(sw & cia402::kStatusHomingAttained, 0);

  client_->WriteOk(map_.controlword,
                   cia402::kEnableOperation | cia402::kHomingStart);
  sw = client_->ReadOk(map_.statusword);
  EXPECT_EQ(Decode(sw), State::kOperationEnabled);
  EXPECT_NE(sw & cia402::kStatusHomingAttained, 0);
  EXPECT_NE(sw & cia402::kStatusTargetReached, 0);
  EXPECT_EQ(sw & cia402::kStatusHomingError, 0);
  EXPECT_EQ(
      static_cast<int32_t>(client_->Read32Ok(map_.position_actual, order)), 0);
  EXPECT_EQ(drive_->position_counts(), 0);
  EXPECT_EQ(drive_->mode_of_operation(), cia402::kModeHoming);

  // An unsupported method is a homing error.
  client_->WriteOk(map_.controlword, cia402::kEnableOperation);
  client_->WriteOk(map_.homing_method, 1);
  client_->WriteOk(map_.controlword,
                   cia402::kEnableOperation | cia402::kHomingStart);
  sw = client_->ReadOk(map_.statusword);
  EXPECT_NE(sw & cia402::kStatusHomingError, 0);
  EXPECT_EQ(sw & cia402::kStatusHomingAttained, 0);
}

TEST_F(FakeDriveTcpTest, WatchdogFaultsWhenRequestsStop) {
  client_->WriteOk(map_.watchdog_ms, 150);
  EXPECT_EQ(drive_->watchdog_ms(), 150);
  EnableOperation(*client_, map_);
  // Requests every few ms keep it alive: a request every 5 ms against a
  // 150 ms watchdog, so only a stall of this thread (or the fake's) of 30
  // feed periods could trip it; under two CPU burners the scheduler wakes
  // a sleeper within milliseconds, and a VM pause (up to ~30 ms) stops the
  // fake's clock checks too.
  const auto until = Clock::now() + std::chrono::milliseconds(300);
  Clock::time_point last_sent;
  while (true) {
    // Before the request: the fake stamps it when it handles it, later.
    last_sent = Clock::now();
    ASSERT_EQ(client_->StateOk(map_), State::kOperationEnabled);
    if (last_sent >= until) break;
    SleepMs(5);
  }
  // Silence: it faults by itself, and not before 150 ms after the last
  // request (counted from before it was sent, so exact whatever the
  // scheduling: the fake's own stamp of it is later).
  ASSERT_TRUE(WaitUntil(
      [&] { return Decode(drive_->statusword()) == State::kFault; }, 10000));
  const auto silent_for = Clock::now() - last_sent;
  EXPECT_GT(silent_for, std::chrono::milliseconds(150));
  RecordProperty(
      "silent_ms",
      std::to_string(
          std::chrono::duration<double, std::milli>(silent_for).count()));
  EXPECT_EQ(drive_->error_code(), 0x8130);
  EXPECT_EQ(client_->StateOk(map_), State::kFault);
  EXPECT_EQ(client_->ReadOk(map_.error_code), 0x8130);
}

TEST_F(FakeDriveTcpTest, WatchdogOffByDefault) {
  EnableOperation(*client_, map_);
  EXPECT_EQ(drive_->watchdog_ms(), 0);
  // And silence does not fault it: twice the 150 ms above without a
  // request (a stalled fake could only let a wrong default pass, never
  // fail this).
  SleepMs(300);
  EXPECT_EQ(Decode(drive_->statusword()), State::kOperationEnabled);
}

TEST_F(FakeDriveTcpTest, LeavesNotReadyToSwitchOnByItself) {
  // At start it may still be "not ready"; it leaves on its own (on a step
  // of its dynamics thread). A generous deadline fails a fake that never
  // does; how long it took is reported.
  const auto start = Clock::now();
  EXPECT_TRUE(WaitUntil(
      [&] { return client_->StateOk(map_) == State::kSwitchOnDisabled; },
      10000));
  RecordProperty("left_after_ms",
                 std::to_string(std::chrono::duration<double, std::milli>(
                                    Clock::now() - start)
                                    .count()));
}

TEST_F(FakeDriveTcpTest, ExceptionResponsesAreServerFailures) {
  ASSERT_TRUE(WaitUntil(
      [&] { return client_->StateOk(map_) == State::kSwitchOnDisabled; }));
  drive_->InjectFault(FakeFault::kExceptionResponses);
  uint16_t v;
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), -1);
  EXPECT_EQ(errno, EMBXSFAIL);
  EXPECT_EQ(client_->Write(map_.controlword, cia402::kShutdown), -1);
  EXPECT_EQ(errno, EMBXSFAIL);
  drive_->ClearFault();
  // The write that failed was not applied.
  EXPECT_EQ(client_->StateOk(map_), State::kSwitchOnDisabled);
}

TEST_F(FakeDriveTcpTest, NoResponseTimesOut) {
  client_->SetResponseTimeoutMs(50);
  drive_->InjectFault(FakeFault::kNoResponse);
  const uint64_t before = drive_->requests();
  uint16_t v;
  const auto start = Clock::now();
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), -1);
  EXPECT_EQ(errno, ETIMEDOUT);
  // libmodbus waits out the whole timeout (a lower bound: stalls only add).
  EXPECT_GE(Clock::now() - start, std::chrono::milliseconds(45));
  EXPECT_EQ(drive_->requests(), before + 1);  // It got there.
  drive_->ClearFault();
  // Answering again. The generous timeout back: how fast this answer comes
  // is not what is tested.
  client_->SetResponseTimeoutMs(500);
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), 1);
}

TEST_F(FakeDriveTcpTest, DroppedConnectionThenReconnectWorks) {
  drive_->InjectFault(FakeFault::kDropConnection);
  uint16_t v;
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), -1);
  const int dropped_errno = errno;
  EXPECT_TRUE(dropped_errno == ECONNRESET || dropped_errno == EPIPE ||
              dropped_errno == EBADF)
      << modbus_strerror(dropped_errno);
  ASSERT_TRUE(client_->Reconnect()) << modbus_strerror(errno);
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), 1);
  // Once only.
  SleepMs(20);
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), 1);
}

TEST_F(FakeDriveTcpTest, NewConnectionReplacesTheOldOne) {
  auto second = Client::Tcp(drive_->port());
  ASSERT_NE(second, nullptr);
  uint16_t v;
  EXPECT_EQ(second->Read(map_.statusword, 1, &v), 1);
  client_->SetResponseTimeoutMs(100);
  EXPECT_EQ(client_->Read(map_.statusword, 1, &v), -1);  // closed
  EXPECT_EQ(second->Read(map_.statusword, 1, &v), 1);
}

TEST_F(FakeDriveTcpTest, DriveFaultAndFaultResetOnTheRisingEdge) {
  EnableOperation(*client_, map_);
  drive_->InjectFault(FakeFault::kDriveFault, 0x2310);
  ASSERT_TRUE(
      WaitUntil([&] { return client_->StateOk(map_) == State::kFault; }));
  EXPECT_EQ(client_->ReadOk(map_.error_code), 0x2310);
  // Enable operation does nothing in fault.
  client_->WriteOk(map_.controlword, cia402::kEnableOperation);
  EXPECT_EQ(client_->StateOk(map_), State::kFault);

  client_->WriteOk(map_.controlword, cia402::kFaultReset);  // rising edge
  EXPECT_EQ(client_->StateOk(map_), State::kSwitchOnDisabled);
  EXPECT_EQ(client_->ReadOk(map_.error_code), 0);
  EnableOperation(*client_, map_);

  // Bit 7 held high: a new fault is not reset until the bit rises again.
  client_->WriteOk(map_.controlword,
                   cia402::kEnableOperation | cia402::kFaultReset);
  drive_->InjectFault(FakeFault::kDriveFault, 0x5530);
  ASSERT_TRUE(
      WaitUntil([&] { return client_->StateOk(map_) == State::kFault; }));
  client_->WriteOk(map_.controlword, cia402::kFaultReset);
  EXPECT_EQ(client_->StateOk(map_), State::kFault);
  client_->WriteOk(map_.controlword, cia402::kDisableVoltage);
  client_->WriteOk(map_.controlword, cia402::kFaultReset);
  EXPECT_EQ(client_->StateOk(map_), State::kSwitchOnDisabled);
}

TEST_F(FakeDriveTcpTest, QuickStopDeceleratesAndHolds) {
  EnableOperation(*client_, map_);
  const WordOrder order = map_.word_order;
  client_->WriteOk(map_.modes_of_operation,
                   cia402::kModeCyclicSynchronousPosition);
  client_->Write32Ok(map_.target_position, 10'000'000, order);  // far away
  ASSERT_TRUE(WaitUntil([&] {
    return drive_->velocity_counts_per_s() >
           0.9 * options_.max_velocity_counts_per_s;
  }));
  client_->WriteOk(map_.controlword, cia402::kQuickStop);
  EXPECT_EQ(client_->StateOk(map_), State::kQuickStopActive);
  ASSERT_TRUE(WaitUntil([&] {
    return (client_->ReadOk(map_.statusword) & cia402::kStatusTargetReached) !=
           0;
  }));
  EXPECT_EQ(drive_->velocity_counts_per_s(), 0.0);
  EXPECT_EQ(
      static_cast<int32_t>(client_->Read32Ok(map_.velocity_actual, order)), 0);
  const int64_t stopped_at = drive_->position_counts();
  EXPECT_LT(stopped_at, 10'000'000);
  SleepMs(50);
  EXPECT_EQ(drive_->position_counts(), stopped_at);  // holds
  EXPECT_EQ(client_->StateOk(map_), State::kQuickStopActive);
  client_->WriteOk(map_.controlword, cia402::kDisableVoltage);
  EXPECT_EQ(client_->StateOk(map_), State::kSwitchOnDisabled);
}

TEST_F(FakeDriveTcpTest, RejectsBadOptions) {
  FakeDriveOptions o;
  o.unit_id = 0;
  EXPECT_EQ(FakeDrive::Start(o).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(FakeDrive::Start(o).status().message()),
              HasSubstr("unit_id = 0"));
  o = FakeDriveOptions{};
  o.registers.statusword = o.registers.controlword;
  EXPECT_THAT(std::string(FakeDrive::Start(o).status().message()),
              HasSubstr("overlaps"));
  o = FakeDriveOptions{};
  o.natural_frequency_hz = 1000.0;  // too stiff for 0.5 ms steps
  EXPECT_EQ(FakeDrive::Start(o).status().code(),
            absl::StatusCode::kInvalidArgument);
  o = FakeDriveOptions{};
  o.port = drive_->port();  // taken
  EXPECT_EQ(FakeDrive::Start(o).status().code(),
            absl::StatusCode::kUnavailable);
  o = FakeDriveOptions{};
  o.serial_device = "/nonexistent/tty";
  EXPECT_EQ(FakeDrive::Start(o).status().code(),
            absl::StatusCode::kUnavailable);
}

TEST(FakeDriveShutdownTest, DestructorReturnsPromptlyWithAClientConnected) {
  auto drive = StartOrDie(FakeDriveOptions{});
  ASSERT_NE(drive, nullptr);
  auto client = Client::Tcp(drive->port());
  ASSERT_NE(client, nullptr);
  client->ReadOk(0x6041);
  const auto start = Clock::now();
  drive.reset();
  const auto took = Clock::now() - start;
  // The serving thread waits in poll() on a wake pipe too, and the
  // destructor writes it: no timed wait on this path, so it takes a thread
  // wake-up and two joins (milliseconds; two CPU burners and a VM pause add
  // tens at most). A serving thread blocked on the connected client would
  // never return: 500 ms tells the two apart by construction.
  EXPECT_LT(took, std::chrono::milliseconds(500));
  RecordProperty(
      "destructor_ms",
      std::to_string(std::chrono::duration<double, std::milli>(took).count()));
  client->SetResponseTimeoutMs(100);
  uint16_t v;
  EXPECT_EQ(client->Read(0x6041, 1, &v), -1);
}

// CSP in both word orders, and across the 32-bit counter's wrap.
class FakeDriveCspTest : public ::testing::TestWithParam<WordOrder> {};

TEST_P(FakeDriveCspTest, TracksTheTargetInTheMapsWordOrder) {
  FakeDriveOptions o;
  o.registers.word_order = GetParam();
  o.initial_position_counts = 1000;
  auto drive = StartOrDie(o);
  ASSERT_NE(drive, nullptr);
  auto c = Client::Tcp(drive->port());
  ASSERT_NE(c, nullptr);
  const RegisterMap& m = o.registers;

  // At start the target holds the initial position: enabling does not move.
  EXPECT_EQ(static_cast<int32_t>(c->Read32Ok(m.position_actual, GetParam())),
            1000);
  EXPECT_EQ(static_cast<int32_t>(c->Read32Ok(m.target_position, GetParam())),
            1000);
  c->WriteOk(m.modes_of_operation, cia402::kModeCyclicSynchronousPosition);
  EnableOperation(*c, m);
  EXPECT_EQ(static_cast<int16_t>(c->ReadOk(m.modes_display)),
            cia402::kModeCyclicSynchronousPosition);
  SleepMs(20);
  EXPECT_EQ(drive->position_counts(), 1000);

  // Far enough for about 1 s at the velocity limit: the samples below (every
  // 2 ms, from this thread) cannot all miss the cruise.
  const int32_t target = 1000 + 1'000'000;
  c->Write32Ok(m.target_position, static_cast<uint32_t>(target), GetParam());
  EXPECT_EQ(drive->target_counts(), target);
  // It moves, no faster than the velocity limit.
  ASSERT_TRUE(WaitUntil([&] { return drive->position_counts() > 2000; }));
  double peak = 0;
  ASSERT_TRUE(WaitUntil(
      [&] {
        peak = std::max(peak, drive->velocity_counts_per_s());
        return std::abs(drive->position_counts() - target) <= 1 &&
               std::abs(drive->velocity_counts_per_s()) < 50;
      },
      30000));
  EXPECT_LE(peak, o.max_velocity_counts_per_s);
  EXPECT_GT(peak, 0.5 * o.max_velocity_counts_per_s);
  SleepMs(50);  // settled: stays
  const auto actual =
      static_cast<int32_t>(c->Read32Ok(m.position_actual, GetParam()));
  EXPECT_LE(std::abs(actual - target), 1);
  EXPECT_NE(c->ReadOk(m.statusword) & cia402::kStatusTargetReached, 0);
  EXPECT_LE(std::abs(static_cast<int32_t>(
                c->Read32Ok(m.velocity_actual, GetParam()))),
            50);

  // The registers really are in the map's order: the high word of 1001000
  // (0x000F4628) is 0xF.
  uint16_t words[2];
  ASSERT_EQ(c->Read(m.position_actual, 2, words), 2);
  const int high = GetParam() == WordOrder::kHighWordFirst ? 0 : 1;
  EXPECT_EQ(words[high], 0x000F);
}

TEST_P(FakeDriveCspTest, PositionWrapsLikeA32BitCounter) {
  FakeDriveOptions o;
  o.registers.word_order = GetParam();
  const int64_t start = (int64_t{1} << 31) - 20'000;
  o.initial_position_counts = start;
  auto drive = StartOrDie(o);
  ASSERT_NE(drive, nullptr);
  auto c = Client::Tcp(drive->port());
  ASSERT_NE(c, nullptr);
  const RegisterMap& m = o.registers;
  CountUnwrapper unwrap;
  EXPECT_EQ(unwrap.Update(c->Read32Ok(m.position_actual, GetParam())),
            static_cast<int32_t>(WrapCounts(start)));
  c->WriteOk(m.modes_of_operation, cia402::kModeCyclicSynchronousPosition);
  EnableOperation(*c, m);
  const int64_t target = start + 50'000;  // beyond +2^31
  c->Write32Ok(m.target_position, WrapCounts(target), GetParam());
  ASSERT_TRUE(WaitUntil([&] {
    unwrap.Update(c->Read32Ok(m.position_actual, GetParam()));
    return drive->position_counts() == target;
  }));
  // A reading the drive did not move across (its servo may still settle by
  // a count after reaching the target, CI run of 2eb3fe3 under ASan).
  uint32_t raw = 0;
  int64_t before = 0, after = 0;
  do {
    before = drive->position_counts();
    raw = c->Read32Ok(m.position_actual, GetParam());
    after = drive->position_counts();
  } while (before != after);
  EXPECT_LT(static_cast<int32_t>(raw), 0);  // the register wrapped
  EXPECT_LE(std::abs(after - target), 1);
  // Seen from the client, unwrapped from the first reading.
  EXPECT_EQ(unwrap.Update(raw) - static_cast<int32_t>(WrapCounts(start)),
            after - start);
}

INSTANTIATE_TEST_SUITE_P(WordOrders, FakeDriveCspTest,
                         ::testing::Values(WordOrder::kHighWordFirst,
                                           WordOrder::kLowWordFirst),
                         [](const auto& param_info) {
                           return std::string(ToString(param_info.param));
                         });

// RTU over a socat pty pair (tests/modbus/pty_pair.h): the fake on one end,
// a libmodbus RTU client on the other.

TEST(FakeDriveRtuTest, TwoDrivesOnOneLineAnswerTheirUnitIds) {
  std::string why;
  auto socat = test_util::PtyPair::Start(&why);
  if (socat == nullptr) D2DELTA_SKIP_OR_FAIL(why);
  FakeDriveOptions o1;
  o1.serial_device = socat->first();
  o1.unit_id = 1;
  o1.initial_position_counts = 111;
  FakeDriveOptions o2 = o1;
  o2.unit_id = 2;
  o2.initial_position_counts = -222;
  auto line = FakeDrive::StartRtuLine({o1, o2});
  ASSERT_TRUE(line.ok()) << line.status();
  FakeDrive& d1 = *(*line)[0];
  FakeDrive& d2 = *(*line)[1];
  EXPECT_EQ(d1.port(), 0);

  auto c = Client::Rtu(socat->second(), 1);
  ASSERT_NE(c, nullptr) << modbus_strerror(errno);
  const RegisterMap& m = o1.registers;
  const WordOrder order = m.word_order;
  EXPECT_EQ(static_cast<int32_t>(c->Read32Ok(m.position_actual, order)), 111);
  EnableOperation(*c, m);
  EXPECT_EQ(Decode(d1.statusword()), State::kOperationEnabled);
  EXPECT_EQ(Decode(d2.statusword()), State::kSwitchOnDisabled);  // untouched

  c->SetUnit(2);
  EXPECT_EQ(static_cast<int32_t>(c->Read32Ok(m.position_actual, order)), -222);
  c->WriteOk(m.modes_of_operation, cia402::kModeCyclicSynchronousPosition);
  EnableOperation(*c, m);
  c->Write32Ok(m.target_position, WrapCounts(-1222), order);
  ASSERT_TRUE(WaitUntil([&] { return d2.position_counts() == -1222; }));
  EXPECT_EQ(static_cast<int32_t>(c->Read32Ok(m.position_actual, order)), -1222);
  EXPECT_EQ(d1.position_counts(), 111);

  // Injected faults per drive, seen over RTU.
  d2.InjectFault(FakeFault::kExceptionResponses);
  uint16_t v;
  EXPECT_EQ(c->Read(m.statusword, 1, &v), -1);
  EXPECT_EQ(errno, EMBXSFAIL);
  d2.ClearFault();
  EXPECT_EQ(c->Read(m.statusword, 1, &v), 1);

  // Nobody answers unit 3.
  c->SetUnit(3);
  c->SetResponseTimeoutMs(50);
  EXPECT_EQ(c->Read(m.statusword, 1, &v), -1);
  EXPECT_EQ(errno, ETIMEDOUT);
  c->SetUnit(1);
  c->SetResponseTimeoutMs(500);
  EXPECT_EQ(c->StateOk(m), State::kOperationEnabled);
  EXPECT_GT(d1.requests(), 5u);
  EXPECT_GT(d2.requests(), 5u);
}

TEST(FakeDriveRtuTest, SingleDriveViaStartAndNoResponse) {
  std::string why;
  auto socat = test_util::PtyPair::Start(&why);
  if (socat == nullptr) D2DELTA_SKIP_OR_FAIL(why);
  FakeDriveOptions o;
  o.serial_device = socat->first();
  o.unit_id = 7;
  auto drive = StartOrDie(o);
  ASSERT_NE(drive, nullptr);
  auto c = Client::Rtu(socat->second(), 7);
  ASSERT_NE(c, nullptr);
  EnableOperation(*c, o.registers);
  c->SetResponseTimeoutMs(50);
  drive->InjectFault(FakeFault::kNoResponse);
  uint16_t v;
  EXPECT_EQ(c->Read(o.registers.statusword, 1, &v), -1);
  EXPECT_EQ(errno, ETIMEDOUT);
  drive->ClearFault();
  // Answering again, through socat: the generous timeout back (how fast
  // the answer comes is not what is tested).
  c->SetResponseTimeoutMs(500);
  EXPECT_EQ(c->Read(o.registers.statusword, 1, &v), 1);
  EXPECT_EQ(Decode(v), State::kOperationEnabled);
}

}  // namespace
}  // namespace d2delta::modbus
