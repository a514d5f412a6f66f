#include "d2delta/modbus/register_map.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>

namespace d2delta::modbus {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

std::string Message(const absl::Status& s) { return std::string(s.message()); }

TEST(WordOrderTest, NamesAndSplitJoinBothOrders) {
  EXPECT_STREQ(ToString(WordOrder::kHighWordFirst), "high_word_first");
  EXPECT_STREQ(ToString(WordOrder::kLowWordFirst), "low_word_first");

  uint16_t words[2];
  SplitWords(0x12345678u, WordOrder::kHighWordFirst, words);
  EXPECT_EQ(words[0], 0x1234);
  EXPECT_EQ(words[1], 0x5678);
  EXPECT_EQ(JoinWords(words, WordOrder::kHighWordFirst), 0x12345678u);
  // The same registers read in the other order are another number.
  EXPECT_EQ(JoinWords(words, WordOrder::kLowWordFirst), 0x56781234u);

  SplitWords(0x12345678u, WordOrder::kLowWordFirst, words);
  EXPECT_EQ(words[0], 0x5678);
  EXPECT_EQ(words[1], 0x1234);
  EXPECT_EQ(JoinWords(words, WordOrder::kLowWordFirst), 0x12345678u);

  // Negative counts travel as two's complement.
  SplitWords(WrapCounts(-2), WordOrder::kHighWordFirst, words);
  EXPECT_EQ(words[0], 0xFFFF);
  EXPECT_EQ(words[1], 0xFFFE);
  EXPECT_EQ(static_cast<int32_t>(JoinWords(words, WordOrder::kHighWordFirst)),
            -2);
}

TEST(WordOrderTest, RoundTripsRandomValues) {
  std::mt19937 rng(7);
  for (int i = 0; i < 1000; ++i) {
    const uint32_t v = static_cast<uint32_t>(rng());
    for (WordOrder order :
         {WordOrder::kHighWordFirst, WordOrder::kLowWordFirst}) {
      uint16_t words[2];
      SplitWords(v, order, words);
      EXPECT_EQ(JoinWords(words, order), v);
    }
  }
}

TEST(RegisterMapTest, DefaultIsValid) {
  EXPECT_TRUE(RegisterMap{}.Validate().ok())
      << Message(RegisterMap{}.Validate());
  RegisterMap m;
  m.velocity_offset = -1;
  m.homing_method = -1;
  EXPECT_TRUE(m.Validate().ok()) << Message(m.Validate());
}

TEST(RegisterMapTest, OverlapNamesBothFieldsAndAddresses) {
  RegisterMap m;
  m.position_actual = 0x6041;  // on the statusword
  const absl::Status s = m.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Message(s),
            "register_map: position_actual (0x6041..0x6042) overlaps "
            "statusword (0x6041)");

  // The second register of a 32-bit object counts too.
  m = RegisterMap{};
  m.velocity_actual = m.position_actual + 1;
  EXPECT_EQ(Message(m.Validate()),
            "register_map: velocity_actual (0x6065..0x6066) overlaps "
            "position_actual (0x6064..0x6065)");

  // Two 16-bit objects on the same address.
  m = RegisterMap{};
  m.error_code = m.controlword;
  EXPECT_EQ(Message(m.Validate()),
            "register_map: error_code (0x6040) overlaps controlword (0x6040)");

  // Adjacent is fine.
  m = RegisterMap{};
  m.target_position = 0x1000;
  m.velocity_offset = 0x1002;
  EXPECT_TRUE(m.Validate().ok()) << Message(m.Validate());
}

TEST(RegisterMapTest, AddressRangeAndOptionalFields) {
  RegisterMap m;
  m.controlword = -1;  // Not optional.
  absl::Status s = m.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(s), HasSubstr("controlword = -1 must be in"));

  m = RegisterMap{};
  m.statusword = 0x10000;
  EXPECT_THAT(Message(m.Validate()),
              HasSubstr("statusword = 0x10000 must be in [0x0000, 0xFFFF]"));

  m = RegisterMap{};
  m.statusword = 0xFFFF;  // A 16-bit object fits at the last address.
  EXPECT_TRUE(m.Validate().ok()) << Message(m.Validate());

  m = RegisterMap{};
  m.position_actual = 0xFFFF;  // No room for its second register.
  EXPECT_THAT(Message(m.Validate()),
              HasSubstr("position_actual = 0xFFFF must be in [0x0000, "
                        "0xFFFE] (32-bit: two registers)"));

  m = RegisterMap{};
  m.velocity_offset = -2;  // Optional, but only -1 means absent.
  EXPECT_THAT(Message(m.Validate()),
              HasSubstr("velocity_offset = -2 must be in [0x0000, 0xFFFE]"));
  m.velocity_offset = -1;
  m.homing_method = -5;
  EXPECT_THAT(Message(m.Validate()), HasSubstr("homing_method = -5"));

  m = RegisterMap{};
  m.watchdog_ms = -1;
  EXPECT_THAT(Message(m.Validate()), HasSubstr("watchdog_ms = -1"));
}

