// The controller's real loop thread against callers on other threads, all
// at once: what the service does from its gRPC threads (moves handed over
// and preempted, stops of every category, jogs fed and ended, the speed
// override, enable and fault reset, snapshots and metrics read). Written
// for ThreadSanitizer (scripts/test.sh runs it in build-tsan/): it is the
// core's test with more than one thread touching the controller. Truth: the
// simulator's own check of every setpoint it received (finite, within the
// drive's speed and the joint limits), every motion and jog handed over
// ends, and the loop shuts down DISABLED.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "d2delta/core/controller.h"
#include "d2delta/core/jog.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/sim_backend.h"
#include "d2delta/core/trajectory.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using testing::PaperGeometry;

TEST(ControllerThreadsTest, CallersOnOtherThreadsNeverCorruptTheLoop) {
  SteadyClock clock;
  SimOptions so;
  so.initial_position = InverseKinematics(PaperGeometry(), {0, -160}).value();
  SimBackend sim(so, &clock);
  sim.SetPositionLimits(PaperGeometry().limits());
  ASSERT_TRUE(sim.Open().ok());
  ControllerOptions co;
  co.realtime_priority = 0;  // TSan and CI alike; the test is not timed
  // The callers fault nothing on purpose; a loop stalled by the load (and
  // by TSan) must not end the run with a following error either.
  co.following_error_rad = 0.5;
  Controller c(co, &sim, &clock);
  c.Start();
  const auto geometry = std::make_shared<const RobotGeometry>(PaperGeometry());

  std::atomic<bool> running{true};
  std::atomic<int> motions_submitted{0}, motions_final{0};
  std::atomic<int> jogs_submitted{0}, jogs_finished{0};
  std::vector<std::thread> callers;

  // Moves: lines to random reachable points, planned from the published
  // position, half of them preempting whatever runs.
  callers.emplace_back([&] {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> x(-30, 30), y(-185, -140);
    uint64_t id = 1000;
    while (running.load()) {
      (void)c.Enable();
      const ControllerSnapshot s = c.Snapshot();
      if (s.state != ControllerState::kIdle || s.active_motion_id != 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        continue;
      }
      const ToolPoint from = ForwardKinematics(PaperGeometry(), s.commanded)
                                 .value_or(Configuration{})
                                 .tool;
      absl::StatusOr<ToolPath> path = ToolPath::Line(from, {x(rng), y(rng)});
      if (!path.ok()) continue;
      auto t = Trajectory::PlanToolPath(geometry, s.commanded, *path,
                                        MotionLimits(), PlanOptions());
      if (!t.ok()) continue;
      auto m = std::make_shared<Motion>(++id, *t, clock.NowNs() + 200'000'000,
                                        100000, 1, c.stop_epoch());
      if (!c.Submit(m).ok()) continue;
      ++motions_submitted;
      const auto give_up =
          std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!IsFinal(m->outcome()) &&
             std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      if (IsFinal(m->outcome())) ++motions_final;
    }
  });

  // Jogs: fed every 20 ms for a while, then ended by the client.
  callers.emplace_back([&] {
    uint64_t id = 5000;
    JogOptions o;
    o.geometry = geometry;
    o.limits = AxisLimits{0.4, 6.0, 150.0};
    while (running.load()) {
      auto jog = std::make_shared<JogSession>(++id, o, 1e-3, c.stop_epoch(), 0);
      jog->Command(id % 2 == 0 ? 0.5 : -0.5, 0.3, clock.NowNs());
      if (!c.SubmitJog(jog).ok()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      ++jogs_submitted;
      for (int i = 0; i < 10 && running.load(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        jog->Command(0.5, -0.3, clock.NowNs());
      }
      jog->End();
      const auto give_up =
          std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!jog->finished() && std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      if (jog->finished()) ++jogs_finished;
    }
  });

  // Stops of every category, the override, fault resets.
  callers.emplace_back([&] {
    std::mt19937_64 rng(2);
    std::uniform_int_distribution<int> category(0, 2);
    std::uniform_real_distribution<double> fraction(0.1, 1.0);
    while (running.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
      (void)c.SetSpeedOverride(fraction(rng));
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
      c.RequestStop(static_cast<StopCategory>(category(rng)));
      (void)c.ResetFaults();
      (void)c.started_cycle();
    }
  });

  // Readers: snapshots, loop timing, fault counters.
  callers.emplace_back([&] {
    uint64_t last_cycle = 0;
    while (running.load()) {
      const ControllerSnapshot s = c.Snapshot();
      EXPECT_GE(s.cycle, last_cycle);
      last_cycle = s.cycle;
      (void)c.loop_timing();
      (void)c.fault_count(ControllerFault::kFollowingError);
      (void)c.realtime();
      std::this_thread::yield();
    }
  });

  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  running = false;
  for (std::thread& t : callers) t.join();
  c.Shutdown();

  EXPECT_GT(motions_submitted.load(), 0);
  EXPECT_EQ(motions_final.load(), motions_submitted.load());
  EXPECT_GT(jogs_submitted.load(), 0);
  EXPECT_EQ(jogs_finished.load(), jogs_submitted.load());
  EXPECT_EQ(sim.setpoint_violations(), 0u) << sim.first_setpoint_violation();
  EXPECT_GT(sim.setpoints_checked(), 100u);
  EXPECT_EQ(c.Snapshot().state, ControllerState::kDisabled);
  RecordProperty("motions", motions_submitted.load());
  RecordProperty("jogs", jogs_submitted.load());
}

}  // namespace
}  // namespace d2delta::core
