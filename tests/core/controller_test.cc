#include "d2delta/core/controller.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/sim_backend.h"
#include "d2delta/util/error_info.h"
#include "tests/core/test_util.h"

namespace d2delta::core {
namespace {

using testing::PaperGeometry;
using testing::SeededRandom;

constexpr int64_t kPeriodNs = 1'000'000;

// A controller on a stepped clock and a noise-free simulated robot; every
// cycle's setpoint is captured through a recording backend wrapper.
class ControllerTest : public ::testing::Test {
 protected:
  struct Recorder final : Backend {
    explicit Recorder(SimBackend* s) : sim(s) {}
    std::string name() const override { return "recorder"; }
    BackendCapabilities capabilities() const override {
      return sim->capabilities();
    }
    absl::Status Open() override { return sim->Open(); }
    void Close() override { sim->Close(); }
    absl::Status Enable() override { return sim->Enable(); }
    void Disable() override {
      ++disables;
      sim->Disable();
    }
    void QuickStop() override {
      ++quick_stops;
      sim->QuickStop();
    }
    absl::StatusCode ReadState(JointState* s) override {
      return sim->ReadState(s);
    }
    absl::StatusCode WriteSetpoint(const JointSetpoint& sp) override {
      setpoints.push_back(sp);
      if (fault_before_write) {  // the drive faults after this cycle's read
        sim->InjectFault(*fault_before_write);
        fault_before_write.reset();
      }
      return sim->WriteSetpoint(sp);
    }
    absl::Status ResetFaults() override { return sim->ResetFaults(); }
    bool referenced() const override { return sim->referenced(); }
    // `estop_input`: an emergency-stop input the drives do not react to
    // by themselves (the controller has to).
    bool emergency_stop_active() const override {
      return estop_input || sim->emergency_stop_active();
    }
    absl::Status SetDigitalOutput(int i, bool v) override {
      return sim->SetDigitalOutput(i, v);
    }
    SimBackend* sim;
    std::vector<JointSetpoint> setpoints;
    int disables = 0;
    int quick_stops = 0;
    bool estop_input = false;
    std::optional<SimFault> fault_before_write;
  };

  void SetUp() override { Make(SimOptions()); }

  void Make(SimOptions o, ControllerOptions co = ControllerOptions()) {
    o.counts_per_revolution = 0;
    o.initial_position = IkOf({0, -150});
    sim_ = std::make_unique<SimBackend>(o, &clock_);
    rec_ = std::make_unique<Recorder>(sim_.get());
    ASSERT_TRUE(rec_->Open().ok());
    controller_ = std::make_unique<Controller>(co, rec_.get(), &clock_);
    Cycle();
  }

  static JointAngles IkOf(ToolPoint p) {
    return InverseKinematics(PaperGeometry(), p).value();
  }

  void Cycle(int n = 1) {
    for (int i = 0; i < n; ++i) {
      clock_.AdvanceNs(kPeriodNs);
      controller_->RunCycle();
    }
  }
  ControllerState State() { return controller_->Snapshot().state; }

  void EnableNow() {
    ASSERT_TRUE(controller_->Enable().ok());
    Cycle();
    ASSERT_EQ(State(), ControllerState::kIdle);
  }

  /// Enabled, on drives too slow (0.5 Hz) to follow a 0.5 rad move within
  /// a following-error tolerance of 0.005 rad.
  void MakeDriveThatCannotFollow() {
    SimOptions slow;
    slow.natural_frequency_hz = 0.5;
    ControllerOptions co;
    co.following_error_rad = 0.005;
    Make(slow, co);
    EnableNow();
  }

  std::shared_ptr<Motion> Line(ToolPoint to, MotionLimits l = MotionLimits()) {
    const JointAngles from = controller_->Snapshot().commanded;
    const ToolPoint start =
        ForwardKinematics(PaperGeometry(), from).value().tool;
    auto t = Trajectory::PlanToolPath(
        geometry_, from, ToolPath::Line(start, to).value(), l, PlanOptions());
    EXPECT_TRUE(t.ok()) << t.status();
    return std::make_shared<Motion>(++id_, *t, clock_.NowNs() + 1'000'000'000,
                                    100000, 1, controller_->stop_epoch());
  }

  std::shared_ptr<Motion> Joints(JointAngles to,
                                 MotionLimits l = MotionLimits()) {
    auto t = Trajectory::PlanJointMove(
        geometry_, controller_->Snapshot().commanded, to, l, PlanOptions());
    EXPECT_TRUE(t.ok()) << t.status();
    return std::make_shared<Motion>(++id_, *t, clock_.NowNs() + 1'000'000'000,
                                    100000, 1, controller_->stop_epoch());
  }

  // The paper's circle (docs/motion.md): a line to its start (20, -155),
  // 200 ms to settle, then one turn of radius 20 mm about (0, -155) at
  // 100 mm/s, handed over. @pre enabled. nullptr (a failure recorded) if
  // any step fails.
  static constexpr ToolPoint kPaperCircleCentre{0, -155};
  /// The tool where the loop last commanded it and where it measured it,
  /// on the paper's geometry.
  std::pair<ToolPoint, ToolPoint> PlannedAndMeasuredTool() {
    const ControllerSnapshot s = controller_->Snapshot();
    return {ForwardKinematics(PaperGeometry(), s.commanded).value().tool,
            ForwardKinematics(PaperGeometry(), s.measured).value().tool};
  }

  std::shared_ptr<Motion> StartPaperCircle() {
    auto to_start = Line({20, -155});
    if (!controller_->Submit(to_start).ok()) return nullptr;
    RunToEnd(*to_start);
    if (to_start->outcome() != MotionOutcome::kSucceeded) {
      ADD_FAILURE() << "the line to the circle's start did not succeed";
      return nullptr;
    }
    Cycle(200);  // settle
    MotionLimits limits;
    limits.tool_speed_mm_per_s = 100;
    auto t = Trajectory::PlanToolPath(
        geometry_, controller_->Snapshot().commanded,
        ToolPath::Circle(kPaperCircleCentre, 20, 0, 1).value(), limits,
        PlanOptions());
    if (!t.ok()) {
      ADD_FAILURE() << t.status();
      return nullptr;
    }
    auto circle =
        std::make_shared<Motion>(++id_, *t, clock_.NowNs() + 1'000'000'000,
                                 100000, 1, controller_->stop_epoch());
    if (!controller_->Submit(circle).ok()) return nullptr;
    return circle;
  }

  // Runs until the motion is final (bounded).
  void RunToEnd(const Motion& m, int max_cycles = 200000) {
    for (int i = 0; i < max_cycles && !IsFinal(m.outcome()); ++i) Cycle();
    ASSERT_TRUE(IsFinal(m.outcome()));
  }

