// Calls that wait for the control loop never hold the RPC threads: a real
// server on a simulated robot whose loop the test holds (held_backend.h),
// so that no hand-over can complete while the test looks. Truth: which
// calls complete (counted; the timeouts are hang guards only) and the
// controller's cycle counter, never elapsed time.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "d2delta/core/kinematics.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"
#include "tests/runtime/held_backend.h"

namespace d2delta::server {
namespace {

using v1::MotionService;

// Each call waits at most this long: a hang guard, far above any answer.
constexpr auto kHangGuard = std::chrono::seconds(20);
// In flight at once while the loop is held (gRPC has two callback threads
// on a two-core machine).
constexpr int kMovers = 64;
constexpr int kEnablers = 8;

// Counts the answers of asynchronous calls by code.
class Answers {
 public:
  void Add(const grpc::Status& s) {
    std::lock_guard<std::mutex> lock(mu_);
    ++codes_[s.error_code()];
    ++count_;
    cv_.notify_all();
  }
  bool AwaitCount(int n) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, kHangGuard + std::chrono::seconds(10),
                        [&] { return count_ >= n; });
  }
  int count() {
    std::lock_guard<std::mutex> lock(mu_);
    return count_;
  }
  int code(grpc::StatusCode c) {
    std::lock_guard<std::mutex> lock(mu_);
    return codes_[c];
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::map<grpc::StatusCode, int> codes_;
  int count_ = 0;
};

class HandOverTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir =
        (std::filesystem::temp_directory_path() /
         ("d2delta-hand-over-test-" + std::to_string(::getpid())))
            .string();
    settings.backend = "held-sim";
    settings.rest_position =
        core::InverseKinematics(settings.geometry, {0, -150}).value();
    ServerHooks hooks;
    hooks.more_backends = testing::RegisterHeldSim(&gate_);
    server_ = Server::Start(settings, &log_, hooks).value();
    channel_ = grpc::CreateChannel(server_->address(),
                                   grpc::InsecureChannelCredentials());
    stub_ = MotionService::NewStub(channel_);
    kinematics_ = v1::KinematicsService::NewStub(channel_);
    v1::AcquireLeaseRequest req;
    req.set_holder("test");
    req.mutable_ttl()->set_seconds(60);
    v1::AcquireLeaseResponse resp;
    grpc::ClientContext ctx;
    ASSERT_TRUE(stub_->AcquireLease(&ctx, req, &resp).ok());
    lease_ = resp.lease().lease_id();
  }
  void TearDown() override {
    gate_.Release();
    server_.reset();
  }

  static void Guard(grpc::ClientContext* ctx) {
    ctx->set_deadline(std::chrono::system_clock::now() + kHangGuard);
  }

  grpc::Status Enable() {
    v1::EnableRequest req;
    req.set_lease_id(lease_);
    v1::EnableResponse resp;
    grpc::ClientContext ctx;
    Guard(&ctx);
    return stub_->Enable(&ctx, req, &resp);
  }

  // A slow line from where the tool is: it runs for seconds.
  grpc::Status SlowLine(double x_mm, bool preempt, v1::MoveLinearResponse* r) {
    v1::MoveLinearRequest req;
    req.set_lease_id(lease_);
    req.mutable_move()->mutable_target()->set_x_mm(x_mm);
    req.mutable_move()->mutable_target()->set_y_mm(-150);
    req.mutable_limits()->set_tool_speed_mm_per_s(10);
    req.set_preempt(preempt);
    grpc::ClientContext ctx;
    Guard(&ctx);
    return stub_->MoveLinear(&ctx, req, r);
  }

  // Calls in flight, with what they point to.
  struct InFlight {
    std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
    std::vector<std::unique_ptr<v1::MoveLinearRequest>> moves;
    std::vector<std::unique_ptr<v1::MoveLinearResponse>> move_responses;
    std::vector<std::unique_ptr<v1::EnableRequest>> enables;
    std::vector<std::unique_ptr<v1::EnableResponse>> enable_responses;
  };
  // Sends `n` preempting lines without waiting; each answer is counted.
  void FireMoves(int n, InFlight* f, Answers* answers) {
    for (int i = 0; i < n; ++i) {
      f->contexts.push_back(std::make_unique<grpc::ClientContext>());
      Guard(f->contexts.back().get());
      auto req = std::make_unique<v1::MoveLinearRequest>();
      req->set_lease_id(lease_);
      req->mutable_move()->mutable_target()->set_x_mm(i % 2 == 0 ? 20 : -20);
      req->mutable_move()->mutable_target()->set_y_mm(-150);
      req->set_preempt(true);
      f->move_responses.push_back(std::make_unique<v1::MoveLinearResponse>());
      stub_->async()->MoveLinear(
          f->contexts.back().get(), req.get(), f->move_responses.back().get(),
          [answers](grpc::Status s) { answers->Add(s); });
      f->moves.push_back(std::move(req));
    }
  }
  // Sends `n` Enables without waiting; each answer is counted.
  void FireEnables(int n, InFlight* f, Answers* answers) {
    for (int i = 0; i < n; ++i) {
      f->contexts.push_back(std::make_unique<grpc::ClientContext>());
      Guard(f->contexts.back().get());
      auto req = std::make_unique<v1::EnableRequest>();
      req->set_lease_id(lease_);
      f->enable_responses.push_back(std::make_unique<v1::EnableResponse>());
      stub_->async()->Enable(f->contexts.back().get(), req.get(),
                             f->enable_responses.back().get(),
                             [answers](grpc::Status s) { answers->Add(s); });
      f->enables.push_back(std::move(req));
    }
  }

  // 20 FK calls, one after the other: how many completed OK.
  int ForwardKinematicsCalls() {
    int ok = 0;
    for (int i = 0; i < 20; ++i) {
      v1::ForwardKinematicsRequest req;
      req.mutable_joints()->set_theta1_rad(0.2);
      req.mutable_joints()->set_theta4_rad(-0.1);
      v1::ForwardKinematicsResponse resp;
      grpc::ClientContext ctx;
      Guard(&ctx);
      if (kinematics_->ForwardKinematics(&ctx, req, &resp).ok()) ++ok;
    }
    return ok;
  }

  // A Stop: OK, and taken by the cycle that was running when it was sent
  // (the loop is held) or within 2 more.
  void ExpectStopGetsThrough() {
    const uint64_t cycle_at_send =
        server_->motion().controller().started_cycle();
    v1::StopRequest req;
    v1::StopResponse resp;
    grpc::ClientContext ctx;
    Guard(&ctx);
    const grpc::Status s = stub_->Stop(&ctx, req, &resp);
    ASSERT_TRUE(s.ok()) << s.error_message();
    EXPECT_LE(resp.request_cycle(), cycle_at_send + 2);
  }

  testing::LoopGate gate_;
  Logger log_{LogLevel::kWarning};
  std::unique_ptr<Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<MotionService::Stub> stub_;
  std::unique_ptr<v1::KinematicsService::Stub> kinematics_;
  std::string lease_;
};

