// MotionRuntime's hand-overs, without gRPC: a runtime on a simulated robot
// whose loop the test holds (held_backend.h), so that what waits for the
// loop is seen waiting. Truth: the documented answers (codes), which
// motions exist, and the loop's state; the waits are hang guards only.

#include "d2delta/runtime/motion_runtime.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "absl/status/status.h"
#include "absl/strings/cord.h"
#include "absl/strings/str_cat.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "tests/runtime/held_backend.h"

namespace d2delta::runtime {
namespace {

constexpr auto kHangGuard = std::chrono::seconds(30);

// One call's answer, awaited.
// A copy of `s` that shares no representation with it. The answering
// thread drops its copy after the callback returns, maybe after the test
// has read and dropped ours; absl's reference counts live in a library
// ThreadSanitizer does not see, so a shared representation freed there
// looks like a race with our earlier reads (it failed once in CI).
inline absl::Status Unshared(const absl::Status& s) {
  absl::Status out(s.code(), std::string(s.message()));
  s.ForEachPayload([&](absl::string_view url, const absl::Cord& payload) {
    out.SetPayload(url, absl::Cord(std::string(payload)));
  });
  return out;
}

template <typename T>
class Awaited {
 public:
  Answer<T> Callback() {
    return [this](absl::StatusOr<T> r) {
      std::lock_guard<std::mutex> lock(mu_);
      result_ = r.ok() ? std::move(r) : absl::StatusOr<T>(Unshared(r.status()));
      cv_.notify_all();
    };
  }
  StatusAnswer StatusCallback() {
    return [this](absl::Status s) {
      std::lock_guard<std::mutex> lock(mu_);
      result_ =
          s.ok() ? absl::StatusOr<T>(T{}) : absl::StatusOr<T>(Unshared(s));
      cv_.notify_all();
    };
  }
  bool answered() {
    std::lock_guard<std::mutex> lock(mu_);
    return result_.has_value();
  }
  absl::StatusOr<T> Get() {
    std::unique_lock<std::mutex> lock(mu_);
    if (!cv_.wait_for(lock, kHangGuard, [this] { return result_.has_value(); }))
      return absl::InternalError("no answer (hang guard)");
    return *result_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<absl::StatusOr<T>> result_;
};

// Polls `done` every millisecond until it holds (a hang guard: false only
// after 30 s).
template <typename F>
bool AwaitCondition(F done) {
  const auto give_up = std::chrono::steady_clock::now() + kHangGuard;
  while (std::chrono::steady_clock::now() < give_up) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return done();
}

// For StatusAnswer: T is a placeholder.
using AwaitedStatus = Awaited<bool>;

class MotionRuntimeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerSettings settings;
    settings.backend = "held-sim";
    settings.rest_position =
        core::InverseKinematics(settings.geometry, {0, -150}).value();
    geometry_ = std::make_shared<const core::RobotGeometry>(settings.geometry);
    limits_ = settings.motion.limits;
    runtime_ =
        MotionRuntime::Create(settings, &log_, testing::RegisterHeldSim(&gate_))
            .value();
    lease_ =
        runtime_->leases().Acquire("test", 60'000'000'000).value().lease_id;
  }
  void TearDown() override {
    gate_.Release();
    runtime_.reset();
  }

  void EnableNow() {
    AwaitedStatus enabled;
    runtime_->Enable(nullptr, enabled.StatusCallback());
    ASSERT_TRUE(enabled.Get().ok()) << enabled.Get().status();
  }

  StartRequest Line(double x_mm, bool preempt, double speed_mm_per_s = 10) {
    StartRequest r;
    r.spec.kind = MoveSpec::Kind::kLinear;
    r.spec.tool_target = {x_mm, -150};
    r.limits = limits_;
    r.limits.tool_speed_mm_per_s = speed_mm_per_s;
    r.geometry = geometry_;
    r.preempt = preempt;
    r.lease_id = lease_;
    return r;
  }

  // Starts a slow line and returns its motion once the loop has taken it.
  MotionEntry Started(double x_mm) {
    Awaited<MotionEntry> started;
    runtime_->StartMotion(Line(x_mm, false), nullptr, started.Callback());
    absl::StatusOr<MotionEntry> e = started.Get();
    EXPECT_TRUE(e.ok()) << e.status();
    return e.value_or(MotionEntry{});
  }

  // Starts a preempting line and returns once it waits for the robot to
  // stop (its stop request has advanced the stop epoch).
  void StartWaiting(StartRequest r, std::shared_ptr<HandOver> handover,
                    Awaited<MotionEntry>* answer) {
    const uint64_t epoch = runtime_->controller().stop_epoch();
    runtime_->StartMotion(std::move(r), std::move(handover),
                          answer->Callback());
    ASSERT_TRUE(AwaitCondition(
        [&] { return runtime_->controller().stop_epoch() > epoch; }));
  }