TEST(AxisScalingTest, ValidateNamesFieldAndRule) {
  AxisScaling s;
  EXPECT_TRUE(s.Validate().ok());
  s.counts_per_revolution = 0;
  EXPECT_EQ(s.Validate().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Message(s.Validate()), "counts_per_revolution = 0 must be > 0");

  s = AxisScaling{};
  s.direction = 2;
  EXPECT_EQ(Message(s.Validate()), "direction = 2 must be +1 or -1");
  s.direction = 0;
  EXPECT_EQ(Message(s.Validate()), "direction = 0 must be +1 or -1");

  s = AxisScaling{};
  s.gear_ratio = 0.0;
  EXPECT_THAT(Message(s.Validate()), HasSubstr("gear_ratio = 0 must be"));
  s.gear_ratio = -3.0;
  EXPECT_THAT(Message(s.Validate()), HasSubstr("gear_ratio = -3"));
  s.gear_ratio = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(Message(s.Validate()), HasSubstr("gear_ratio = nan"));
  s.gear_ratio = std::numeric_limits<double>::infinity();
  EXPECT_THAT(Message(s.Validate()), HasSubstr("finite"));
}

TEST(AxisScalingTest, CountsToRadBasics) {
  AxisScaling s;  // 131072 counts/rev, direct drive.
  EXPECT_DOUBLE_EQ(s.CountsToRad(0), 0.0);
  EXPECT_DOUBLE_EQ(s.CountsToRad(131072), 2 * kPi);
  EXPECT_DOUBLE_EQ(s.CountsToRad(-32768), -kPi / 2);
  EXPECT_EQ(s.RadToCounts(kPi), 65536);
  EXPECT_EQ(s.RadToCounts(-kPi), -65536);

  s.direction = -1;
  EXPECT_DOUBLE_EQ(s.CountsToRad(32768), -kPi / 2);
  EXPECT_EQ(s.RadToCounts(kPi / 2), -32768);

  s = AxisScaling{};
  s.gear_ratio = 10.0;  // 10 motor revolutions per joint revolution.
  EXPECT_DOUBLE_EQ(s.CountsToRad(1310720), 2 * kPi);
  EXPECT_EQ(s.RadToCounts(2 * kPi), 1310720);

  s = AxisScaling{};
  s.zero_offset_counts = 1000;
  EXPECT_DOUBLE_EQ(s.CountsToRad(1000), 0.0);
  EXPECT_EQ(s.RadToCounts(0.0), 1000);
  EXPECT_DOUBLE_EQ(s.CountsToRad(1000 + 131072 / 4), kPi / 2);
}

TEST(AxisScalingTest, RoundsToNearestCount) {
  AxisScaling s;
  s.counts_per_revolution = 1000;
  const double per_count = 2 * kPi / 1000;
  EXPECT_EQ(s.RadToCounts(0.4 * per_count), 0);
  EXPECT_EQ(s.RadToCounts(0.6 * per_count), 1);
  EXPECT_EQ(s.RadToCounts(-0.4 * per_count), 0);
  EXPECT_EQ(s.RadToCounts(-0.6 * per_count), -1);
  EXPECT_EQ(s.RadToCounts(41.7 * per_count), 42);
  s.zero_offset_counts = -7;
  EXPECT_EQ(s.RadToCounts(2.49 * per_count), -5);
  // Non-finite input does not overflow (saturates / 0 for NaN).
  EXPECT_EQ(s.RadToCounts(std::numeric_limits<double>::quiet_NaN()), -7);
  EXPECT_GT(s.RadToCounts(std::numeric_limits<double>::infinity()),
            int64_t{1} << 62);
}

TEST(AxisScalingTest, RoundTripsBothDirections) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int64_t> counts(-(int64_t{1} << 40),
                                                int64_t{1} << 40);
  std::uniform_real_distribution<double> rad(-100.0, 100.0);
  for (int direction : {1, -1}) {
    for (double gear : {1.0, 7.5, 101.0}) {
      AxisScaling s;
      s.direction = direction;
      s.gear_ratio = gear;
      s.zero_offset_counts = 123456789;
      s.counts_per_revolution = 1 << 20;
      ASSERT_TRUE(s.Validate().ok());
      const double rad_per_count =
          2 * kPi / (static_cast<double>(s.counts_per_revolution) * gear);
      for (int i = 0; i < 500; ++i) {
        // counts -> rad -> counts is exact.
        const int64_t c = counts(rng);
        EXPECT_EQ(s.RadToCounts(s.CountsToRad(c)), c)
            << "direction " << direction << " gear " << gear;
        // rad -> counts -> rad is within half a count.
        const double r = rad(rng);
        EXPECT_LE(std::abs(s.CountsToRad(s.RadToCounts(r)) - r),
                  0.5 * rad_per_count * (1 + 1e-9));
        // Velocities scale the same way, without offset or rounding.
        const double v = rad(rng);
        EXPECT_NEAR(
            s.CountsPerSecondToRadPerSecond(s.RadPerSecondToCountsPerSecond(v)),
            v, 1e-12 * std::abs(v) + 1e-15);
      }
      // Sign of the direction.
      EXPECT_EQ(s.RadPerSecondToCountsPerSecond(1.0) > 0, direction > 0);
      EXPECT_NEAR(
          s.RadPerSecondToCountsPerSecond(2 * kPi),
          direction * static_cast<double>(s.counts_per_revolution) * gear,
          1e-6);
    }
  }
}

