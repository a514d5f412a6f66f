// FK and Stop latency while calls that wait for the control loop pile up
// (issue 16): the same unary calls on an idle server (the baselines) and
// while 24 client threads keep preempting moves in flight and 8 keep
// Enables in flight, all on the same server and channel. Ratios (loaded /
// idle) by scripts/bench.sh; docs/dev/performance.md has the figures. Before
// the hand-overs, 16 such movers made FK calls time out at 5 s.

#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "d2delta/core/kinematics.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"

namespace d2delta {
namespace {

constexpr int kMovers = 24;
constexpr int kEnablers = 8;

void Deadline(grpc::ClientContext* ctx) {
  ctx->set_deadline(std::chrono::system_clock::now() +
                    std::chrono::seconds(10));
}

struct Fixture {
  server::Logger log{server::LogLevel::kError};
  std::unique_ptr<server::Server> server;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::KinematicsService::Stub> kinematics;
  std::unique_ptr<v1::MotionService::Stub> motion;
  std::string lease;
  std::atomic<bool> loading{false};
  std::atomic<bool> quit{false};
  std::vector<std::thread> load;

  Fixture() {
    server::ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir = "/tmp/d2delta-bench-hand-over-state";
    settings.rest_position =
        core::InverseKinematics(settings.geometry, {0, -150}).value();
    server = server::Server::Start(settings, &log).value();
    channel = grpc::CreateChannel(server->address(),
                                  grpc::InsecureChannelCredentials());
    kinematics = v1::KinematicsService::NewStub(channel);
    motion = v1::MotionService::NewStub(channel);
    v1::AcquireLeaseRequest req;
    req.set_holder("bench");
    req.mutable_ttl()->set_seconds(60);
    v1::AcquireLeaseResponse resp;
    grpc::ClientContext ctx;
    Deadline(&ctx);
    (void)motion->AcquireLease(&ctx, req, &resp);
    lease = resp.lease().lease_id();
    for (int i = 0; i < kMovers + kEnablers; ++i) {
      load.emplace_back([this, i] { Load(i); });
    }
  }

  // One load thread: preempting lines back and forth, or Enables; idle
  // while `loading` is off.
  void Load(int i) {
    while (!quit.load()) {
      if (!loading.load()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        continue;
      }
      grpc::ClientContext ctx;
      Deadline(&ctx);
      if (i < kMovers) {
        v1::MoveLinearRequest req;
        req.set_lease_id(lease);
        req.mutable_move()->mutable_target()->set_x_mm(i % 2 ? 20 : -20);
        req.mutable_move()->mutable_target()->set_y_mm(-150);
        req.set_preempt(true);
        v1::MoveLinearResponse resp;
        (void)motion->MoveLinear(&ctx, req, &resp);
      } else {
        v1::EnableRequest req;
        req.set_lease_id(lease);
        v1::EnableResponse resp;
        (void)motion->Enable(&ctx, req, &resp);
      }
    }
  }
};

Fixture& F() {
  static Fixture* f = new Fixture;
  return *f;
}

void Fk(Fixture& f) {
  v1::ForwardKinematicsRequest req;
  req.mutable_joints()->set_theta1_rad(0.2);
  req.mutable_joints()->set_theta4_rad(-0.1);
  v1::ForwardKinematicsResponse resp;
  grpc::ClientContext ctx;
  Deadline(&ctx);
  benchmark::DoNotOptimize(f.kinematics->ForwardKinematics(&ctx, req, &resp));
}

void Stop(Fixture& f) {
  v1::StopRequest req;
  v1::StopResponse resp;
  grpc::ClientContext ctx;
  Deadline(&ctx);
  benchmark::DoNotOptimize(f.motion->Stop(&ctx, req, &resp));
}

template <void (*Call)(Fixture&)>
void Run(benchmark::State& state, bool loaded) {
  Fixture& f = F();
  f.loading.store(loaded);
  if (loaded) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (auto _ : state) Call(f);
  f.loading.store(false);
  state.SetItemsProcessed(state.iterations());
}

void BM_FkRpcIdle(benchmark::State& s) { Run<Fk>(s, false); }
void BM_FkRpcUnderHandOvers(benchmark::State& s) { Run<Fk>(s, true); }
void BM_StopRpcIdle(benchmark::State& s) { Run<Stop>(s, false); }
void BM_StopRpcUnderHandOvers(benchmark::State& s) { Run<Stop>(s, true); }
BENCHMARK(BM_FkRpcIdle)->UseRealTime();
BENCHMARK(BM_FkRpcUnderHandOvers)->UseRealTime();
BENCHMARK(BM_StopRpcIdle)->UseRealTime();
BENCHMARK(BM_StopRpcUnderHandOvers)->UseRealTime();

}  // namespace
}  // namespace d2delta

BENCHMARK_MAIN();
