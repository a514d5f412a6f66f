// d2fuzz: structure-aware fuzzing of every RPC of d2deltad, in-process.
//
//   d2fuzz [--iterations N] [--seed S] [--verbose] [--http]
//
// With --http the same requests go over the server's HTTP listener (the
// Connect protocol, docs/http.md) instead, in every encoding and some
// broken ones (http_fuzz.h); HTTP 500, "internal" or no answer fail.
//
// Starts a server on the simulated backend (loopback, a temporary state
// directory), then calls random methods of every service with random
// requests built from the request descriptors: every field may be set, to
// ordinary values (angles, millimetres near the workspace, real ids: the
// live lease, taught points) or to hostile ones (NaN, infinities, 1e300,
// negative durations, unknown enum numbers, huge repeated fields, long
// strings). Streaming calls get a few messages and are read a little, then
// cancelled. It keeps the robot usable (lease, power, fault reset) so that
// motions really run. A share of the calls (--seeded, default 0.4) are
// instead valid motion requests with a few fields mutated
// (motion_seeds.h), so that many moves get past validation and execute.
//
// Fails (exit 1) when a call ends INTERNAL or UNKNOWN, when the server
// crashes (the process dies with it), or when the simulated drives receive
// a setpoint that is not finite, too fast, or outside the joint limits of
// the geometry in use (the backend's SetpointAuditor counts and rejects those).
// Prints the calls by status code. docs/dev/testing.md has the longer run.

#include <google/protobuf/descriptor.h>
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/message.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "d2delta/core/backend.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/calibration_service.grpc.pb.h"
#include "d2delta/v1/cell_service.grpc.pb.h"
#include "d2delta/v1/debug_service.grpc.pb.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"
#include "d2delta/v1/robot_service.grpc.pb.h"
#include "d2delta/v1/workspace_service.grpc.pb.h"
#include "generator.h"
#include "http_fuzz.h"
#include "motion_seeds.h"

