// RPC benchmarks, baselines in the same run (ratios by scripts/bench.sh):
//  - BM_EmptyRpc: a minimal callback-API unary call (health Check answered
//    by a trivial service) on the same server and channel as BM_IkRpc;
//  - BM_InProcessBatchIk: the core's batch IK on the same points as the
//    batch and stream calls.
// The server runs in this process on a loopback port; clients use real
// channels. Memory is measured separately (bench/rpc_memory.cc).

#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <random>
#include <vector>

#include "d2delta/client/client.h"
#include "d2delta/core/batch_kinematics.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/server/server.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace d2delta {
namespace {

constexpr int kBatch = 10000;

// The empty-RPC baseline: answers SERVING, nothing else.
class TrivialHealth final : public grpc::health::v1::Health::CallbackService {
  grpc::ServerUnaryReactor* Check(
      grpc::CallbackServerContext* ctx,
      const grpc::health::v1::HealthCheckRequest* /*request*/,
      grpc::health::v1::HealthCheckResponse* response) override {
    response->set_status(grpc::health::v1::HealthCheckResponse::SERVING);
    auto* reactor = ctx->DefaultReactor();
    reactor->Finish(grpc::Status::OK);
    return reactor;
  }
};

struct Fixture {
  TrivialHealth health;
  server::Logger log{server::LogLevel::kError};
  std::unique_ptr<server::Server> server;
  std::unique_ptr<client::Client> client;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_stub;
  std::vector<core::ToolPoint> points;
  v1::BatchInverseKinematicsRequest batch;

  Fixture() {
    server::ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir = "/tmp/d2delta-bench-state";
    server::ServerHooks hooks;
    hooks.default_health_service = false;
    hooks.extra_services.push_back(&health);
    server = server::Server::Start(settings, &log, hooks).value();
    client::ClientOptions options;
    options.target = server->address();
    client = std::make_unique<client::Client>(options);
    health_stub = grpc::health::v1::Health::NewStub(client->channel());
    const core::RobotGeometry g = core::RobotGeometry::Default();
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u1(-1.5, 0.7), u4(-0.7, 1.5);
    for (int i = 0; i < kBatch; ++i) {
      const core::ToolPoint o =
          core::ForwardKinematics(g, {u1(rng), u4(rng)}).value().tool;
      points.push_back(o);
      batch.add_x_mm(o.x_mm);
      batch.add_y_mm(o.y_mm);
    }
  }
};

Fixture& F() {
  static Fixture* f = new Fixture;
  return *f;
}

void BM_EmptyRpc(benchmark::State& state) {
  Fixture& f = F();
  grpc::health::v1::HealthCheckRequest request;
  for (auto _ : state) {
    grpc::ClientContext ctx;
    // The same deadline as the client library sets on every call.
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(10));
    grpc::health::v1::HealthCheckResponse response;
    benchmark::DoNotOptimize(f.health_stub->Check(&ctx, request, &response));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EmptyRpc)->UseRealTime();

void BM_IkRpc(benchmark::State& state) {
  Fixture& f = F();
  size_t i = 0;
  for (auto _ : state) {
    const core::ToolPoint& o = f.points[i++ % f.points.size()];
    benchmark::DoNotOptimize(f.client->Ik(o.x_mm, o.y_mm));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IkRpc)->UseRealTime();

void BM_BatchIkRpc(benchmark::State& state) {
  Fixture& f = F();
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.client->BatchInverseKinematics(f.batch));
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_BatchIkRpc)->UseRealTime();

// Chunks of kBatch points on one stream, pipelined: the next chunk is written
// before the previous answer is read, as a throughput client would.
void BM_StreamIkRpc(benchmark::State& state) {
  Fixture& f = F();
  v1::StreamInverseKinematicsRequest chunk;
  *chunk.mutable_x_mm() = f.batch.x_mm();
  *chunk.mutable_y_mm() = f.batch.y_mm();
  grpc::ClientContext ctx;
  auto stream = f.client->kinematics_stub().StreamInverseKinematics(&ctx);
  v1::StreamInverseKinematicsResponse response;
  stream->Write(chunk);
  for (auto _ : state) {
    stream->Write(chunk);
    stream->Read(&response);
  }
  stream->WritesDone();
  while (stream->Read(&response)) {
  }
  (void)stream->Finish();
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_StreamIkRpc)->UseRealTime();

void BM_InProcessBatchIk(benchmark::State& state) {
  Fixture& f = F();
  const core::RobotGeometry g = core::RobotGeometry::Default();
  std::vector<core::JointAngles> joints(kBatch);
  std::vector<core::BatchStatus> status(kBatch);
  for (auto _ : state) {
    benchmark::DoNotOptimize(core::InverseKinematicsBatch(
        g, f.points, absl::MakeSpan(joints), absl::MakeSpan(status)));
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_InProcessBatchIk)->UseRealTime();

}  // namespace
}  // namespace d2delta

BENCHMARK_MAIN();
