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

// Polls `pred` every millisecond for up to 30 s: generous, so that it fails
// a hang, not a slow machine (this loop runs without SCHED_FIFO).
template <typename Pred>
bool WaitFor(Pred pred) {
  const auto give_up =
      std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < give_up) {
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
  // Counted from here: the test below adds one on purpose, and
  // --gtest_repeat runs both again.
  const long allocations_before = g_loop_allocations.load();
  Controller c(co, &sim, &clock);
  c.Start();
  ASSERT_TRUE(WaitFor([&] { return marked.load(); }));
  auto geometry = std::make_shared<const RobotGeometry>(PaperGeometry());
  // Planned from the held position, so only once the loop has published
  // the end of the previous motion (IsFinal is set before the snapshot
  // that shows the robot at rest).
  auto held = [&] {
    EXPECT_TRUE(WaitFor([&] {
      const ControllerSnapshot s = c.Snapshot();
      return s.state == ControllerState::kIdle && s.active_motion_id == 0;
    }));
    return c.Snapshot().commanded;
  };
  auto motion = [&](uint64_t id, double turns, const MotionLimits& limits) {
    auto t = Trajectory::PlanToolPath(
                 geometry, held(),
                 ToolPath::Circle({0, -155}, 20.0, 0.0, turns).value(), limits,
                 PlanOptions())
                 .value();
    return std::make_shared<Motion>(id, t, clock.NowNs() + 1'000'000'000, 5000,
                                    1, c.stop_epoch());
  };
  auto joint_move = [&](uint64_t id, JointAngles to,
                        const MotionLimits& limits) {
    auto t =
        Trajectory::PlanJointMove(geometry, held(), to, limits, PlanOptions())
            .value();
    return std::make_shared<Motion>(id, t, clock.NowNs() + 1'000'000'000, 5000,
                                    1, c.stop_epoch());
  };
  // Until the loop runs it (a stop or a fault before that would only
  // reject it, and the braking path would not be exercised).
  auto running = [&](const Motion& m) {
    return WaitFor([&] {
      return m.outcome() == MotionOutcome::kRunning &&
             c.Snapshot().active_motion_id == m.id();
    });
  };
  ASSERT_TRUE(c.Enable().ok());
  ASSERT_TRUE(
      WaitFor([&] { return c.Snapshot().state == ControllerState::kIdle; }));
  // A full motion, then a stopped one.
  auto m1 = motion(1, 1.0, MotionLimits());
  ASSERT_TRUE(c.Submit(m1).ok());
  ASSERT_TRUE(WaitFor([&] { return IsFinal(m1->outcome()); }));
  EXPECT_EQ(m1->outcome(), MotionOutcome::kSucceeded)
      << ToString(c.Snapshot().fault);
  // Slow (125 mm at 50 mm/s: 2.5 s): this thread sees it start within
  // milliseconds, so the stop comes while it runs.
  MotionLimits slow;
  slow.tool_speed_mm_per_s = 50.0;
  auto m2 = motion(2, 1.0, slow);
  ASSERT_TRUE(c.Submit(m2).ok());
  ASSERT_TRUE(running(*m2));
  c.RequestStop(StopCategory::kCategory2);
  ASSERT_TRUE(WaitFor([&] { return IsFinal(m2->outcome()); }));
  EXPECT_EQ(m2->outcome(), MotionOutcome::kStopped)
      << ToString(c.Snapshot().fault);
  // Faults: drive fault, reset, e-stop. A fixed far target, whatever point
  // of the circle the stop left the arm at (a joint travel of 0.49 rad or
  // more), slowly (0.25 rad/s: 2 s or more): the fault comes while it runs.
  MotionLimits slow_joints;
  slow_joints.joint_velocity_rad_per_s = 0.25;
  auto m3 = joint_move(3, InverseKinematics(PaperGeometry(), {0, -200}).value(),
                       slow_joints);
  ASSERT_TRUE(c.Submit(m3).ok());
  ASSERT_TRUE(running(*m3));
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
  // Counted cycles, not time: the loop runs on with the input released,
  // and at least 200 cycles in all.
  const uint64_t released = c.Snapshot().cycle;
  ASSERT_TRUE(WaitFor([&] {
    const uint64_t cycle = c.Snapshot().cycle;
    return cycle >= released + 20 && cycle >= 200;
  }));
  c.Shutdown();
  EXPECT_GE(c.loop_timing().cycles, 200u);
  EXPECT_EQ(g_loop_allocations.load() - allocations_before, 0)
      << "allocations on the loop thread";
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
