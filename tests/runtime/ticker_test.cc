// The stream ticker's contract, counted (no wall-clock bound): tasks run
// repeatedly with a steady time that never goes back, a task returning
// false is dropped, Remove() returns only when the task will never run
// again (even when called from inside a task), and tasks run one at a time.

#include "d2delta/runtime/ticker.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>

namespace d2delta::runtime::internal {
namespace {

// Waits until `done()` (a hang guard, not a timing bound).
template <typename F>
bool WaitFor(F done) {
  const auto guard =
      std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!done()) {
    if (std::chrono::steady_clock::now() > guard) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(TickerTest, RunsTasksRepeatedlyWithSteadyTime) {
  Ticker ticker;
  std::atomic<int> calls{0};
  std::atomic<bool> went_back{false};
  int64_t last_ns = 0;  // only the ticker thread touches it
  int key = 0;
  ticker.Add(&key, [&](int64_t now_ns) {
    if (now_ns < last_ns) went_back = true;
    last_ns = now_ns;
    ++calls;
    return true;
  });
  ASSERT_TRUE(WaitFor([&] { return calls.load() >= 20; }));
  ticker.Remove(&key);
  const int after_remove = calls.load();
  // Removed: never called again (a few more ticks pass).
  std::atomic<int> other{0};
  int other_key = 0;
  ticker.Add(&other_key, [&](int64_t) { return ++other < 10; });
  ASSERT_TRUE(WaitFor([&] { return other.load() >= 10; }));
  EXPECT_EQ(calls.load(), after_remove);
  EXPECT_FALSE(went_back.load());
}

TEST(TickerTest, TaskReturningFalseIsDroppedAndMayRemoveItself) {
  Ticker ticker;
  std::atomic<int> once{0}, self{0};
  int a = 0, b = 0;
  ticker.Add(&a, [&](int64_t) {
    ++once;
    return false;
  });
  ticker.Add(&b, [&](int64_t) {
    ++self;
    ticker.Remove(&b);  // inline removal (a gRPC reaction may do this)
    return true;
  });
  std::atomic<int> ticks{0};
  int c = 0;
  ticker.Add(&c, [&](int64_t) { return ++ticks < 10; });
  ASSERT_TRUE(WaitFor([&] { return ticks.load() >= 10; }));
  EXPECT_EQ(once.load(), 1);
  EXPECT_EQ(self.load(), 1);
}

TEST(TickerTest, TasksNeverRunConcurrently) {
  Ticker ticker;
  std::atomic<int> inside{0}, overlap{0}, calls{0};
  int keys[4];
  for (int& k : keys) {
    ticker.Add(&k, [&](int64_t) {
      if (inside.fetch_add(1) != 0) ++overlap;
      ++calls;
      inside.fetch_sub(1);
      return true;
    });
  }
  ASSERT_TRUE(WaitFor([&] { return calls.load() >= 200; }));
  for (int& k : keys) ticker.Remove(&k);
  EXPECT_EQ(overlap.load(), 0);
}

}  // namespace
}  // namespace d2delta::runtime::internal