  std::shared_ptr<const RobotGeometry> geometry_ =
      std::make_shared<const RobotGeometry>(PaperGeometry());
  SteppedClock clock_;
  std::unique_ptr<SimBackend> sim_;
  std::unique_ptr<Recorder> rec_;
  std::unique_ptr<Controller> controller_;
  uint64_t id_ = 0;
};

TEST_F(ControllerTest, EnableIsBumpless) {
  EXPECT_EQ(State(), ControllerState::kDisabled);
  EnableNow();
  const ControllerSnapshot s = controller_->Snapshot();
  EXPECT_EQ(s.commanded.theta1_rad, s.measured.theta1_rad);
  EXPECT_EQ(s.commanded.theta4_rad, s.measured.theta4_rad);
  ASSERT_FALSE(rec_->setpoints.empty());
  EXPECT_EQ(rec_->setpoints.front().position.theta1_rad, s.measured.theta1_rad);
}

TEST_F(ControllerTest, MotionIsRefusedUntilReferenced) {
  sim_->SetReferenced(false);
  EnableNow();
  auto m = Line({10, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle();
  EXPECT_EQ(m->outcome(), MotionOutcome::kRejected);
  EXPECT_EQ(m->end_reason(), MotionEndReason::kNotReady);
  EXPECT_EQ(State(), ControllerState::kIdle);
}

TEST_F(ControllerTest, AMotionThatArrivesAfterItsDeadlineNeverRuns) {
  EnableNow();
  auto t =
      Trajectory::PlanJointMove(geometry_, controller_->Snapshot().commanded,
                                {0.1, 0.1}, MotionLimits(), PlanOptions())
          .value();
  auto m = std::make_shared<Motion>(1, t, clock_.NowNs() + 500'000, 10, 1,
                                    controller_->stop_epoch());
  ASSERT_TRUE(controller_->Submit(m).ok());
  const size_t before = rec_->setpoints.size();
  Cycle();  // 1 ms later: past the 0.5 ms deadline
  EXPECT_EQ(m->outcome(), MotionOutcome::kRejected);
  EXPECT_EQ(m->end_reason(), MotionEndReason::kDeadlineExceeded);
  // Held still.
  EXPECT_EQ(rec_->setpoints.back().position.theta1_rad,
            rec_->setpoints[before - 1].position.theta1_rad);
}

// Thousands of random moves through the loop, a quarter of them stopped at a
// random time: every setpoint finite, inside the joint limits, and (by finite
// differences at the control period) within the joint velocity and
// acceleration limits; joint moves also within the jerk limit. Truth is the
// limits, not the planner's own numbers.
TEST_F(ControllerTest, RandomMovesKeepEverySetpointWithinLimits) {
  EnableNow();
  SeededRandom rng(7);
  D2_TRACE_SEED(rng);
  MotionLimits l;
  const RobotGeometry g = PaperGeometry();
  const double dt = 1e-3;
  int moves = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    MotionLimits req = l;
    req.tool_speed_mm_per_s = rng.Uniform(20, l.tool_speed_mm_per_s);
    req.joint_velocity_rad_per_s = rng.Uniform(0.5, l.joint_velocity_rad_per_s);
    std::shared_ptr<Motion> m;
    const bool joint_move = trial % 3 == 0;
    if (joint_move) {
      m = Joints({rng.Uniform(-1.4, 0.7), rng.Uniform(-0.7, 1.4)}, req);
    } else {
      const ToolPoint to{rng.Uniform(-50, 50), rng.Uniform(-195, -115)};
      const JointAngles from = controller_->Snapshot().commanded;
      const ToolPoint start = ForwardKinematics(g, from).value().tool;
      auto seg = ToolPath::Line(start, to);
      if (!seg.ok()) continue;
      auto t =
          Trajectory::PlanToolPath(geometry_, from, *seg, req, PlanOptions());
      if (!t.ok()) continue;  // outside: rejections are tested elsewhere
      m = std::make_shared<Motion>(++id_, *t, clock_.NowNs() + 1'000'000'000,
                                   10, 1, controller_->stop_epoch());
    }
    if (m == nullptr) continue;
    const size_t first = rec_->setpoints.size();
    ASSERT_TRUE(controller_->Submit(m).ok());
    // Every fourth move is stopped (category 2) at a random time: the brake
    // must keep the same limits.
    const bool stopped = trial % 4 == 1;
    if (stopped) {
      const int k = static_cast<int>(
          rng.Uniform(1.0, std::max(2.0, m->trajectory().duration_s() * 1000)));
      Cycle(k);
      controller_->RequestStop(StopCategory::kCategory2);
    }
    RunToEnd(*m);
    ASSERT_EQ(m->outcome(),
              stopped && m->end_reason() == MotionEndReason::kStopRequested
                  ? MotionOutcome::kStopped
                  : MotionOutcome::kSucceeded)
        << "trial " << trial << " " << ToString(m->end_reason());
    ++moves;
    const auto& sp = rec_->setpoints;
    for (size_t k = first; k < sp.size(); ++k) {
      const JointAngles q = sp[k].position;
      ASSERT_TRUE(std::isfinite(q.theta1_rad) && std::isfinite(q.theta4_rad));
      ASSERT_TRUE(CheckJointLimits(g, q).ok()) << "trial " << trial;
      if (k < first + 1) continue;
      const double v[2] = {(q.theta1_rad - sp[k - 1].position.theta1_rad) / dt,
                           (q.theta4_rad - sp[k - 1].position.theta4_rad) / dt};
      for (double x : v) {
        ASSERT_LE(std::fabs(x), req.joint_velocity_rad_per_s * 1.001 + 1e-9)
            << "trial " << trial << " k " << k - first;
      }
      if (k < first + 2) continue;
      const double a[2] = {(q.theta1_rad - 2 * sp[k - 1].position.theta1_rad +
                            sp[k - 2].position.theta1_rad) /
                               (dt * dt),
                           (q.theta4_rad - 2 * sp[k - 1].position.theta4_rad +
                            sp[k - 2].position.theta4_rad) /
                               (dt * dt)};
      for (double x : a) {
        ASSERT_LE(std::fabs(x), req.joint_acceleration_rad_per_s2 * 1.01 + 1e-6)
            << "trial " << trial << " k " << k - first;
      }
      if (!joint_move || k < first + 3) continue;
      const double j =
          (q.theta1_rad - 3 * sp[k - 1].position.theta1_rad +
           3 * sp[k - 2].position.theta1_rad - sp[k - 3].position.theta1_rad) /
          (dt * dt * dt);
      ASSERT_LE(std::fabs(j), req.joint_jerk_rad_per_s3 * 1.01 + 1e-3)
          << "trial " << trial;
    }
  }
  EXPECT_GT(moves, 600);
}

// Category 2: decelerate along the path within the limits, stay enabled.
TEST_F(ControllerTest, Category2StopBrakesOnThePathAndStaysEnabled) {
  EnableNow();
  const ToolPoint a =
      ForwardKinematics(PaperGeometry(), controller_->Snapshot().commanded)
          .value()
          .tool;
  const ToolPoint b{40, -150};
  auto m = Line(b);
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(80);  // at cruise
  ASSERT_EQ(State(), ControllerState::kMoving);
  controller_->RequestStop(StopCategory::kCategory2);
  Cycle();
  EXPECT_EQ(State(), ControllerState::kStopping);
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kStopped);
  EXPECT_EQ(State(), ControllerState::kIdle);
  EXPECT_TRUE(controller_->Snapshot().enabled);
  // Every commanded point lies on the segment (FK of the setpoints).
  for (const RecordSample& r : m->record()) {
    const ToolPoint o =
        ForwardKinematics(PaperGeometry(), r.commanded).value().tool;
    const double cross = (b.x_mm - a.x_mm) * (o.y_mm - a.y_mm) -
                         (b.y_mm - a.y_mm) * (o.x_mm - a.x_mm);
    ASSERT_NEAR(cross / std::hypot(b.x_mm - a.x_mm, b.y_mm - a.y_mm), 0.0,
                1e-9);
  }
  // It stopped before the end, and stays there.
  const ToolPoint end =
      ForwardKinematics(PaperGeometry(), controller_->Snapshot().commanded)
          .value()
          .tool;
  EXPECT_LT(end.x_mm, b.x_mm - 1.0);
}

// A loop that stalls for 50 ms mid-motion must not jump the setpoint by
// 50 ms of travel: one late cycle advances the trajectory by at most five
// periods, so the step stays within five periods at the joint speed limit.
TEST_F(ControllerTest, ALateCycleSlowsTheMotionInsteadOfJumpingTheSetpoint) {
  EnableNow();
  const ToolPoint b{40, -150};
  auto m = Line(b);
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(80);  // at cruise
  ASSERT_EQ(State(), ControllerState::kMoving);
  const JointSetpoint before = rec_->setpoints.back();
  clock_.AdvanceNs(50 * kPeriodNs);  // the loop wakes 50 ms late
  Cycle();
  const JointSetpoint after = rec_->setpoints.back();
  const double limit =
      5.0 * kPeriodNs * 1e-9 * MotionLimits().joint_velocity_rad_per_s;
  const double step = std::max(
      std::abs(after.position.theta1_rad - before.position.theta1_rad),
      std::abs(after.position.theta4_rad - before.position.theta4_rad));
  EXPECT_GT(step, 0.0);  // it still moves on
  EXPECT_LE(step, limit);
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kSucceeded);
  const ToolPoint end =
      ForwardKinematics(PaperGeometry(), controller_->Snapshot().commanded)
          .value()
          .tool;
  EXPECT_NEAR(end.x_mm, b.x_mm, 1e-9);
  EXPECT_NEAR(end.y_mm, b.y_mm, 1e-9);
}

// A stalled loop (a loaded machine, a VM's host taking the CPU) lets the
// drives run on at the commanded velocity, ahead of the last setpoint; that
// is the computer's lateness, not a drive that cannot follow, and must not
// fault a move at the joint speed limit, however long the stall. Truth: the
// outcome, and the joint speed at the stall (the limit, 4 rad/s).
TEST_F(ControllerTest, AStallAtTheJointSpeedLimitIsNoFollowingError) {
  for (const int stall_ms : {3, 6, 10, 15, 20, 30, 50, 100, 300}) {
    SCOPED_TRACE(::testing::Message() << "stall " << stall_ms << " ms");
    Make(SimOptions());
    EnableNow();
    auto m = Joints(IkOf({0, -200}));  // 0.88 rad per joint
    ASSERT_TRUE(controller_->Submit(m).ok());
    int n = 0;
    while (
        std::abs(rec_->setpoints.back().velocity_feedforward.theta1_rad_per_s) <
            0.99 * MotionLimits().joint_velocity_rad_per_s &&
        n++ < 1000) {
      Cycle();
    }
    ASSERT_LT(n, 1000) << "never at the joint speed limit";
    clock_.AdvanceNs(stall_ms * kPeriodNs);
    RunToEnd(*m);
    EXPECT_STREQ(ToString(m->outcome()), ToString(MotionOutcome::kSucceeded))
        << ToString(controller_->Snapshot().fault);
  }
}

// The same for stalls of random length (2 to 50 ms) at random moments
// throughout fast moves (joint moves at the joint speed limit, lines at the
// tool speed limit), as a loaded virtual machine produces them. Seeded.
TEST_F(ControllerTest, RandomStallsDuringFastMovesAreNoFollowingError) {
  std::mt19937_64 rng(20261221);
  std::uniform_int_distribution<int> gap_ms(2, 50);
  std::uniform_int_distribution<int> on_time_cycles(1, 60);
  for (int trial = 0; trial < 20; ++trial) {
    SCOPED_TRACE(::testing::Message() << "trial " << trial);
    Make(SimOptions());
    EnableNow();
    auto m = trial % 2 == 0 ? Joints(IkOf({0, -200})) : Line({40, -190});
    ASSERT_TRUE(controller_->Submit(m).ok());
    int stalls = 0;
    for (int i = 0; i < 100000 && !IsFinal(m->outcome()); ++i) {
      Cycle(on_time_cycles(rng));
      clock_.AdvanceNs(gap_ms(rng) * kPeriodNs);
      ++stalls;
    }
    RunToEnd(*m);
    EXPECT_GT(stalls, 3);
    EXPECT_STREQ(ToString(m->outcome()), ToString(MotionOutcome::kSucceeded))
        << ToString(controller_->Snapshot().fault);
  }
}

// ... while a drive that does not follow still faults, stall or not: the
// allowance for the run-on lasts only while the drives settle after the
// stall (20 ms).
TEST_F(ControllerTest, ADriveThatCannotFollowFaultsAfterAStallToo) {
  MakeDriveThatCannotFollow();
  auto m = Joints({0.5, 0.5});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(20);
  clock_.AdvanceNs(30 * kPeriodNs);
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kAborted);
  EXPECT_EQ(controller_->Snapshot().fault, ControllerFault::kFollowingError);
}

