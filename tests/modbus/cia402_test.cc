#include "d2delta/modbus/cia402.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

namespace d2delta::modbus::cia402 {
namespace {

struct Canonical {
  State state;
  uint16_t statusword;
};

// The statuswords of IEC 61800-7-201 table "state coding" with every
// "don't care" bit 0 (and, where bit 5 is a don't care, once more with it
// set).
const std::vector<Canonical>& CanonicalStatuswords() {
  static const std::vector<Canonical> kAll = {
      {State::kNotReadyToSwitchOn, 0x0000},
      {State::kNotReadyToSwitchOn, 0x0020},
      {State::kSwitchOnDisabled, 0x0040},
      {State::kSwitchOnDisabled, 0x0060},
      {State::kReadyToSwitchOn, 0x0021},
      {State::kSwitchedOn, 0x0023},
      {State::kOperationEnabled, 0x0027},
      {State::kQuickStopActive, 0x0007},
      {State::kFaultReactionActive, 0x000F},
      {State::kFaultReactionActive, 0x002F},
      {State::kFault, 0x0008},
      {State::kFault, 0x0028},
  };
  return kAll;
}

TEST(Cia402Test, DecodesEveryCanonicalStatusword) {
  for (const Canonical& c : CanonicalStatuswords()) {
    EXPECT_EQ(Decode(c.statusword), c.state)
        << std::hex << "0x" << c.statusword << " should be "
        << ToString(c.state) << ", is " << ToString(Decode(c.statusword));
  }
}

TEST(Cia402Test, UnrelatedBitsDoNotChangeTheState) {
  const uint16_t extras[] = {
      kStatusVoltageEnabled,
      kStatusWarning,
      kStatusRemote,
      kStatusTargetReached,
      kStatusHomingAttained,
      kStatusHomingError,
      1u << 8,   // manufacturer specific
      1u << 11,  // internal limit active
      1u << 14,
      1u << 15,
      static_cast<uint16_t>(kStatusVoltageEnabled | kStatusWarning |
                            kStatusRemote | kStatusTargetReached | 0xF900u),
  };
  for (const Canonical& c : CanonicalStatuswords()) {
    for (uint16_t extra : extras) {
      const auto sw = static_cast<uint16_t>(c.statusword | extra);
      EXPECT_EQ(Decode(sw), c.state) << std::hex << "0x" << sw;
    }
  }
}

TEST(Cia402Test, OtherPatternsAreUnknown) {
  // Switched on without ready, operation enabled without switched on, ...
  const uint16_t patterns[] = {0x0002, 0x0004, 0x0006, 0x0041, 0x0047,
                               0x0025, 0x0001, 0x0003, 0x0009};
  for (uint16_t sw : patterns) {
    EXPECT_EQ(Decode(sw), State::kUnknown) << std::hex << "0x" << sw;
  }
}

TEST(Cia402Test, NamesEveryState) {
  EXPECT_STREQ(ToString(State::kOperationEnabled), "operation enabled");
  EXPECT_STREQ(ToString(State::kSwitchOnDisabled), "switch on disabled");
  EXPECT_STREQ(ToString(State::kQuickStopActive), "quick stop active");
  EXPECT_STREQ(ToString(State::kFault), "fault");
  for (int s = 0; s <= static_cast<int>(State::kUnknown); ++s) {
    EXPECT_GT(std::string(ToString(static_cast<State>(s))).size(), 3u);
  }
}

// A reference drive written from the standard's transition table (device
// control commands, IEC 61800-7-201 6.3): what a drive does with each
// controlword, independently of the code under test.
State Reference(State s, uint16_t cw) {
  const bool fault_reset = (cw & 0x80) != 0;
  const bool shutdown = !fault_reset && (cw & 0x07) == 0x06;
  const bool switch_on = !fault_reset && (cw & 0x0F) == 0x07;
  const bool enable_operation = !fault_reset && (cw & 0x0F) == 0x0F;
  const bool disable_voltage = !fault_reset && (cw & 0x02) == 0x00;
  const bool quick_stop = !fault_reset && (cw & 0x06) == 0x02;
  switch (s) {
    case State::kNotReadyToSwitchOn:
      return State::kSwitchOnDisabled;  // 1, by itself
    case State::kSwitchOnDisabled:
      return shutdown ? State::kReadyToSwitchOn : s;  // 2
    case State::kReadyToSwitchOn:
      if (switch_on) return State::kSwitchedOn;                            // 3
      if (disable_voltage || quick_stop) return State::kSwitchOnDisabled;  // 7
      return s;
    case State::kSwitchedOn:
      if (enable_operation) return State::kOperationEnabled;               // 4
      if (shutdown) return State::kReadyToSwitchOn;                        // 6
      if (disable_voltage || quick_stop) return State::kSwitchOnDisabled;  // 10
      return s;
    case State::kOperationEnabled:
      if (switch_on) return State::kSwitchedOn;              // 5
      if (shutdown) return State::kReadyToSwitchOn;          // 8
      if (disable_voltage) return State::kSwitchOnDisabled;  // 9
      if (quick_stop) return State::kQuickStopActive;        // 11
      return s;
    case State::kQuickStopActive:
      if (disable_voltage) return State::kSwitchOnDisabled;  // 12
      return s;
    default:
      return s;
  }
}

TEST(Cia402Test, NextTowardsEnabledReachesOperationEnabled) {
  struct Case {
    State start;
    int max_steps;
  };
  // Three steps from switch on disabled (shutdown, switch on, enable); one
  // more from quick stop active (out through switch on disabled) and from
  // not ready (which leaves by itself; our command meanwhile is "disable
  // voltage", harmless).
  const Case cases[] = {
      {State::kSwitchOnDisabled, 3}, {State::kReadyToSwitchOn, 2},
      {State::kSwitchedOn, 1},       {State::kOperationEnabled, 0},
      {State::kQuickStopActive, 4},  {State::kNotReadyToSwitchOn, 4},
  };
  for (const Case& c : cases) {
    State s = c.start;
    int steps = 0;
    while (s != State::kOperationEnabled && steps < 10) {
      s = Reference(s, NextTowardsEnabled(s));
      ++steps;
    }
    EXPECT_EQ(s, State::kOperationEnabled) << ToString(c.start);
    EXPECT_LE(steps, c.max_steps) << ToString(c.start);
    // And once there it stays (the command holds the state).
    EXPECT_EQ(Reference(s, NextTowardsEnabled(s)), State::kOperationEnabled);
  }
}

TEST(Cia402Test, NextTowardsEnabledLeavesFaultsAlone) {
  // A fault needs an explicit reset: the step command must not be one.
  for (State s : {State::kFault, State::kFaultReactionActive}) {
    const uint16_t cw = NextTowardsEnabled(s);
    EXPECT_EQ(cw & kFaultReset, 0) << ToString(s);
    EXPECT_EQ(Reference(s, cw), s) << ToString(s);
  }
  EXPECT_EQ(NextTowardsEnabled(State::kUnknown), kDisableVoltage);
}

TEST(Cia402Test, CommandsMatchTheStandardBits) {
  EXPECT_EQ(Reference(State::kSwitchOnDisabled, kShutdown),
            State::kReadyToSwitchOn);
  EXPECT_EQ(Reference(State::kReadyToSwitchOn, kSwitchOn), State::kSwitchedOn);
  EXPECT_EQ(Reference(State::kSwitchedOn, kEnableOperation),
            State::kOperationEnabled);
  EXPECT_EQ(Reference(State::kOperationEnabled, kDisableOperation),
            State::kSwitchedOn);
  EXPECT_EQ(Reference(State::kOperationEnabled, kQuickStop),
            State::kQuickStopActive);
  EXPECT_EQ(Reference(State::kOperationEnabled, TowardsDisabled()),
            State::kSwitchOnDisabled);
  EXPECT_TRUE(PowerOn(State::kOperationEnabled));
  EXPECT_TRUE(PowerOn(State::kQuickStopActive));
  EXPECT_FALSE(PowerOn(State::kSwitchedOn));
  EXPECT_FALSE(PowerOn(State::kFault));
}

}  // namespace
}  // namespace d2delta::modbus::cia402
