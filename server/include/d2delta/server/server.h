#ifndef D2DELTA_SERVER_SERVER_H_
#define D2DELTA_SERVER_SERVER_H_

/// @file
/// d2deltad's gRPC server: the services, health checking and reflection,
/// with explicit message size limits. Used by the binary and by tests.

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "d2delta/server/access.h"
#include "d2delta/server/metrics_endpoint.h"
#include "d2delta/server/reply_delays.h"
#include "d2delta/server/rpc_metrics.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/service_context.h"
#include "d2delta/server/services.h"
#include "d2delta/server/stream_budget.h"

namespace d2delta::server {

namespace http {
class ConnectBridge;
class HttpEndpoint;
}  // namespace http

/// Extension points for tests and benchmarks (the binary uses none).
struct ServerHooks {
  /// gRPC's default grpc.health.v1 service; a benchmark turns it off to
  /// register its own minimal one as the empty-RPC baseline.
  bool default_health_service = true;
  /// Further services on the same server. Not owned; must outlive it.
  std::vector<grpc::Service*> extra_services;
  /// Further backends that `backend:` may name (a test's instrumented
  /// backend).
  BackendRegistration more_backends;
};

class Server {
 public:
  /// Builds and starts the server on settings.listen_address, with TLS and
  /// tokens as configured. @return UNAVAILABLE if the address cannot be
  /// bound; NOT_FOUND / INVALID_ARGUMENT for an unreadable or invalid tokens
  /// file.
  static absl::StatusOr<std::unique_ptr<Server>> Start(
      const ServerSettings& settings, const Logger* log,
      const ServerHooks& hooks = {});

  ~Server();

  /// The port actually bound (the chosen one when the address asked for 0).
  int port() const { return port_; }
  /// host:port actually bound.
  std::string address() const { return address_; }

  /// Health goes NOT_SERVING, new calls are refused, in-flight calls get
  /// until `grace` to finish and are then cancelled. Idempotent.
  void Shutdown(absl::Duration grace);
  /// Blocks until the server has shut down.
  void Wait();
  /// The motion runtime (tests and benchmarks look at the controller).
  MotionRuntime& motion() { return *runtime_; }
  /// Re-reads the tokens file (d2deltad on SIGHUP). On error the previous
  /// tokens stay in force. FAILED_PRECONDITION when authentication is off.
  absl::Status ReloadTokens() { return access_->Reload(); }
  /// Whether calls need a token.
  bool auth_enabled() const { return access_->enabled(); }
  /// host:port of GET /metrics, or "" when off.
  std::string metrics_address() const {
    return metrics_ != nullptr ? metrics_->address() : "";
  }
  /// "http://host:port/" of the HTTP listener (Connect and the HMI), or ""
  /// when off.
  std::string http_url() const { return http_url_; }

 private:
  Server(const ServerSettings& settings, const Logger* log);
  absl::Status StartHttp();

  ServerSettings settings_;
  const Logger* log_;
  GeometryStore geometry_;
  ServiceContext context_;
  // The answers of calls with a request_id, and the test hook's reply
  // delays; before the services (they outlive them).
  std::unique_ptr<RequestIds> request_ids_;
  ReplyDelays reply_delays_;
  // Decides every call; declared before the services (it outlives them).
  std::unique_ptr<Authorizer> access_;
  std::unique_ptr<StreamBudget> streams_;
  std::unique_ptr<AuditLog> audit_;
  RpcMetrics rpc_metrics_;
  std::unique_ptr<MetricsEndpoint> metrics_;  // after everything it reads
  std::unique_ptr<RobotServiceImpl> robot_service_;  // after the runtime
  std::unique_ptr<KinematicsServiceImpl> kinematics_service_;
  std::unique_ptr<WorkspaceServiceImpl> workspace_service_;
  std::unique_ptr<MotionRuntime> runtime_;
  // Drives the streams and waiters of the services below (declared first:
  // it outlives them).
  std::unique_ptr<internal::Ticker> ticker_;
  std::unique_ptr<MotionServiceImpl> motion_service_;
  std::unique_ptr<DebugServiceImpl> debug_service_;
  std::unique_ptr<GeometryVersions> versions_;
  std::unique_ptr<CalibrationJobs> jobs_;
  std::unique_ptr<CalibrationServiceImpl> calibration_service_;
  std::unique_ptr<CellStore> cell_;
  std::unique_ptr<CellServiceImpl> cell_service_;
  std::unique_ptr<grpc::Server> server_;
  // After the gRPC server: destroyed first (its calls go through it).
  std::unique_ptr<http::ConnectBridge> bridge_;
  std::unique_ptr<http::HttpEndpoint> http_;
  std::string http_url_;  // set once at start: read without a lock
  int port_ = 0;
  std::string address_;
  bool shut_down_ = false;
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_SERVER_H_