TEST(CountUnwrapperTest, FirstReadingIsSignExtended) {
  CountUnwrapper u;
  EXPECT_EQ(u.Update(0xFFFFFFFFu), -1);
  u.Reset();
  EXPECT_EQ(u.Update(0x80000000u), std::numeric_limits<int32_t>::min());
  u.Reset();
  EXPECT_EQ(u.Update(0x7FFFFFFFu), std::numeric_limits<int32_t>::max());
  u.Reset();
  EXPECT_EQ(u.Update(5), 5);
}

TEST(CountUnwrapperTest, CrossesBothWrapBoundaries) {
  // Upwards through +2^31 (0x7FFFFFFF -> 0x80000000).
  CountUnwrapper u;
  const int64_t top = std::numeric_limits<int32_t>::max();
  EXPECT_EQ(u.Update(WrapCounts(top - 10)), top - 10);
  EXPECT_EQ(u.Update(WrapCounts(top + 10)), top + 10);
  EXPECT_EQ(u.Update(WrapCounts(top + 1000000)), top + 1000000);
  EXPECT_EQ(u.Update(WrapCounts(top - 5)), top - 5);  // and back

  // Downwards through -2^31 (0x80000000 -> 0x7FFFFFFF).
  u.Reset();
  const int64_t bottom = std::numeric_limits<int32_t>::min();
  EXPECT_EQ(u.Update(WrapCounts(bottom + 3)), bottom + 3);
  EXPECT_EQ(u.Update(WrapCounts(bottom - 3)), bottom - 3);
  EXPECT_EQ(u.Update(WrapCounts(bottom - 5000000)), bottom - 5000000);

  // Through 0 (0x00000000 <-> 0xFFFFFFFF) in both directions.
  u.Reset();
  EXPECT_EQ(u.Update(WrapCounts(2)), 2);
  EXPECT_EQ(u.Update(WrapCounts(-2)), -2);
  EXPECT_EQ(u.Update(WrapCounts(1)), 1);

  // Several full turns of the 32-bit counter.
  u.Reset();
  int64_t truth = 0;
  u.Update(0);
  for (int i = 0; i < 20; ++i) {
    truth += int64_t{1} << 30;  // a quarter of the counter per reading
    EXPECT_EQ(u.Update(WrapCounts(truth)), truth);
  }
  EXPECT_EQ(truth, int64_t{5} << 32);
}

TEST(CountUnwrapperTest, RandomWalksFollowA64BitTruth) {
  std::mt19937_64 rng(3);
  for (int walk = 0; walk < 50; ++walk) {
    // Steps up to just under 2^31 in magnitude, from anywhere in int64 range
    // that the walk cannot overflow.
    const int64_t max_step = walk % 2 == 0 ? (int64_t{1} << 31) - 1 : 100000;
    std::uniform_int_distribution<int64_t> step(-max_step, max_step);
    std::uniform_int_distribution<int32_t> start(
        std::numeric_limits<int32_t>::min(),
        std::numeric_limits<int32_t>::max());
    int64_t truth = start(rng);
    CountUnwrapper u;
    ASSERT_EQ(u.Update(WrapCounts(truth)), truth);
    for (int i = 0; i < 2000; ++i) {
      truth += step(rng);
      ASSERT_EQ(u.Update(WrapCounts(truth)), truth)
          << "walk " << walk << " step " << i;
    }
  }
}

TEST(WrapCountsTest, TakesTheLow32Bits) {
  EXPECT_EQ(WrapCounts(0), 0u);
  EXPECT_EQ(WrapCounts(-1), 0xFFFFFFFFu);
  EXPECT_EQ(WrapCounts(int64_t{1} << 32), 0u);
  EXPECT_EQ(WrapCounts((int64_t{1} << 32) + 5), 5u);
  EXPECT_EQ(WrapCounts(std::numeric_limits<int32_t>::max() + int64_t{1}),
            0x80000000u);
  EXPECT_EQ(WrapCounts(-(int64_t{1} << 32) - 1), 0xFFFFFFFFu);
}

}  // namespace
}  // namespace d2delta::modbus
