// The Modbus backend's pure internals: the per-drive CiA 402 sequencer
// (enable steps, bumpless latch, quick stop, fault-reset edge, homing) and
// the classification of libmodbus errors.

#include "core/backends/modbus/src/drive_sequencer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <modbus/modbus.h>

#include <cerrno>

#include "core/backends/modbus/src/bus_log.h"

namespace d2delta::modbus::internal {
namespace {

using cia402::kDisableVoltage;
using cia402::kEnableOperation;
using cia402::kFaultReset;
using cia402::kHomingStart;
using cia402::kModeCyclicSynchronousPosition;
using cia402::kModeHoming;
using cia402::kQuickStop;
using cia402::kShutdown;
using cia402::kSwitchOn;

// Statuswords of the states (bit 4 voltage enabled where powered).
constexpr uint16_t kSwitchOnDisabled = 0x0250;
constexpr uint16_t kReadyToSwitchOn = 0x0231;
constexpr uint16_t kSwitchedOn = 0x0233;
constexpr uint16_t kOperationEnabled = 0x0237;
constexpr uint16_t kQuickStopActive = 0x0217;
constexpr uint16_t kFault = 0x0218;

SequencerOutput Step(DriveSequencer* s, Goal goal, uint16_t sw,
                     int8_t mode = -1, bool reset = false) {
  SequencerInput in;
  in.goal = goal;
  in.statusword = sw;
  in.mode_display = mode;
  in.fault_reset = reset;
  return s->Step(in);
}

TEST(DriveSequencerTest, EnablesStepByStepAndLatchesTheTargetFirst) {
  DriveSequencer s(false);
  EXPECT_TRUE(s.homed());
  SequencerOutput o = Step(&s, Goal::kEnabled, kSwitchOnDisabled);
  EXPECT_EQ(o.controlword, kShutdown);
  EXPECT_FALSE(o.write_target);
  o = Step(&s, Goal::kEnabled, kReadyToSwitchOn);
  EXPECT_EQ(o.controlword, kSwitchOn);
  EXPECT_FALSE(o.write_target);
  // The enable-operation command goes out with the target := actual.
  o = Step(&s, Goal::kEnabled, kSwitchedOn);
  EXPECT_EQ(o.controlword, kEnableOperation);
  EXPECT_TRUE(o.latch_hold);
  EXPECT_TRUE(o.write_target);
  EXPECT_FALSE(o.ready);
  EXPECT_EQ(o.mode, kModeCyclicSynchronousPosition);
  // Ready only once the drive reports CSP.
  o = Step(&s, Goal::kEnabled, kOperationEnabled, kModeHoming);
  EXPECT_FALSE(o.ready);
  o = Step(&s, Goal::kEnabled, kOperationEnabled,
           kModeCyclicSynchronousPosition);
  EXPECT_TRUE(o.ready);
  EXPECT_TRUE(o.write_target);
  EXPECT_FALSE(o.latch_hold);
  EXPECT_EQ(o.controlword, kEnableOperation);
}

TEST(DriveSequencerTest, DisableAndQuickStop) {
  DriveSequencer s(false);
  EXPECT_EQ(Step(&s, Goal::kDisabled, kOperationEnabled).controlword,
            kDisableVoltage);
  EXPECT_EQ(Step(&s, Goal::kQuickStop, kOperationEnabled).controlword,
            kQuickStop);
  EXPECT_EQ(Step(&s, Goal::kQuickStop, kQuickStopActive).controlword,
            kQuickStop);  // keeps braking
  EXPECT_EQ(Step(&s, Goal::kQuickStop, kSwitchOnDisabled).controlword,
            kDisableVoltage);
  // Enabling out of a quick stop goes through switch on disabled.
  EXPECT_EQ(Step(&s, Goal::kEnabled, kQuickStopActive).controlword,
            kDisableVoltage);
}

TEST(DriveSequencerTest, FaultNeedsTheResetRisingEdge) {
  DriveSequencer s(false);
  // Enabled goal alone never resets a fault.
  EXPECT_EQ(Step(&s, Goal::kEnabled, kFault).controlword, kDisableVoltage);
  EXPECT_EQ(Step(&s, Goal::kEnabled, kFault).controlword, kDisableVoltage);
  // Reset: low first, then the edge, held while the fault is shown.
  EXPECT_EQ(Step(&s, Goal::kDisabled, kFault, -1, true).controlword,
            kDisableVoltage);
  EXPECT_EQ(Step(&s, Goal::kDisabled, kFault, -1, true).controlword,
            kFaultReset);
  EXPECT_EQ(Step(&s, Goal::kDisabled, kFault, -1, true).controlword,
            kFaultReset);
  // Gone: back to the goal; a new fault starts over with the low phase.
  EXPECT_EQ(Step(&s, Goal::kDisabled, kSwitchOnDisabled, -1, true).controlword,
            kDisableVoltage);
  EXPECT_EQ(Step(&s, Goal::kDisabled, kFault, -1, true).controlword,
            kDisableVoltage);
}

TEST(DriveSequencerTest, HomesInMode6ThenSwitchesToCsp) {
  DriveSequencer s(true);
  EXPECT_FALSE(s.homed());
  SequencerOutput o = Step(&s, Goal::kEnabled, kSwitchedOn);
  EXPECT_EQ(o.mode, kModeHoming);
  EXPECT_EQ(o.controlword, kEnableOperation);
  EXPECT_FALSE(o.write_target);  // no CSP target in homing mode
  // Enabled, but not yet in mode 6: wait.
  o = Step(&s, Goal::kEnabled, kOperationEnabled,
           kModeCyclicSynchronousPosition);
  EXPECT_EQ(o.controlword, kEnableOperation);
  o = Step(&s, Goal::kEnabled, kOperationEnabled, kModeHoming);
  EXPECT_EQ(o.controlword, kEnableOperation | kHomingStart);
  EXPECT_EQ(s.homing(), HomingState::kRunning);
  o = Step(&s, Goal::kEnabled, kOperationEnabled, kModeHoming);
  EXPECT_EQ(o.controlword, kEnableOperation | kHomingStart);
  o = Step(&s, Goal::kEnabled,
           kOperationEnabled | cia402::kStatusHomingAttained, kModeHoming);
  EXPECT_TRUE(o.homing_finished);
  EXPECT_TRUE(o.latch_hold);
  EXPECT_TRUE(o.write_target);
  EXPECT_EQ(o.mode, kModeCyclicSynchronousPosition);
  EXPECT_EQ(o.controlword, kEnableOperation);
  EXPECT_TRUE(s.homed());
  o = Step(&s, Goal::kEnabled, kOperationEnabled,
           kModeCyclicSynchronousPosition);
  EXPECT_TRUE(o.ready);
}

TEST(DriveSequencerTest, HomingErrorFailsUntilRetried) {
  DriveSequencer s(true);
  Step(&s, Goal::kEnabled, kOperationEnabled, kModeHoming);
  ASSERT_EQ(s.homing(), HomingState::kRunning);
  SequencerOutput o =
      Step(&s, Goal::kEnabled, kOperationEnabled | cia402::kStatusHomingError,
           kModeHoming);
  EXPECT_EQ(s.homing(), HomingState::kFailed);
  EXPECT_EQ(o.controlword, kDisableVoltage);
  EXPECT_EQ(Step(&s, Goal::kEnabled, kSwitchOnDisabled).controlword,
            kDisableVoltage);
  s.RetryHoming();
  EXPECT_EQ(s.homing(), HomingState::kNeeded);
  // Interrupted by a disable: homes again next time.
  Step(&s, Goal::kEnabled, kOperationEnabled, kModeHoming);
  ASSERT_EQ(s.homing(), HomingState::kRunning);
  Step(&s, Goal::kDisabled, kOperationEnabled, kModeHoming);
  EXPECT_EQ(s.homing(), HomingState::kNeeded);
}

TEST(BusErrorTest, ErrnosAreClassifiedAndFormatted) {
  EXPECT_EQ(ClassifyBusError(ETIMEDOUT), BusErrorKind::kTimeout);
  EXPECT_EQ(ClassifyBusError(EMBXILFUN), BusErrorKind::kException);
  EXPECT_EQ(ClassifyBusError(EMBXSFAIL), BusErrorKind::kException);
  EXPECT_EQ(ClassifyBusError(EMBXGTAR), BusErrorKind::kException);
  EXPECT_EQ(ClassifyBusError(EMBBADCRC), BusErrorKind::kCrc);
  EXPECT_EQ(ClassifyBusError(ECONNRESET), BusErrorKind::kOther);
  EXPECT_EQ(ClassifyBusError(EMBBADDATA), BusErrorKind::kOther);
  EXPECT_TRUE(IsConnectionLost(ECONNRESET));
  EXPECT_TRUE(IsConnectionLost(EPIPE));
  EXPECT_FALSE(IsConnectionLost(ETIMEDOUT));
  EXPECT_FALSE(IsConnectionLost(EMBBADCRC));
  EXPECT_EQ(
      FormatBusError("theta4", "read", "position_actual", 0x6064, ETIMEDOUT),
      "theta4 read position_actual (0x6064): Connection timed out");

  BusLog log;
  log.RecordRequestError("theta1", "read", "statusword", 0x6041, EMBBADCRC);
  log.RecordRequestError("theta1", "read", "statusword", 0x6041, ETIMEDOUT);
  log.RecordRequestError("theta4", "write", "controlword", 0x6040, EMBXILADD);
  log.RecordRequestError("theta4", "write", "controlword", 0x6040, EPIPE);
  log.RecordCycle(0.001);
  log.RecordCycle(0.003);
  const BusDiagnostics d = log.Snapshot();
  EXPECT_EQ(d.crc_errors, 1u);
  EXPECT_EQ(d.timeouts, 1u);
  EXPECT_EQ(d.exceptions, 1u);
  EXPECT_EQ(d.other_errors, 1u);
  EXPECT_EQ(d.cycles, 2u);
  EXPECT_DOUBLE_EQ(d.cycle_time_mean_s, 0.002);
  EXPECT_DOUBLE_EQ(d.cycle_time_max_s, 0.003);
  EXPECT_EQ(d.last_error, "theta4 write controlword (0x6040): Broken pipe");
}

}  // namespace
}  // namespace d2delta::modbus::internal