// docs/motion.md's tracking bound, on a clock no machine load can disturb:
// the paper's circle at 100 mm/s, the default simulated drives (servo lag,
// latency, limits; no noise or quantisation), measured tool within 0.2 mm of
// the plan on every cycle. tests/python/test_motion.py checks the same run
// through the real-time server, where late cycles get a looser bound.
TEST_F(ControllerTest, TheCircleTracksThePlanWithinTwoTenthsOfAMillimetre) {
  EnableNow();
  const std::shared_ptr<Motion> circle = StartPaperCircle();
  ASSERT_NE(circle, nullptr);
  const ToolPoint centre = kPaperCircleCentre;
  double worst_mm = 0;
  int cycles = 0;
  for (; cycles < 5000 && !IsFinal(circle->outcome()); ++cycles) {
    Cycle();
    const auto [planned, measured] = PlannedAndMeasuredTool();
    EXPECT_NEAR(
        std::hypot(planned.x_mm - centre.x_mm, planned.y_mm - centre.y_mm),
        20.0, 1e-6);
    worst_mm = std::max(worst_mm, std::hypot(planned.x_mm - measured.x_mm,
                                             planned.y_mm - measured.y_mm));
  }
  EXPECT_EQ(circle->outcome(), MotionOutcome::kSucceeded);
  EXPECT_GT(cycles, 1200);  // 125.7 mm at 100 mm/s, plus the ramps
  EXPECT_LT(worst_mm, 0.2);
}

