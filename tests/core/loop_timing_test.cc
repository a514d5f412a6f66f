#include "d2delta/core/loop_timing.h"

#include <gtest/gtest.h>

namespace d2delta::core {
namespace {

// 100 wake-ups: 0..98 us late and one 3 ms late at a 1 ms period. Truth by
// counting: p50 = 49 us, p99 = 98 us, one late cycle, max 3000 us.
TEST(LatenessHistogramTest, PercentilesAndLateCyclesByCounting) {
  LatenessHistogram h;
  for (int us = 0; us < 99; ++us) h.Record(us * 1000, 1'000'000);
  h.Record(3'000'000, 1'000'000);
  const LoopTiming t = h.Summary();
  EXPECT_EQ(t.cycles, 100u);
  EXPECT_EQ(t.late_cycles, 1u);
  EXPECT_DOUBLE_EQ(t.p50_lateness_us, 49.0);
  EXPECT_DOUBLE_EQ(t.p99_lateness_us, 98.0);
  EXPECT_DOUBLE_EQ(t.max_lateness_us, 3000.0);
}

TEST(LatenessHistogramTest, EarlyWakeUpsCountAsOnTimeAndEmptyIsZero) {
  LatenessHistogram h;
  EXPECT_EQ(h.Summary().cycles, 0u);
  EXPECT_EQ(h.Summary().p99_lateness_us, 0.0);
  h.Record(-5000, 1'000'000);
  EXPECT_EQ(h.Summary().cycles, 1u);
  EXPECT_EQ(h.Summary().max_lateness_us, 0.0);
}

}  // namespace
}  // namespace d2delta::core