TEST_F(HandOverTest, PreemptingMovesWaitingForAHeldLoopLeaveFkAndStopFree) {
  ASSERT_TRUE(Enable().ok());
  v1::MoveLinearResponse first;
  ASSERT_TRUE(SlowLine(40, false, &first).ok());
  gate_.Hold();
  ASSERT_TRUE(gate_.AwaitLoopHeld());
  // The robot is moving and cannot stop: each preempting start waits for a
  // rest that does not come (before issue 16, each held one of gRPC's two
  // callback threads for up to 10 s, and FK and Stop waited behind them).
  Answers answers;
  InFlight flight;
  FireMoves(kMovers, &flight, &answers);
  FireEnables(kEnablers, &flight, &answers);
  EXPECT_EQ(ForwardKinematicsCalls(), 20);
  // The last preempting start wins; each earlier one is answered ABORTED
  // when the next arrives; Enable on a moving robot is OK at once. All of
  // that while the loop is held.
  ASSERT_TRUE(answers.AwaitCount(kMovers - 1 + kEnablers));
  EXPECT_EQ(answers.code(grpc::StatusCode::ABORTED), kMovers - 1);
  EXPECT_EQ(answers.code(grpc::StatusCode::OK), kEnablers);
  // The Stop gets through, and ends the last start's wait (ABORTED), still
  // with the loop held.
  ExpectStopGetsThrough();
  ASSERT_TRUE(answers.AwaitCount(kMovers + kEnablers));
  EXPECT_EQ(answers.code(grpc::StatusCode::ABORTED), kMovers);
  gate_.Release();
  // No start got as far as making a motion: the first is the last one.
  EXPECT_TRUE(server_->motion().Find(first.motion().motion_id()).has_value());
  EXPECT_FALSE(
      server_->motion().Find(first.motion().motion_id() + 1).has_value());
}

TEST_F(HandOverTest, EnablesWaitingForAHeldLoopLeaveFkAndStopFree) {
  gate_.Hold();
  ASSERT_TRUE(gate_.AwaitLoopHeld());
  // Disabled: each move is refused at once, held loop or not.
  Answers refused;
  InFlight flight;
  FireMoves(kMovers, &flight, &refused);
  ASSERT_TRUE(refused.AwaitCount(kMovers));
  EXPECT_EQ(refused.code(grpc::StatusCode::FAILED_PRECONDITION), kMovers);
  // Each of 64 Enables waits for an IDLE that cannot come while the loop is
  // held (before issue 16, each held an RPC thread for up to 0.5 s: two
  // such calls stalled every other RPC on a 2-core machine).
  constexpr int kHeldEnables = 64;
  Answers enables;
  FireEnables(kHeldEnables, &flight, &enables);
  EXPECT_EQ(ForwardKinematicsCalls(), 20);
  // How many still waited when the Stop was sent depends on the machine
  // (each gives up after 0.5 s of the runtime's clock): reported.
  RecordProperty("enables_waiting_at_stop", kHeldEnables - enables.count());
  ExpectStopGetsThrough();
  gate_.Release();
  // Each Enable is answered: OK once the loop took the request, UNAVAILABLE
  // if 0.5 s passed first (how many of each depends on the machine).
  ASSERT_TRUE(enables.AwaitCount(kHeldEnables));
  EXPECT_EQ(enables.code(grpc::StatusCode::OK) +
                enables.code(grpc::StatusCode::UNAVAILABLE),
            kHeldEnables);
}

}  // namespace
}  // namespace d2delta::server