// The same circle through a stalled loop (d2delta.tracking, OnTimeSamples:
// the real-time tests judge the samples of a late cycle's next 20 ms apart):
// whatever the stall, the drives run on along the path at most 2 mm, and
// 20 ms after it the tool tracks within 0.2 mm again (it takes them 3 ms;
// the worst, 0.46 mm, is the run-on of 9.5 ms less the 5 ms the plan moves
// on: docs/motion.md). Truth: the plan.
TEST_F(ControllerTest, AfterAStallTheCircleTracksWithinTwoTenthsAgainIn20Ms) {
  for (const int stall_ms : {2, 4, 7, 10, 15, 20, 30, 50, 100, 300}) {
    SCOPED_TRACE(::testing::Message() << "stall " << stall_ms << " ms");
    Make(SimOptions());
    EnableNow();
    const std::shared_ptr<Motion> circle = StartPaperCircle();
    ASSERT_NE(circle, nullptr);
    double worst_mm = 0, worst_settled_mm = 0, settle_ms = 0;
    int64_t stall_end_ns = 0;
    for (int cycles = 0; cycles < 5000 && !IsFinal(circle->outcome());
         ++cycles) {
      if (cycles == 600) {  // at cruise, on the far side of the circle
        clock_.AdvanceNs(stall_ms * kPeriodNs);
        stall_end_ns = clock_.NowNs() + kPeriodNs;
      }
      Cycle();
      const auto [planned, measured] = PlannedAndMeasuredTool();
      const double e = std::hypot(planned.x_mm - measured.x_mm,
                                  planned.y_mm - measured.y_mm);
      worst_mm = std::max(worst_mm, e);
      const double since_ms =
          static_cast<double>(clock_.NowNs() - stall_end_ns) * 1e-6;
      if (stall_end_ns == 0 || since_ms > 20.0) {
        worst_settled_mm = std::max(worst_settled_mm, e);
      }
      if (stall_end_ns != 0 && e > 0.2) settle_ms = since_ms;
    }
    EXPECT_STREQ(ToString(circle->outcome()),
                 ToString(MotionOutcome::kSucceeded));
    EXPECT_LT(worst_mm, 2.0);
    EXPECT_LT(worst_settled_mm, 0.2);
    RecordProperty("stall_" + std::to_string(stall_ms) + "ms_worst_mm",
                   std::to_string(worst_mm));
    RecordProperty("stall_" + std::to_string(stall_ms) + "ms_settle_ms",
                   std::to_string(settle_ms));
  }
}

TEST_F(ControllerTest, SpeedOverrideSlowsHoldsAndResumesTheRunningMotion) {
  EXPECT_EQ(controller_->SetSpeedOverride(1.5).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_NE(controller_->SetSpeedOverride(-0.1).message().find("-10 %"),
            std::string::npos);
  EnableNow();
  const ToolPoint b{40, -150};
  MotionLimits slow;
  slow.tool_speed_mm_per_s = 50;
  auto m = Line(b, slow);  // 0.8 s
  const double planned_s = m->trajectory().duration_s();
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(100);
  ASSERT_TRUE(controller_->SetSpeedOverride(0.0).ok());
  Cycle(1000);
  ControllerSnapshot s = controller_->Snapshot();
  EXPECT_EQ(s.state, ControllerState::kMoving);
  EXPECT_EQ(s.speed_override, 0.0);
  EXPECT_EQ(s.effective_speed_override, 0.0);
  const JointAngles held = s.commanded;
  Cycle(200);
  EXPECT_EQ(controller_->Snapshot().commanded.theta1_rad, held.theta1_rad);
  EXPECT_EQ(controller_->Snapshot().commanded.theta4_rad, held.theta4_rad);
  ASSERT_TRUE(controller_->SetSpeedOverride(1.0).ok());
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kSucceeded);
  EXPECT_GT(static_cast<double>(m->ended_ns() - m->started_ns()) * 1e-9,
            planned_s + 1.0);
  const ToolPoint end =
      ForwardKinematics(PaperGeometry(), controller_->Snapshot().commanded)
          .value()
          .tool;
  EXPECT_NEAR(end.x_mm, b.x_mm, 1e-9);
  EXPECT_NEAR(end.y_mm, b.y_mm, 1e-9);
  // Idle, a new override applies at once.
  ASSERT_TRUE(controller_->SetSpeedOverride(0.25).ok());
  Cycle();
  EXPECT_EQ(controller_->Snapshot().effective_speed_override, 0.25);
}

TEST_F(ControllerTest, AStopUnderOverrideBrakesFromTheExecutedSpeed) {
  EnableNow();
  ASSERT_TRUE(controller_->SetSpeedOverride(0.3).ok());
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(300);
  ASSERT_EQ(State(), ControllerState::kMoving);
  const JointSetpoint before = rec_->setpoints.back();
  controller_->RequestStop(StopCategory::kCategory2);
  Cycle();
  const JointSetpoint after = rec_->setpoints.back();
  // The first braking step continues at the executed (30 %) speed.
  const double expected =
      std::abs(before.velocity_feedforward.theta1_rad_per_s) * 1e-3;
  EXPECT_NEAR(std::abs(after.position.theta1_rad - before.position.theta1_rad),
              expected, 0.05 * expected + 1e-9);
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kStopped);
}