  // Enables and returns once the request has reached the drives (the loop
  // has yet to see it).
  void EnableWaiting(AwaitedStatus* answer) {
    const int before = gate_.enable_calls();
    runtime_->Enable(nullptr, answer->StatusCallback());
    ASSERT_TRUE(AwaitCondition([&] { return gate_.enable_calls() > before; }));
  }

  void HoldLoop() {
    gate_.Hold();
    ASSERT_TRUE(gate_.AwaitLoopHeld());
  }

  testing::LoopGate gate_;
  Logger log_{LogLevel::kWarning};
  std::shared_ptr<const core::RobotGeometry> geometry_;
  core::MotionLimits limits_;
  std::unique_ptr<MotionRuntime> runtime_;
  std::string lease_;
};

TEST_F(MotionRuntimeTest, APreemptingStartWaitsForRestAndThenRuns) {
  EnableNow();
  const MotionEntry first = Started(40);
  HoldLoop();
  Awaited<MotionEntry> second;
  StartWaiting(Line(-20, true), nullptr, &second);
  // Held: the first cannot brake, so the second waits (and StartMotion has
  // long returned).
  EXPECT_EQ(runtime_->pending_hand_overs(), 1u);
  EXPECT_FALSE(second.answered());
  gate_.Release();
  absl::StatusOr<MotionEntry> e = second.Get();
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->motion->id(), first.motion->id() + 1);
  EXPECT_EQ(first.motion->outcome(), core::MotionOutcome::kPreempted);
}

TEST_F(MotionRuntimeTest, TheLastOfConcurrentPreemptingStartsWins) {
  EnableNow();
  const MotionEntry first = Started(40);
  HoldLoop();
  Awaited<MotionEntry> a, b, c;
  runtime_->StartMotion(Line(-20, true), nullptr, a.Callback());
  runtime_->StartMotion(Line(20, true), nullptr, b.Callback());
  runtime_->StartMotion(Line(-30, true), nullptr, c.Callback());
  // The earlier ones are answered while the loop is still held.
  EXPECT_EQ(a.Get().status().code(), absl::StatusCode::kAborted);
  EXPECT_EQ(b.Get().status().code(), absl::StatusCode::kAborted);
  EXPECT_FALSE(c.answered());
  gate_.Release();
  absl::StatusOr<MotionEntry> won = c.Get();
  ASSERT_TRUE(won.ok()) << won.status();
  EXPECT_EQ(won->motion->id(), first.motion->id() + 1);  // a, b made none
  const core::ToolPath& path = *won->motion->trajectory().tool_path();
  EXPECT_NEAR(path.At(path.length_mm()).position.x_mm, -30, 1e-9);
}

TEST_F(MotionRuntimeTest, WhileAPreemptingStartWaitsOtherStartsAreRefused) {
  EnableNow();
  Started(40);
  HoldLoop();
  Awaited<MotionEntry> preempting, plain;
  Awaited<std::shared_ptr<core::JogSession>> jog;
  runtime_->StartMotion(Line(-20, true), nullptr, preempting.Callback());
  runtime_->StartMotion(Line(20, false), nullptr, plain.Callback());
  JogRequest j;
  j.geometry = geometry_;
  j.lease_id = lease_;
  j.fraction1 = 0.5;
  runtime_->StartJog(j, nullptr, jog.Callback());
  EXPECT_EQ(plain.Get().status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(jog.Get().status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(util::ErrorReason(plain.Get().status()), "MOTION_RUNNING");
  EXPECT_EQ(util::ErrorReason(jog.Get().status()), "MOTION_RUNNING");
  gate_.Release();
  EXPECT_TRUE(preempting.Get().ok());
}

TEST_F(MotionRuntimeTest, AStartHandedOverButNotTakenKeepsTheNextOneOut) {
  EnableNow();
  HoldLoop();
  // IDLE by the snapshot, but the loop has not taken the first yet.
  Awaited<MotionEntry> first, second;
  runtime_->StartMotion(Line(20, false), nullptr, first.Callback());
  runtime_->StartMotion(Line(-20, false), nullptr, second.Callback());
  const absl::Status refused = second.Get().status();
  EXPECT_EQ(refused.code(), absl::StatusCode::kFailedPrecondition) << refused;
  EXPECT_NE(refused.message().find("queued"), std::string::npos) << refused;
  EXPECT_EQ(util::ErrorReason(refused), "MOTION_RUNNING");
  gate_.Release();
  ASSERT_TRUE(first.Get().ok());
  // The motion in the way, by id.
  EXPECT_EQ(util::ErrorMetadata(refused).at("motion_id"),
            absl::StrCat(first.Get()->motion->id()));
}

TEST_F(MotionRuntimeTest, ACancelledWaitIsAnsweredAndStartsNothing) {
  EnableNow();
  const MotionEntry first = Started(40);
  HoldLoop();
  auto handover = std::make_shared<HandOver>();
  Awaited<MotionEntry> waiting;
  StartWaiting(Line(-20, true), handover, &waiting);
  handover->Cancel();
  EXPECT_EQ(waiting.Get().status().code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(util::ErrorReason(waiting.Get().status()), "CALLER_CANCELLED");
  gate_.Release();
  // The preempted motion stays stopped; no other was made.
  ASSERT_TRUE(
      AwaitCondition([&] { return core::IsFinal(first.motion->outcome()); }));
  EXPECT_EQ(first.motion->outcome(), core::MotionOutcome::kPreempted);
  EXPECT_FALSE(runtime_->Find(first.motion->id() + 1).has_value());
}

TEST_F(MotionRuntimeTest, AWaitPastTheCallsDeadlineIsDeadlineExceeded) {
  EnableNow();
  Started(40);
  HoldLoop();
  StartRequest r = Line(-20, true);
  // A deadline the held loop is certain to outlast: the wait ends there.
  r.start_deadline_ns = runtime_->clock().NowNs() + 50'000'000;
  Awaited<MotionEntry> waiting;
  runtime_->StartMotion(r, nullptr, waiting.Callback());
  EXPECT_EQ(waiting.Get().status().code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_EQ(util::ErrorReason(waiting.Get().status()), "DEADLINE_PASSED");
}

TEST_F(MotionRuntimeTest, AStopEndsTheWaitOfAPreemptingStart) {
  EnableNow();
  Started(40);
  HoldLoop();
  Awaited<MotionEntry> waiting;
  StartWaiting(Line(-20, true), nullptr, &waiting);
  runtime_->controller().RequestStop(core::StopCategory::kCategory2);
  EXPECT_EQ(waiting.Get().status().code(), absl::StatusCode::kAborted);
  EXPECT_EQ(util::ErrorReason(waiting.Get().status()), "INTERRUPTED");
}

TEST_F(MotionRuntimeTest, ShutdownAnswersEveryWaitingCall) {
  EnableNow();
  Started(40);
  runtime_->controller().Disable();
  ASSERT_TRUE(AwaitCondition([&] {
    return runtime_->controller().Snapshot().state ==
           core::ControllerState::kDisabled;
  }));
  HoldLoop();
  AwaitedStatus enable;
  EnableWaiting(&enable);
  EXPECT_FALSE(enable.answered());
  runtime_->BeginShutdown();
  EXPECT_EQ(enable.Get().status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(util::ErrorReason(enable.Get().status()), "SHUTTING_DOWN");
  Awaited<MotionEntry> late;
  runtime_->StartMotion(Line(-20, true), nullptr, late.Callback());
  EXPECT_EQ(late.Get().status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(util::ErrorReason(late.Get().status()), "SHUTTING_DOWN");
}

TEST_F(MotionRuntimeTest, EnableAndResetFaultsAnswerOnceTheLoopGetsThere) {
  HoldLoop();
  AwaitedStatus enable;
  EnableWaiting(&enable);
  EXPECT_FALSE(enable.answered());
  gate_.Release();
  EXPECT_TRUE(enable.Get().ok());
  EXPECT_EQ(runtime_->controller().Snapshot().state,
            core::ControllerState::kIdle);
  // Not in FAULT: refused at once, with the state.
  AwaitedStatus reset;
  runtime_->ResetFaults(nullptr, reset.StatusCallback());
  EXPECT_EQ(reset.Get().status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(util::ErrorReason(reset.Get().status()), "NO_FAULT");
  EXPECT_EQ(util::ErrorMetadata(reset.Get().status()).at("state"), "IDLE");
}

// A loop that does not get there in 0.5 s: UNAVAILABLE, with a reason that
// says to retry (the held loop never reaches IDLE meanwhile).
TEST_F(MotionRuntimeTest, AnEnableTheLoopDoesNotTakeInTimeSaysSo) {
  HoldLoop();
  AwaitedStatus enable;
  EnableWaiting(&enable);
  const absl::Status s = enable.Get().status();
  EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable) << s;
  EXPECT_EQ(util::ErrorReason(s), "STATE_CHANGE_TIMEOUT") << s;
  EXPECT_EQ(util::ErrorMetadata(s).at("state"), "DISABLED") << s;
}

// Drives without their reference refuse motion and jogs alike.
TEST_F(MotionRuntimeTest, WithoutAReferenceMotionAndJogsAreRefused) {
  EnableNow();
  gate_.SetReferenced(false);
  ASSERT_TRUE(AwaitCondition(
      [&] { return !runtime_->controller().Snapshot().referenced; }));
  Awaited<MotionEntry> move;
  runtime_->StartMotion(Line(20, false), nullptr, move.Callback());
  EXPECT_EQ(move.Get().status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(util::ErrorReason(move.Get().status()), "NOT_REFERENCED");
  Awaited<std::shared_ptr<core::JogSession>> jog;
  JogRequest j;
  j.geometry = geometry_;
  j.lease_id = lease_;
  j.fraction1 = 0.5;
  runtime_->StartJog(j, nullptr, jog.Callback());
  EXPECT_EQ(util::ErrorReason(jog.Get().status()), "NOT_REFERENCED");
}

}  // namespace
}  // namespace d2delta::runtime
