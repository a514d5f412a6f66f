#include "d2delta/server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include <chrono>
#include <filesystem>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "d2delta/server/runtime_names.h"
#include "http/connect_bridge.h"
#include "http/http_endpoint.h"
#include "server_metrics.h"

namespace d2delta::server {
namespace {

ServiceContext MakeContext(const ServerSettings* settings, GeometryStore* g,
                           const Logger* log) {
  ServiceContext c;
  c.settings = settings;
  c.geometry = g;
  c.log = log;
  c.start_time = absl::Now();
  return c;
}

// TLS as configured (1.2 or newer: gRPC's floor), or plaintext, which
// ResolveSettings allows only on loopback or by the explicit allowance.
std::shared_ptr<grpc::ServerCredentials> Credentials(
    const ServerSettings& settings) {
  if (!settings.tls) return grpc::InsecureServerCredentials();
  const TlsSettings& tls = *settings.tls;
  grpc_ssl_client_certificate_request_type request =
      GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE;
  if (!tls.client_ca_pem.empty()) {
    request = tls.require_client_cert
                  ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY
                  : GRPC_SSL_REQUEST_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  grpc::SslServerCredentialsOptions options(request);
  options.pem_root_certs = tls.client_ca_pem;
  options.pem_key_cert_pairs.push_back({tls.key_pem, tls.cert_pem});
  return grpc::SslServerCredentials(options);
}

constexpr const char* kServiceNames[] = {
    "d2delta.v1.RobotService",       "d2delta.v1.KinematicsService",
    "d2delta.v1.WorkspaceService",   "d2delta.v1.MotionService",
    "d2delta.v1.CalibrationService", "d2delta.v1.CellService"};

}  // namespace

Server::Server(const ServerSettings& settings, const Logger* log)
    : settings_(settings),
      log_(log),
      geometry_(settings.geometry, settings.geometry_source),
      context_(MakeContext(&settings_, &geometry_, log)) {}

Server::~Server() {
  Shutdown(absl::ZeroDuration());
  Wait();
}

absl::StatusOr<std::unique_ptr<Server>> Server::Start(
    const ServerSettings& settings, const Logger* log,
    const ServerHooks& hooks) {
  std::unique_ptr<Server> s(new Server(settings, log));
  // Who may call what, before anything is served. A method without a role
  // stops the start (a bug in the protos).
  absl::StatusOr<MethodRoles> roles = MethodRoles::ForAllServices();
  if (!roles.ok()) return roles.status();
  s->access_ = std::make_unique<Authorizer>(*std::move(roles), log);
  if (!s->settings_.tokens_file.empty()) {
    if (absl::Status st = s->access_->Load(s->settings_.tokens_file);
        !st.ok()) {
      return st;
    }
  }
  s->context_.access = s->access_.get();
  s->streams_ = std::make_unique<StreamBudget>(
      s->settings_.max_streams_per_client, s->settings_.max_streams_total);
  s->context_.streams = s->streams_.get();
  // ResolveSettings made the directory; settings built by hand (tests) may
  // not have.
  std::error_code ignored;
  std::filesystem::create_directories(s->settings_.state_dir, ignored);
  AuditLog::Options audit;
  audit.path = s->settings_.state_dir + "/audit.log";
  audit.max_file_bytes = s->settings_.audit_max_file_bytes;
  audit.files_kept = s->settings_.audit_files_kept;
  absl::StatusOr<std::unique_ptr<AuditLog>> audit_log = AuditLog::Open(audit);
  if (!audit_log.ok()) return audit_log.status();
  s->audit_ = *std::move(audit_log);
  s->context_.audit = s->audit_.get();
  s->context_.metrics = &s->rpc_metrics_;
  // Safe retries: the persisted methods' answers survive a restart.
  RequestIds::Options ids;
  if (!s->settings_.state_dir.empty()) {
    ids.path = s->settings_.state_dir + "/request_ids.txt";
  }
  s->request_ids_ = std::make_unique<RequestIds>(ids);
  if (absl::Status st = s->request_ids_->Load(absl::ToUnixNanos(absl::Now()));
      !st.ok()) {
    return st;
  }
  s->context_.request_ids = s->request_ids_.get();
  s->context_.reply_delays = &s->reply_delays_;
  s->kinematics_service_ = std::make_unique<KinematicsServiceImpl>(s->context_);
  s->workspace_service_ = std::make_unique<WorkspaceServiceImpl>(s->context_);
  // The cell data first: a damaged file stops the start before the drives
  // are touched.
  absl::StatusOr<std::unique_ptr<CellStore>> cell =
      CellStore::Open(s->settings_.state_dir);
  if (!cell.ok()) return cell.status();
  s->cell_ = *std::move(cell);
  s->context_.cell = s->cell_.get();
  absl::StatusOr<std::unique_ptr<MotionRuntime>> runtime =
      MotionRuntime::Create(s->settings_, log, hooks.more_backends);
  if (!runtime.ok()) return runtime.status();
  s->runtime_ = std::move(*runtime);
  s->context_.motion = s->runtime_.get();
  // GetRobotInfo reports the control loop's scheduler: built after it.
  s->robot_service_ = std::make_unique<RobotServiceImpl>(s->context_);
  s->ticker_ = std::make_unique<internal::Ticker>();
  s->motion_service_ =
      std::make_unique<MotionServiceImpl>(s->context_, s->ticker_.get());
  if (s->settings_.motion.debug_service.value_or(
          s->runtime_->fault_injector() != nullptr)) {
    s->debug_service_ = std::make_unique<DebugServiceImpl>(s->context_);
  }
  s->versions_ = std::make_unique<GeometryVersions>(
      s->settings_.state_dir, s->settings_.nominal_geometry.spec(),
      &s->geometry_);
  s->jobs_ = std::make_unique<CalibrationJobs>();
  s->calibration_service_ = std::make_unique<CalibrationServiceImpl>(
      s->context_, s->versions_.get(), s->jobs_.get(), s->ticker_.get());
  s->cell_service_ =
      std::make_unique<CellServiceImpl>(s->context_, s->cell_.get());
  grpc::EnableDefaultHealthCheckService(hooks.default_health_service);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(settings.listen_address, Credentials(s->settings_),
                           &s->port_);
  // No SO_REUSEPORT: a second server on the same port must fail to start,
  // not silently share the traffic.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  // A per-stream flow-control window that fits a large batch: unary batch
  // calls then need no window-update round trips (measured: bench_rpc).
  builder.AddChannelArgument(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  builder.SetMaxReceiveMessageSize(settings.max_receive_message_bytes);
  builder.SetMaxSendMessageSize(settings.max_send_message_bytes);
  builder.RegisterService(s->robot_service_.get());
  builder.RegisterService(s->kinematics_service_.get());
  builder.RegisterService(s->workspace_service_.get());
  builder.RegisterService(s->motion_service_.get());
  builder.RegisterService(s->calibration_service_.get());
  builder.RegisterService(s->cell_service_.get());
  if (s->debug_service_ != nullptr) {
    builder.RegisterService(s->debug_service_.get());
  }
  for (grpc::Service* extra : hooks.extra_services) {
    builder.RegisterService(extra);
  }
  s->server_ = builder.BuildAndStart();
  if (s->server_ == nullptr || s->port_ == 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot listen on ", settings.listen_address,
                     " (address in use, or not a local address?)"));
  }
  const std::string host =
      settings.listen_address.substr(0, settings.listen_address.rfind(':'));
  s->address_ = absl::StrCat(host, ":", s->port_);
  if (!s->settings_.metrics_listen_address.empty()) {
    Server* raw = s.get();
    absl::StatusOr<std::unique_ptr<MetricsEndpoint>> metrics =
        MetricsEndpoint::Start(s->settings_.metrics_listen_address, [raw] {
          return internal::RenderMetrics(
              {&raw->rpc_metrics_, raw->runtime_.get(), raw->streams_.get(),
               raw->audit_.get()});
        });
    if (!metrics.ok()) return metrics.status();
    s->metrics_ = *std::move(metrics);
  }
  if (!s->settings_.http.listen_address.empty()) {
    if (absl::Status st = s->StartHttp(); !st.ok()) return st;
  }
  if (grpc::HealthCheckServiceInterface* health =
          s->server_->GetHealthCheckService()) {
    health->SetServingStatus(true);
    for (const char* name : kServiceNames) health->SetServingStatus(name, true);
  }
  return s;
}

absl::Status Server::StartHttp() {
  // The bridge's calls take the server's own limits, in both directions.
  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(settings_.max_receive_message_bytes);
  args.SetMaxReceiveMessageSize(settings_.max_send_message_bytes);
  bridge_ = std::make_unique<http::ConnectBridge>(
      server_->InProcessChannel(args), access_.get(), &rpc_metrics_);
  http::EndpointOptions options;
  options.http = settings_.http;
  options.tls = settings_.tls;
  // JSON spells a message out at up to about four times its binary size.
  options.max_body_bytes =
      static_cast<size_t>(settings_.max_receive_message_bytes) * 4;
  absl::StatusOr<std::unique_ptr<http::HttpEndpoint>> endpoint =
      http::HttpEndpoint::Start(options, bridge_.get(), log_);
  if (!endpoint.ok()) return endpoint.status();
  http_ = *std::move(endpoint);
  http_url_ = http_->url();
  return absl::OkStatus();
}

void Server::Shutdown(absl::Duration grace) {
  if (shut_down_ || server_ == nullptr) return;
  shut_down_ = true;
  if (auto* health = server_->GetHealthCheckService()) {
    health->SetServingStatus(false);
  }
  // First the robot: no new motions, a category 1 stop that the loop runs
  // to the end while gRPC drains its calls (Stop still works meanwhile).
  if (runtime_ != nullptr) runtime_->BeginShutdown();
  // Running fits end (cancelled) so their watchers see a final state.
  if (jobs_ != nullptr) jobs_->Shutdown();
  // HTTP streams end now (they never end by themselves) and new HTTP
  // requests are refused; HTTP unary calls get the grace like gRPC's.
  if (http_ != nullptr) http_->BeginShutdown();
  server_->Shutdown(std::chrono::system_clock::now() +
                    absl::ToChronoMilliseconds(grace));
  // After the calls: a controlled stop (category 1) of anything still
  // moving, then the backend closes (before the HTTP threads are joined:
  // nothing there may delay the robot).
  if (runtime_ != nullptr) runtime_->Shutdown();
  // Every call has ended: the listener's threads can be joined, for at most
  // 1 s (kept-alive connections end within their 1 s timeout). A client
  // trickling a request could hold its thread longer: then the endpoint
  // and its bridge are left to the exiting process.
  if (http_ != nullptr && !http_->Stop(std::chrono::milliseconds(1000))) {
    log_->Warning("http",
                  "a connection was still busy 1 s after shutdown: "
                  "its thread is left to the exiting process");
    (void)http_.release();
    (void)bridge_.release();
  }
  http_.reset();
}

void Server::Wait() {
  if (server_ != nullptr) server_->Wait();
}

}  // namespace d2delta::server