TEST_F(ControllerTest, Category1StopsThenDisablesCategory0DisablesAtOnce) {
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(80);
  controller_->RequestStop(StopCategory::kCategory1);
  Cycle();
  EXPECT_EQ(State(), ControllerState::kStopping);
  RunToEnd(*m);
  EXPECT_EQ(State(), ControllerState::kDisabled);
  EnableNow();
  auto m2 = Line({-40, -150});
  ASSERT_TRUE(controller_->Submit(m2).ok());
  Cycle(80);
  const int disables = rec_->disables;
  controller_->RequestStop(StopCategory::kCategory0);
  Cycle();
  EXPECT_EQ(State(), ControllerState::kDisabled);
  EXPECT_EQ(rec_->disables, disables + 1);
  EXPECT_EQ(m2->outcome(), MotionOutcome::kStopped);
}

TEST_F(ControllerTest, LeaseLapseStartsTheStopWithinOneCycleOfTheDeadline) {
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(50);
  const int64_t deadline = clock_.NowNs() + 10 * kPeriodNs + kPeriodNs / 2;
  controller_->SetLeaseDeadline(deadline);
  while (clock_.NowNs() <= deadline) {
    Cycle();
    if (clock_.NowNs() <= deadline) {
      ASSERT_EQ(State(), ControllerState::kMoving);
    }
  }
  // The first cycle after the deadline already brakes.
  EXPECT_EQ(State(), ControllerState::kStopping);
  RunToEnd(*m);
  EXPECT_EQ(m->end_reason(), MotionEndReason::kLeaseLapsed);
}

TEST_F(ControllerTest, PreemptionReportsPreempted) {
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(50);
  auto m2 = Joints({0.0, 0.0});
  EXPECT_EQ(controller_->Submit(m2).code(),
            absl::StatusCode::kFailedPrecondition);
  controller_->RequestStop(StopCategory::kCategory2,
                           MotionEndReason::kPreempted);
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kPreempted);
  auto m3 = Joints({0.0, 0.0});
  ASSERT_TRUE(controller_->Submit(m3).ok());
  RunToEnd(*m3);
  EXPECT_EQ(m3->outcome(), MotionOutcome::kSucceeded);
}

// CancelMotion's core: a cancel brakes the motion it names on its path
// (category 2: still enabled), is a no-op once that motion has ended, and
// can never reach the motion that replaced it; a motion cancelled before
// the loop takes it never starts.
TEST_F(ControllerTest, ACancelStopsOnlyTheMotionItNames) {
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(60);
  ASSERT_EQ(m->outcome(), MotionOutcome::kRunning);
  const double s_at_cancel = m->progress_s();
  EXPECT_GT(s_at_cancel, 0.0);
  EXPECT_LT(s_at_cancel, m->trajectory().length());
  m->RequestCancel(StopCategory::kCategory2);
  Cycle();
  EXPECT_EQ(State(), ControllerState::kStopping);
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kStopped);
  EXPECT_EQ(m->end_reason(), MotionEndReason::kStopRequested);
  EXPECT_EQ(State(), ControllerState::kIdle);  // category 2: power stays on
  // Braked on the path, short of its end.
  EXPECT_LT(m->progress_s(), m->trajectory().length());
  EXPECT_GE(m->progress_s(), s_at_cancel);

  // The next motion runs to its end although the old one is cancelled
  // again (a late retry of the cancel).
  auto m2 = Line({-40, -150});
  ASSERT_TRUE(controller_->Submit(m2).ok());
  Cycle(20);
  m->RequestCancel(StopCategory::kCategory0);
  RunToEnd(*m2);
  EXPECT_EQ(m2->outcome(), MotionOutcome::kSucceeded);
  EXPECT_NEAR(m2->progress_s(), m2->trajectory().length(), 1e-9);
  EXPECT_EQ(State(), ControllerState::kIdle);

  // A cancel taken in the same cycle as a preemption's stop: the motion
  // reports the cancel (STOPPED), not the preemption.
  auto m4 = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m4).ok());
  Cycle(20);
  controller_->RequestStop(StopCategory::kCategory2,
                           MotionEndReason::kPreempted);
  m4->RequestCancel(StopCategory::kCategory2);
  RunToEnd(*m4);
  EXPECT_EQ(m4->outcome(), MotionOutcome::kStopped);
  EXPECT_EQ(m4->end_reason(), MotionEndReason::kStopRequested);
  Cycle(5);
  ASSERT_EQ(State(), ControllerState::kIdle);

  // Cancelled before the loop took it: rejected, never moved.
  auto m3 = Line({0, -150});
  m3->RequestCancel(StopCategory::kCategory2);
  ASSERT_TRUE(controller_->Submit(m3).ok());
  Cycle();
  EXPECT_EQ(m3->outcome(), MotionOutcome::kRejected);
  EXPECT_EQ(m3->end_reason(), MotionEndReason::kStopRequested);
  EXPECT_EQ(m3->progress_s(), 0.0);
}

// Every injected fault reaches FAULT in the first cycle after it, aborts
// the motion, and the commanded position holds from then on.
TEST_F(ControllerTest, EachFaultReachesFaultWithinOneCycleAndHolds) {
  struct Case {
    const char* name;
    std::function<void(SimBackend*)> inject;
    ControllerFault expected;
  };
  const std::vector<Case> cases = {
      {"drive theta1",
       [](SimBackend* s) { s->InjectFault(SimFault::kDriveTheta1); },
       ControllerFault::kBackendFault},
      {"drive theta4",
       [](SimBackend* s) { s->InjectFault(SimFault::kDriveTheta4); },
       ControllerFault::kBackendFault},
      {"encoder dropout",
       [](SimBackend* s) { s->InjectFault(SimFault::kEncoderDropout); },
       ControllerFault::kFeedbackLost},
      {"comm timeout",
       [](SimBackend* s) { s->InjectFault(SimFault::kCommTimeout); },
       ControllerFault::kFeedbackLost},
      {"emergency stop", [](SimBackend* s) { s->SetEmergencyStop(true); },
       ControllerFault::kEmergencyStop},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Make(SimOptions());
    EnableNow();
    auto m = Line({40, -150});
    ASSERT_TRUE(controller_->Submit(m).ok());
    Cycle(60);
    c.inject(sim_.get());
    Cycle();
    const ControllerSnapshot s = controller_->Snapshot();
    EXPECT_EQ(s.state, ControllerState::kFault);
    EXPECT_EQ(s.fault, c.expected);
    // The backend's fault word says why, also when the feedback is lost.
    EXPECT_NE(s.fault_word, 0u);
    EXPECT_EQ(s.feedback_valid, c.expected != ControllerFault::kFeedbackLost);
    EXPECT_EQ(m->outcome(), MotionOutcome::kAborted);
    const JointAngles held = s.commanded;
    const size_t n = rec_->setpoints.size();
    Cycle(20);
    EXPECT_EQ(State(), ControllerState::kFault);
    for (size_t k = n; k < rec_->setpoints.size(); ++k) {
      // Any setpoint after the fault is the hold position, not the path.
      EXPECT_LT(
          std::fabs(rec_->setpoints[k].position.theta1_rad - held.theta1_rad),
          0.01);
      EXPECT_EQ(rec_->setpoints[k].velocity_feedforward.theta1_rad_per_s, 0.0);
    }
    // A motion is refused in FAULT.
    auto t = Trajectory::PlanJointMove(geometry_, held, {0.0, 0.0},
                                       MotionLimits(), PlanOptions());
    if (t.ok()) {
      auto m2 = std::make_shared<Motion>(99, *t, clock_.NowNs() + 1'000'000'000,
                                         10, 1, controller_->stop_epoch());
      ASSERT_TRUE(controller_->Submit(m2).ok());
      Cycle();
      EXPECT_EQ(m2->outcome(), MotionOutcome::kRejected);
    }
  }
}

