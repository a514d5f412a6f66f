// Proves the control loop allocates nothing after start: global operator
// new is replaced by one that counts calls made on the loop thread (marked
// by ControllerOptions::on_loop_thread_start). The loop runs in real time
// through enable, a circle, a stop, a preemption, faults and their reset.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <new>
#include <thread>

#include "d2delta/core/controller.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/sim_backend.h"
#include "tests/core/test_util.h"

// The replacement pairs malloc with free on purpose.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
thread_local bool g_on_loop = false;
std::atomic<long> g_loop_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  if (g_on_loop) g_loop_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace d2delta::core {
namespace {

using testing::PaperGeometry;

template <typename Pred>
bool WaitFor(Pred pred, int ms = 5000) {
  for (int i = 0; i < ms; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return pred();
}

TEST(ControllerAllocationTest, TheLoopNeverAllocatesAfterStart) {
  SteadyClock clock;
  SimOptions so;
  so.counts_per_revolution = 0;  // plans start exactly at the held position
  so.initial_position = InverseKinematics(PaperGeometry(), {20, -155}).value();
  SimBackend sim(so, &clock);
  ASSERT_TRUE(sim.Open().ok());
  ControllerOptions co;
  co.realtime_priority = 0;
  // Without SCHED_FIFO on a loaded machine the loop can stall for tens of
  // ms, and the simulated servo keeps moving on its velocity feed-forward
  // meanwhile: a following-error fault would end the test early. This test
  // is about allocations (faults are injected on purpose below).
  co.following_error_rad = 0.5;
  std::atomic<bool> marked{false};
  co.on_loop_thread_start = [&] {
    g_on_loop = true;
    marked = true;
  };
  Controller c(co, &sim, &clock);
  c.Start();
  ASSERT_TRUE(WaitFor([&] { return marked.load(); }));
  auto geometry = std::make_shared<const RobotGeometry>(PaperGeometry());
  auto motion = [&](double turns) {
    auto t = Trajectory::PlanToolPath(
                 geometry, c.Snapshot().commanded,
                 ToolPath::Circle({0, -155}, 20.0, 0.0, turns).value(),
                 MotionLimits(), PlanOptions())
                 .value();
    return std::make_shared<Motion>(1, t, clock.NowNs() + 1'000'000'000, 5000,
                                    1, c.stop_epoch());
  };
  auto joint_move = [&](JointAngles to) {
    auto t = Trajectory::PlanJointMove(geometry, c.Snapshot().commanded, to,
                                       MotionLimits(), PlanOptions())
                 .value();
    return std::make_shared<Motion>(2, t, clock.NowNs() + 1'000'000'000, 5000,
                                    1, c.stop_epoch());
  };
  ASSERT_TRUE(c.Enable().ok());
  ASSERT_TRUE(
      WaitFor([&] { return c.Snapshot().state == ControllerState::kIdle; }));
  // A full motion, a stopped one, a preempted one.
  auto m1 = motion(1.0);
  ASSERT_TRUE(c.Submit(m1).ok());
  ASSERT_TRUE(WaitFor([&] { return IsFinal(m1->outcome()); }));
  EXPECT_EQ(m1->outcome(), MotionOutcome::kSucceeded)
      << ToString(c.Snapshot().fault);
  auto m2 = motion(1.0);
  ASSERT_TRUE(c.Submit(m2).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  c.RequestStop(StopCategory::kCategory2);
  ASSERT_TRUE(WaitFor([&] { return IsFinal(m2->outcome()); }));
  EXPECT_EQ(m2->outcome(), MotionOutcome::kStopped)
      << ToString(c.Snapshot().fault);
  // Faults: drive fault, reset, e-stop.
  auto m3 = joint_move(so.initial_position);
  ASSERT_TRUE(c.Submit(m3).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  sim.InjectFault(SimFault::kDriveTheta1);
  ASSERT_TRUE(
      WaitFor([&] { return c.Snapshot().state == ControllerState::kFault; }));
  EXPECT_EQ(m3->outcome(), MotionOutcome::kAborted);
  ASSERT_TRUE(c.ResetFaults().ok());
  ASSERT_TRUE(WaitFor(
      [&] { return c.Snapshot().state == ControllerState::kDisabled; }));
  sim.SetEmergencyStop(true);
  ASSERT_TRUE(
      WaitFor([&] { return c.Snapshot().state == ControllerState::kFault; }));
  sim.SetEmergencyStop(false);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  c.Shutdown();
  EXPECT_GT(c.loop_timing().cycles, 200u);
  EXPECT_EQ(g_loop_allocations.load(), 0) << "allocations on the loop thread";
}

// The counter works (so the test above can fail).
TEST(ControllerAllocationTest, TheCounterSeesAllocationsOnAMarkedThread) {
  long before = g_loop_allocations.load();
  std::thread([] {
    g_on_loop = true;
    // A direct call (new-expressions may be elided by the optimiser).
    void* p = ::operator new(64);
    ::operator delete(p);
    g_on_loop = false;
  }).join();
  EXPECT_EQ(g_loop_allocations.load(), before + 1);
}

}  // namespace
}  // namespace d2delta::core