namespace {

using d2delta::fuzz::Generator;
using d2delta::fuzz::Known;
using google::protobuf::Descriptor;
using google::protobuf::Message;
namespace v1 = d2delta::v1;

struct Method {
  std::string path;  // "/d2delta.v1.X/Y"
  const Descriptor* input = nullptr;
  bool client_streaming = false;
  bool server_streaming = false;
};

grpc::ByteBuffer ToBuffer(const Message& m) {
  const std::string bytes = m.SerializeAsString();
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

// One call of any kind through the generic stub (every call type is a
// stream on the wire): writes `requests`, half-closes, reads the response
// (a server stream: at most `max_reads` messages, then cancels).
grpc::Status Call(grpc::GenericStub* stub, const std::string& path,
                  const std::vector<grpc::ByteBuffer>& requests,
                  bool server_streaming, int max_reads) {
  grpc::CompletionQueue cq;
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(1));
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call =
      stub->PrepareCall(&ctx, path, &cq);
  auto wait = [&cq]() {
    void* tag = nullptr;
    bool ok = false;
    cq.Next(&tag, &ok);
    return ok;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  bool ok = wait();
  for (const grpc::ByteBuffer& b : requests) {
    if (!ok) break;
    call->Write(b, reinterpret_cast<void*>(2));
    ok = wait();
  }
  if (ok) {
    call->WritesDone(reinterpret_cast<void*>(3));
    ok = wait();
  }
  int reads = 0;
  grpc::ByteBuffer response;
  while (ok) {
    call->Read(&response, reinterpret_cast<void*>(4));
    if (!wait()) break;
    if (server_streaming && ++reads >= max_reads) {
      ctx.TryCancel();
      break;
    }
  }
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  wait();
  cq.Shutdown();
  void* tag = nullptr;
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

std::vector<Method> AllMethods() {
  const Descriptor* files[] = {v1::GetRobotInfoRequest::descriptor(),
                               v1::ForwardKinematicsRequest::descriptor(),
                               v1::CheckReachabilityRequest::descriptor(),
                               v1::MoveLinearRequest::descriptor(),
                               v1::CreateCalibrationJobRequest::descriptor(),
                               v1::CreateTaughtPointRequest::descriptor()};
  std::vector<Method> out;
  for (const Descriptor* d : files) {
    const google::protobuf::FileDescriptor* file = d->file();
    for (int s = 0; s < file->service_count(); ++s) {
      const google::protobuf::ServiceDescriptor* service = file->service(s);
      for (int i = 0; i < service->method_count(); ++i) {
        const google::protobuf::MethodDescriptor* m = service->method(i);
        out.push_back({absl::StrCat("/", service->full_name(), "/", m->name()),
                       m->input_type(), m->client_streaming(),
                       m->server_streaming()});
      }
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "d2fuzz: random requests to every RPC of an in-process d2deltad"};
  int iterations = 2000;
  uint64_t seed = 1;
  bool verbose = false;
  app.add_option("--iterations", iterations, "calls to make");
  app.add_option("--seed", seed, "random seed (a run is reproducible)");
  app.add_flag("--verbose", verbose, "print every failing call's request");
  bool by_method_report = false;
  std::string show_code;
  app.add_option("--show", show_code,
                 "print the message of every call ending with this code "
                 "(e.g. FAILED_PRECONDITION)");
  app.add_flag("--by-method", by_method_report, "print the codes per method");
  double seeded = 0.4;
  app.add_option("--seeded", seeded,
                 "share of calls that are mutated valid motion requests")
      ->check(CLI::Range(0.0, 1.0));
  bool over_http = false;
  app.add_flag("--http", over_http,
               "send the requests over HTTP (Connect) instead of gRPC");
  CLI11_PARSE(app, argc, argv);

  namespace server = d2delta::server;
  const std::string state_dir = (std::filesystem::temp_directory_path() /
                                 absl::StrCat("d2fuzz-", seed, "-", ::getpid()))
                                    .string();
  server::ConfigOverrides overrides;
  overrides.listen_address = "127.0.0.1:0";
  overrides.state_dir = state_dir;
  overrides.log_level = "error";
  if (over_http) overrides.http_listen_address = "127.0.0.1:0";
  absl::StatusOr<d2delta::config::v1::ServerConfig> config =
      server::ParseConfigYaml("", "(fuzz)");
  absl::StatusOr<server::ServerSettings> settings =
      server::ResolveSettings(*config, overrides, "(fuzz)");
  if (!settings.ok()) {
    std::fprintf(stderr, "d2fuzz: %s\n", settings.status().ToString().c_str());
    return 2;
  }
  server::Logger log(server::LogLevel::kError);
  absl::StatusOr<std::unique_ptr<server::Server>> srv =
      server::Server::Start(*settings, &log);
  if (!srv.ok()) {
    std::fprintf(stderr, "d2fuzz: %s\n", srv.status().ToString().c_str());
    return 2;
  }
  d2delta::core::SetpointAuditor* audit = (*srv)->motion().setpoint_auditor();
  if (audit == nullptr) {
    std::fprintf(stderr, "d2fuzz: backend \"%s\" audits no setpoints\n",
                 (*srv)->motion().backend_name().c_str());
    return 2;
  }
  auto channel = grpc::CreateChannel((*srv)->address(),
                                     grpc::InsecureChannelCredentials());
  grpc::GenericStub stub(channel);
  std::unique_ptr<d2delta::fuzz::HttpFuzzClient> http;
  if (over_http) {
    std::string url = (*srv)->http_url();  // "http://host:port/"
    url = url.substr(7, url.size() - 8);
    http = std::make_unique<d2delta::fuzz::HttpFuzzClient>(url);
  }
  auto motion = v1::MotionService::NewStub(channel);
  auto robot = v1::RobotService::NewStub(channel);
  auto debug = v1::DebugService::NewStub(channel);
  auto kinematics = v1::KinematicsService::NewStub(channel);
  const d2delta::fuzz::InverseKinematicsFn ik =
      [&](const v1::ToolPoint& p) -> std::optional<v1::JointAngles> {
    grpc::ClientContext c;
    v1::InverseKinematicsRequest request;
    *request.mutable_tool() = p;
    v1::InverseKinematicsResponse response;
    if (!kinematics->InverseKinematics(&c, request, &response).ok() ||
        response.solutions_size() == 0) {
      return std::nullopt;
    }
    return response.solutions(0).joints();
  };

  Known known;
  double limits_key = std::numeric_limits<double>::quiet_NaN();
  // Keeps the robot usable: a live lease, powered, no latched fault, and
  // the drives' position check on the limits of the geometry in use.
  auto keep_usable = [&]() {
    grpc::ClientContext c1;
    v1::GetRobotInfoResponse info;
    if (robot->GetRobotInfo(&c1, v1::GetRobotInfoRequest(), &info).ok()) {
      const v1::JointLimits& l = info.geometry().limits();
      const double key = l.theta1_min_rad() + 3 * l.theta1_max_rad() +
                         5 * l.theta4_min_rad() + 7 * l.theta4_max_rad();
      if (!(key == limits_key)) {
        limits_key = key;
        audit->SetPositionLimits({l.theta1_min_rad(), l.theta1_max_rad(),
                                  l.theta4_min_rad(), l.theta4_max_rad()});
      }
    }
    grpc::ClientContext c2;
    v1::RenewLeaseRequest renew;
    renew.set_lease_id(known.lease_id);
    v1::RenewLeaseResponse renewed;
    if (known.lease_id.empty() ||
        !motion->RenewLease(&c2, renew, &renewed).ok()) {
      grpc::ClientContext c3;
      v1::AcquireLeaseRequest acquire;
      acquire.set_holder("d2fuzz");
      acquire.mutable_ttl()->set_seconds(30);
      v1::AcquireLeaseResponse lease;
      if (motion->AcquireLease(&c3, acquire, &lease).ok()) {
        known.lease_id = lease.lease().lease_id();
      }
    }
    for (const v1::SimulatedFault f :
         {v1::SIMULATED_FAULT_DRIVE_THETA1, v1::SIMULATED_FAULT_DRIVE_THETA4,
          v1::SIMULATED_FAULT_ENCODER_DROPOUT, v1::SIMULATED_FAULT_COMM_TIMEOUT,
          v1::SIMULATED_FAULT_EMERGENCY_STOP}) {
      grpc::ClientContext c;
      v1::InjectFaultRequest clear;
      clear.set_fault(f);
      clear.set_clear(true);
      v1::InjectFaultResponse r;
      (void)debug->InjectFault(&c, clear, &r);
    }
    grpc::ClientContext c4;
    v1::ResetFaultsRequest reset;
    reset.set_lease_id(known.lease_id);
    v1::ResetFaultsResponse reset_r;
    (void)motion->ResetFaults(&c4, reset, &reset_r);
    grpc::ClientContext c5;
    v1::EnableRequest enable;
    enable.set_lease_id(known.lease_id);
    v1::EnableResponse enabled;
    (void)motion->Enable(&c5, enable, &enabled);
    grpc::ClientContext c6;
    v1::SetSpeedOverrideRequest full;
    full.set_speed_override_percent(100);
    v1::SetSpeedOverrideResponse o;
    (void)motion->SetSpeedOverride(&c6, full, &o);
  };
  keep_usable();

  const std::vector<Method> methods = AllMethods();
  std::vector<const Method*> seeded_methods;
  for (const std::string& path : d2delta::fuzz::SeededMethods()) {
    for (const Method& m : methods) {
      if (m.path == path) seeded_methods.push_back(&m);
    }
  }
  int moves_started = 0;
  Generator gen(seed);
  google::protobuf::DynamicMessageFactory factory;
  std::map<std::string, int> by_code;
  std::map<std::string, std::map<std::string, int>> by_method;
  int failures = 0;
  // A request of `m`: a mutated valid motion request, or one built from
  // nothing.
  auto make_request = [&](const Method& m, bool from_seed) {
    std::unique_ptr<Message> request;
    if (from_seed) {
      request = d2delta::fuzz::ValidMotionRequest(m.path, &gen, known, ik);
      // Most stay valid; the others have one or two values made wrong.
      if (gen.Chance(0.5)) gen.Mutate(request.get(), known, 0.15);
    } else {
      request.reset(factory.GetPrototype(m.input)->New());
      gen.Fill(request.get(), known, 0);
    }
    return request;
  };
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < iterations; ++i) {
    if (i % 4 == 0) keep_usable();
    const bool from_seed = gen.Chance(seeded);
    const Method& m =
        from_seed ? *seeded_methods[static_cast<size_t>(gen.Uniform(
                        0, static_cast<int>(seeded_methods.size()) - 1))]
                  : methods[static_cast<size_t>(
                        gen.Uniform(0, static_cast<int>(methods.size()) - 1))];
    if (http != nullptr) {
      const std::unique_ptr<Message> request = make_request(m, from_seed);
      std::string code;
      const std::string failure =
          http->Call(m.path, m.server_streaming, m.client_streaming, *request,
                     &gen, &code);
      ++by_code[code];
      ++by_method[m.path][code];
      if (!failure.empty()) {
        ++failures;
        std::fprintf(stderr, "d2fuzz: %s\n", failure.c_str());
        if (verbose) {
          std::fprintf(stderr, "  request: %.500s\n",
                       request->ShortDebugString().c_str());
        }
      }
      if (audit->setpoint_audit().violations != 0) {
        std::fprintf(stderr, "d2fuzz: a bad setpoint reached the drives\n");
        return 1;
      }
      continue;
    }
    std::vector<grpc::ByteBuffer> requests;
    std::vector<std::string> texts;
    const int n = m.client_streaming ? gen.Uniform(0, 4) : 1;
    for (int k = 0; k < n; ++k) {
      const std::unique_ptr<Message> request = make_request(m, from_seed);
      requests.push_back(ToBuffer(*request));
      if (verbose) texts.push_back(request->ShortDebugString());
    }
    const grpc::Status status =
        Call(&stub, m.path, requests, m.server_streaming, 2);
    const auto code = static_cast<absl::StatusCode>(status.error_code());
    ++by_code[absl::StatusCodeToString(code)];
    ++by_method[m.path][absl::StatusCodeToString(code)];
    if (code == absl::StatusCode::kOk &&
        absl::StartsWith(m.path, "/d2delta.v1.MotionService/Move")) {
      ++moves_started;
    }
    if (!show_code.empty() && absl::StatusCodeToString(code) == show_code) {
      std::printf("%s: %s\n", m.path.c_str(), status.error_message().c_str());
    }
    if (code == absl::StatusCode::kInternal ||
        code == absl::StatusCode::kUnknown) {
      ++failures;
      std::fprintf(stderr, "d2fuzz: %s -> %s: %s\n", m.path.c_str(),
                   absl::StatusCodeToString(code).c_str(),
                   status.error_message().c_str());
      for (const std::string& t : texts) {
        std::fprintf(stderr, "  request: %.500s\n", t.c_str());
      }
    }
    if (const d2delta::core::SetpointAudit a = audit->setpoint_audit();
        a.violations != 0) {
      std::fprintf(stderr,
                   "d2fuzz: a bad setpoint reached the drives after %s "
                   "(call %d): %s\n",
                   m.path.c_str(), i, a.first_violation.c_str());
      return 1;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf(
      "d2fuzz: %d calls over %zu methods in %.1f s (seed %llu):", iterations,
      methods.size(), seconds, static_cast<unsigned long long>(seed));
  for (const auto& [code, count] : by_code) {
    std::printf(" %s=%d", code.c_str(), count);
  }
  const d2delta::core::SetpointAudit audited = audit->setpoint_audit();
  std::printf(
      "\nd2fuzz: moves started %d; setpoints checked %llu (%llu moving), "
      "violations 0; INTERNAL/UNKNOWN %d\n",
      moves_started, static_cast<unsigned long long>(audited.checked),
      static_cast<unsigned long long>(audited.moving), failures);
  if (by_method_report) {
    for (const auto& [path, codes] : by_method) {
      std::printf("  %-60s", path.c_str());
      for (const auto& [code, count] : codes) {
        std::printf(" %s=%d", code.c_str(), count);
      }
      std::printf("\n");
    }
  }
  (*srv)->Shutdown(absl::Seconds(1));
  srv->reset();
  std::filesystem::remove_all(state_dir);
  return failures == 0 ? 0 : 1;
}