// A drive that faults between a cycle's read and its write refuses the write
// (the sim's drive disables itself). The fault is still named by its cause,
// as when the read sees it first: the CI run of ce590e3 showed the server test
// lose this race about once in a few hundred runs.
TEST_F(ControllerTest, ADriveFaultBetweenReadAndWriteIsNamedByTheDrive) {
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(60);
  rec_->fault_before_write = SimFault::kDriveTheta4;
  Cycle();
  const ControllerSnapshot s = controller_->Snapshot();
  EXPECT_EQ(s.state, ControllerState::kFault);
  EXPECT_EQ(s.fault, ControllerFault::kBackendFault) << ToString(s.fault);
  EXPECT_EQ(s.fault_word, kFaultDriveTheta4);
  EXPECT_EQ(m->outcome(), MotionOutcome::kAborted);
  EXPECT_EQ(m->end_reason(), MotionEndReason::kFault);
  EXPECT_EQ(m->fault_word(), kFaultDriveTheta4);
}

// The emergency stop is a stop category 1 by the drives: the controller
// quick-stops them (it does not cut the power and let the arm coast), so
// each joint is at rest after v / a of the drives' quick-stop ramp.
TEST_F(ControllerTest, EmergencyStopQuickStopsTheDrives) {
  SimOptions o;
  Make(o);
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(150);  // cruising
  JointState js;
  ASSERT_EQ(sim_->ReadState(&js), absl::StatusCode::kOk);
  const double v = std::max(std::fabs(js.velocity.theta1_rad_per_s),
                            std::fabs(js.velocity.theta4_rad_per_s));
  ASSERT_GT(v, 0.2);
  const int disables = rec_->disables;
  rec_->estop_input = true;
  Cycle();
  EXPECT_EQ(State(), ControllerState::kFault);
  EXPECT_EQ(controller_->Snapshot().fault, ControllerFault::kEmergencyStop);
  EXPECT_EQ(m->outcome(), MotionOutcome::kAborted);
  EXPECT_EQ(rec_->quick_stops, 1);
  EXPECT_EQ(rec_->disables, disables);
  // At rest after the ramp (a coast would still move v e^(-t/tau)).
  const double t_stop = v / o.quick_stop_deceleration_rad_per_s2;
  Cycle(static_cast<int>(std::ceil(t_stop * 1e3)) + 2);
  ASSERT_EQ(sim_->ReadState(&js), absl::StatusCode::kOk);
  EXPECT_FALSE(js.enabled);
  EXPECT_EQ(js.velocity.theta1_rad_per_s, 0.0);
  EXPECT_EQ(js.velocity.theta4_rad_per_s, 0.0);
  // Released and reset: DISABLED, the drives off until an Enable.
  rec_->estop_input = false;
  sim_->SetEmergencyStop(false);
  ASSERT_TRUE(controller_->ResetFaults().ok());
  Cycle();
  EXPECT_EQ(State(), ControllerState::kDisabled);
  EnableNow();
}

// Path-synchronised outputs fire in the cycle whose setpoint passes their
// arc length: within one control period after the exact crossing time of
// the plan (found by bisection on s(t), independent of the loop).
TEST_F(ControllerTest, OutputEventsFireOnTheCycleThatPassesTheirPoint) {
  EnableNow();
  auto m = Line({40, -150});
  const Trajectory& traj = m->trajectory();
  const double length = traj.length();
  ASSERT_NEAR(length, 40.0, 1e-9);
  const std::vector<OutputEvent> events = {
      {25.0, 1, true}, {10.0, 0, true}, {length, 0, false}, {0.0, 2, true}};
  m->SetOutputEvents(events);
  ASSERT_EQ(m->output_events()[0].s, 0.0);  // sorted by s
  const auto crossing_s = [&](double s) {
    double lo = 0.0, hi = traj.duration_s();
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (traj.StateAt(mid).s >= s ? hi : lo) = mid;
    }
    return hi;
  };
  ASSERT_TRUE(controller_->Submit(m).ok());
  RunToEnd(*m);
  ASSERT_EQ(m->outcome(), MotionOutcome::kSucceeded);
  const std::vector<DigitalOutputEvent> log = sim_->DigitalOutputLog();
  ASSERT_EQ(log.size(), 4u);
  for (size_t i = 0; i < m->output_events().size(); ++i) {
    const OutputEvent& e = m->output_events()[i];
    SCOPED_TRACE(e.s);
    const double fired_s = static_cast<double>(m->event_fired_ns(i)) * 1e-9;
    const double exact_s = crossing_s(e.s);
    EXPECT_GE(fired_s, exact_s - 1e-9);
    EXPECT_LE(fired_s, exact_s + kPeriodNs * 1e-9 + 1e-9);
    // The backend saw it then, in order, with the right index and value.
    EXPECT_EQ(log[i].index, e.output);
    EXPECT_EQ(log[i].value, e.value);
    EXPECT_EQ(log[i].time_ns - m->started_ns(), m->event_fired_ns(i));
  }
}

// A stop before an event's point: the event never fires.
TEST_F(ControllerTest, AnOutputEventBeyondAStopNeverFires) {
  EnableNow();
  auto m = Line({40, -150});
  m->SetOutputEvents({{39.0, 0, true}});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(30);
  controller_->RequestStop(StopCategory::kCategory2);
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kStopped);
  EXPECT_EQ(m->event_fired_ns(0), -1);
  EXPECT_TRUE(sim_->DigitalOutputLog().empty());
}

TEST_F(ControllerTest, ResetAfterAFaultReturnsToDisabled) {
  EnableNow();
  sim_->InjectFault(SimFault::kDriveTheta1);
  Cycle();
  ASSERT_EQ(State(), ControllerState::kFault);
  const absl::Status refused = controller_->Enable();
  EXPECT_EQ(refused.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(util::ErrorReason(refused), "CONTROLLER_FAULT");
  EXPECT_EQ(util::ErrorMetadata(refused).at("fault"), "backend fault");
  EXPECT_EQ(util::ErrorMetadata(refused).at("fault_word"),
            absl::StrCat(kFaultDriveTheta1));
  ASSERT_TRUE(controller_->ResetFaults().ok());
  Cycle();
  EXPECT_EQ(State(), ControllerState::kDisabled);
  EnableNow();
}

// While it brakes, Enable says to wait (a retry after IDLE succeeds).
TEST_F(ControllerTest, EnableWhileStoppingSaysSo) {
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(60);
  controller_->RequestStop(StopCategory::kCategory1);
  Cycle();
  ASSERT_EQ(State(), ControllerState::kStopping);
  const absl::Status refused = controller_->Enable();
  EXPECT_EQ(refused.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(util::ErrorReason(refused), "CONTROLLER_STOPPING");
  EXPECT_EQ(util::ErrorMetadata(refused).at("state"), "STOPPING");
  RunToEnd(*m);
  EXPECT_EQ(State(), ControllerState::kDisabled);
  EnableNow();
}

TEST_F(ControllerTest, FollowingErrorBeyondToleranceFaults) {
  MakeDriveThatCannotFollow();
  auto m = Joints({0.5, 0.5});
  ASSERT_TRUE(controller_->Submit(m).ok());
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kAborted);
  EXPECT_EQ(controller_->Snapshot().fault, ControllerFault::kFollowingError);
  EXPECT_GT(m->max_following_error_rad(), 0.005);
}

// A stop cancels a motion planned before it, even one handed over later
// (the stop epoch), so a Stop pressed while a move is being planned wins.
TEST_F(ControllerTest, AStopCancelsAMotionPlannedBeforeIt) {
  EnableNow();
  auto m = Line({10, -150});  // planned with the current epoch
  controller_->RequestStop(StopCategory::kCategory2);
  Cycle();
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle();
  EXPECT_EQ(m->outcome(), MotionOutcome::kRejected);
  EXPECT_EQ(m->end_reason(), MotionEndReason::kStopRequested);
  EXPECT_EQ(State(), ControllerState::kIdle);
}

// A stop during a preemption's brake turns it into a stop: the motion
// reports STOPPED, and a motion planned for the preemption is cancelled.
TEST_F(ControllerTest, AStopDuringAPreemptionWins) {
  EnableNow();
  auto m = Line({40, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(60);
  const uint64_t epoch = controller_->RequestStop(StopCategory::kCategory2,
                                                  MotionEndReason::kPreempted);
  Cycle();
  controller_->RequestStop(StopCategory::kCategory2);  // the operator
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kStopped);
  auto t =
      Trajectory::PlanJointMove(geometry_, controller_->Snapshot().commanded,
                                {0.0, 0.0}, MotionLimits(), PlanOptions())
          .value();
  auto next = std::make_shared<Motion>(9, t, clock_.NowNs() + 1'000'000'000, 10,
                                       1, epoch);
  ASSERT_TRUE(controller_->Submit(next).ok());
  Cycle();
  EXPECT_EQ(next->outcome(), MotionOutcome::kRejected);
}

// In FAULT, category 0 and 1 still switch the drives off; a reset leaves
// them off; an Enable followed at once by a Disable ends DISABLED.
TEST_F(ControllerTest, PowerOffWorksInFaultAndRightAfterEnable) {
  EnableNow();
  sim_->InjectFault(SimFault::kEncoderDropout);  // drives stay powered
  Cycle();
  ASSERT_EQ(State(), ControllerState::kFault);
  // Category 1 with no path to brake on: the drives' quick stop.
  const int before = rec_->quick_stops;
  controller_->RequestStop(StopCategory::kCategory1);
  Cycle();
  EXPECT_EQ(rec_->quick_stops, before + 1);
  EXPECT_FALSE(controller_->Snapshot().enabled);
  EXPECT_EQ(State(), ControllerState::kFault);
  sim_->ClearFault(SimFault::kEncoderDropout);
  ASSERT_TRUE(controller_->ResetFaults().ok());
  Cycle();
  ASSERT_EQ(State(), ControllerState::kDisabled);
  EXPECT_FALSE(controller_->Snapshot().enabled);
  ASSERT_TRUE(controller_->Enable().ok());
  controller_->Disable();  // before the loop adopted the Enable
  Cycle(3);
  EXPECT_EQ(State(), ControllerState::kDisabled);
  EXPECT_FALSE(controller_->Snapshot().enabled);
}

// A new lease (release, then someone else acquires) stops a motion started
// under the old one even though the deadline is in the future.
TEST_F(ControllerTest, AMotionDoesNotRunOnUnderAnotherLease) {
  controller_->SetLeaseGeneration(1);
  EnableNow();
  auto t =
      Trajectory::PlanJointMove(geometry_, controller_->Snapshot().commanded,
                                {0.3, 0.3}, MotionLimits(), PlanOptions())
          .value();
  auto m = std::make_shared<Motion>(1, t, clock_.NowNs() + 1'000'000'000, 10000,
                                    1, controller_->stop_epoch(), 1);
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle(20);
  ASSERT_EQ(State(), ControllerState::kMoving);
  controller_->SetLeaseGeneration(3);
  controller_->SetLeaseDeadline(clock_.NowNs() + 1'000'000'000);
  Cycle();
  EXPECT_EQ(State(), ControllerState::kStopping);
  RunToEnd(*m);
  EXPECT_EQ(m->end_reason(), MotionEndReason::kLeaseLapsed);
}

}  // namespace
}  // namespace d2delta::core

namespace d2delta::core {
namespace {

class ControllerJogTest : public ControllerTest {
 protected:
  std::shared_ptr<JogSession> NewJog(double f1, double f2,
                                     JogMode mode = JogMode::kJoint) {
    JogOptions o;
    o.mode = mode;
    o.geometry = geometry_;
    o.limits = mode == JogMode::kJoint ? AxisLimits{0.4, 6.0, 150.0}
                                       : AxisLimits{25.0, 250.0, 5000.0};
    auto jog = std::make_shared<JogSession>(++id_, o, 1e-3,
                                            controller_->stop_epoch(), 0);
    jog->Command(f1, f2, clock_.NowNs());
    return jog;
  }
  double Theta1RateFeedForward() {
    return rec_->setpoints.back().velocity_feedforward.theta1_rad_per_s;
  }
  void RunUntilFinished(const JogSession& j, int max_cycles = 10000) {
    for (int i = 0; i < max_cycles && !j.finished(); ++i) Cycle();
    ASSERT_TRUE(j.finished());
  }
};

// The deadman test: the stop begins on the first cycle after the
// jog timeout, not later.
TEST_F(ControllerJogTest, TheDeadmanStartsTheStopWithinOneCycleOfTheTimeout) {
  EnableNow();
  auto jog = NewJog(1.0, 0.0);
  ASSERT_TRUE(controller_->SubmitJog(jog).ok());
  int64_t last_command_ns = 0;
  for (int i = 0; i < 300; ++i) {  // commands every 20 ms for 0.3 s
    if (i % 20 == 0) {
      last_command_ns = clock_.NowNs();
      jog->Command(1.0, 0.0, last_command_ns);
    }
    Cycle();
  }
  ASSERT_TRUE(jog->started());
  ASSERT_EQ(State(), ControllerState::kMoving);
  EXPECT_NEAR(Theta1RateFeedForward(), 0.4, 1e-9);  // jog speed
  const int64_t deadline = last_command_ns + 200'000'000;
  while (clock_.NowNs() + kPeriodNs <= deadline) {
    Cycle();
    ASSERT_EQ(State(), ControllerState::kMoving);
    ASSERT_NEAR(Theta1RateFeedForward(), 0.4, 1e-9);
  }
  Cycle();  // the first cycle after the deadline
  EXPECT_GT(clock_.NowNs(), deadline);
  EXPECT_LE(clock_.NowNs(), deadline + kPeriodNs);
  EXPECT_EQ(State(), ControllerState::kStopping);
  EXPECT_LT(Theta1RateFeedForward(), 0.4);
  RunUntilFinished(*jog);
  EXPECT_EQ(jog->end_reason(), JogEndReason::kDeadman);
  EXPECT_EQ(State(), ControllerState::kIdle);
  EXPECT_EQ(Theta1RateFeedForward(), 0.0);
  // The next motion starts where the jog ended.
  auto m = Line({0, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  RunToEnd(*m);
  EXPECT_EQ(m->outcome(), MotionOutcome::kSucceeded);
}

TEST_F(ControllerJogTest, TheClientsEndBrakesToRestAndStaysEnabled) {
  EnableNow();
  auto jog = NewJog(0.0, -1.0, JogMode::kCartesian);
  ASSERT_TRUE(controller_->SubmitJog(jog).ok());
  Cycle(100);
  auto m = Line({0, -150});
  ASSERT_TRUE(controller_->Submit(m).ok());
  Cycle();
  EXPECT_EQ(m->outcome(), MotionOutcome::kRejected);  // busy jogging
  jog->End();
  RunUntilFinished(*jog);
  EXPECT_EQ(jog->end_reason(), JogEndReason::kClientEnded);
  EXPECT_EQ(State(), ControllerState::kIdle);
  const ToolPoint p =
      ForwardKinematics(PaperGeometry(), controller_->Snapshot().commanded)
          .value()
          .tool;
  EXPECT_NEAR(p.x_mm, 0.0, 1e-6);  // straight down
  EXPECT_LT(p.y_mm, -151.0);
}

TEST_F(ControllerJogTest, StopsLeasesAndFaultsEndAJog) {
  EnableNow();
  // Category 1: brakes, then powers off.
  auto jog = NewJog(-1.0, 0.0);
  ASSERT_TRUE(controller_->SubmitJog(jog).ok());
  Cycle(50);
  controller_->RequestStop(StopCategory::kCategory1);
  Cycle();
  EXPECT_EQ(State(), ControllerState::kStopping);
  RunUntilFinished(*jog);
  EXPECT_EQ(jog->end_reason(), JogEndReason::kStopRequested);
  EXPECT_EQ(State(), ControllerState::kDisabled);
  // A lease that lapses.
  EnableNow();
  controller_->SetLeaseGeneration(5);
  controller_->SetLeaseDeadline(clock_.NowNs() + 50'000'000);
  JogOptions o = NewJog(0, 0)->options();
  auto leased = std::make_shared<JogSession>(++id_, o, 1e-3,
                                             controller_->stop_epoch(), 5);
  for (int i = 0; i < 100; ++i) {
    leased->Command(1.0, 0.0, clock_.NowNs());
    if (i == 0) {
      ASSERT_TRUE(controller_->SubmitJog(leased).ok());
    }
    Cycle();
  }
  RunUntilFinished(*leased);
  EXPECT_EQ(leased->end_reason(), JogEndReason::kLeaseLapsed);
  // Another lease's jog never starts.
  controller_->SetLeaseDeadline(0);
  auto other = NewJog(1.0, 0.0);  // generation 0, live one is 5
  ASSERT_TRUE(controller_->SubmitJog(other).ok());
  Cycle();
  EXPECT_TRUE(other->finished());
  EXPECT_FALSE(other->started());
  EXPECT_EQ(other->end_reason(), JogEndReason::kLeaseLapsed);
  // A fault ends it at once.
  controller_->SetLeaseGeneration(0);
  auto faulted = NewJog(1.0, 0.0);
  ASSERT_TRUE(controller_->SubmitJog(faulted).ok());
  Cycle(20);
  ASSERT_TRUE(faulted->started());
  sim_->InjectFault(SimFault::kDriveTheta1);
  Cycle();
  EXPECT_TRUE(faulted->finished());
  EXPECT_EQ(faulted->end_reason(), JogEndReason::kFault);
  EXPECT_EQ(State(), ControllerState::kFault);
}

TEST_F(ControllerJogTest, AJogHeldAtAJointLimitIsReported) {
  EnableNow();
  auto jog = NewJog(1.0, 0.0);
  ASSERT_TRUE(controller_->SubmitJog(jog).ok());
  bool held = false;
  for (int i = 0; i < 8000 && !held; ++i) {
    jog->Command(1.0, 0.0, clock_.NowNs());
    Cycle();
    held = controller_->Snapshot().jog_hold[0] != '\0';
  }
  ASSERT_TRUE(held);
  EXPECT_EQ(jog->hold_count(), 1);
  EXPECT_STRNE(jog->last_hold(), "");
  EXPECT_EQ(controller_->Snapshot().active_jog_id, jog->id());
  EXPECT_TRUE(
      CheckJointLimits(PaperGeometry(), controller_->Snapshot().commanded)
          .ok());
  jog->End();
  RunUntilFinished(*jog);
}

}  // namespace
}  // namespace d2delta::core
