#include "d2delta/client/client.h"

#include <grpcpp/support/client_interceptor.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/file_text.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace d2delta::client {

absl::Status FromGrpcStatus(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  absl::Status out(static_cast<absl::StatusCode>(status.error_code()),
                   status.error_message());
  google::rpc::Status details;
  if (!status.error_details().empty() &&
      details.ParseFromString(status.error_details())) {
    for (const auto& any : details.details()) {
      google::rpc::ErrorInfo info;
      if (any.UnpackTo(&info)) {
        auto field = info.metadata().find("field");
        out = util::WithErrorInfo(
            out, info.reason(),
            field == info.metadata().end() ? "" : field->second);
        for (const auto& [key, value] : info.metadata()) {
          if (key != "field") out = util::WithErrorMetadata(out, key, value);
        }
      }
    }
  }
  return out;
}

v1::ErrorReason ReasonOf(const absl::Status& status) {
  v1::ErrorReason reason = v1::ERROR_REASON_UNSPECIFIED;
  const std::string name = util::ErrorReason(status);
  if (name.empty() ||
      !v1::ErrorReason_Parse(absl::StrCat("ERROR_REASON_", name), &reason)) {
    return v1::ERROR_REASON_UNSPECIFIED;
  }
  return reason;
}

std::string ReasonName(v1::ErrorReason reason) {
  const std::string& full = v1::ErrorReason_Name(reason);
  constexpr absl::string_view kPrefix = "ERROR_REASON_";
  return absl::StartsWith(full, kPrefix) ? full.substr(kPrefix.size()) : full;
}

namespace {

// Adds the bearer token to every call's initial metadata: one place for
// unary and streaming calls alike.
class BearerToken final : public grpc::experimental::Interceptor {
 public:
  explicit BearerToken(const std::string* header) : header_(header) {}
  void Intercept(
      grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::
                PRE_SEND_INITIAL_METADATA)) {
      methods->GetSendInitialMetadata()->insert({"authorization", *header_});
    }
    methods->Proceed();
  }

 private:
  const std::string* header_;  // owned by the factory, which the channel owns
};

class BearerTokenFactory final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit BearerTokenFactory(const std::string& token)
      : header_("Bearer " + token) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo*) override {
    return new BearerToken(&header_);
  }

 private:
  const std::string header_;
};

absl::StatusOr<std::string> ReadFile(const std::string& path,
                                     absl::string_view what) {
  return util::ReadFileText(path, what);
}

absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> Credentials(
    const ClientOptions& o) {
  const bool tls = o.tls || !o.tls_ca_file.empty() ||
                   !o.tls_cert_file.empty() || !o.tls_key_file.empty() ||
                   !o.tls_server_name.empty();
  if (!tls) return grpc::InsecureChannelCredentials();
  if (o.tls_cert_file.empty() != o.tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "tls_cert_file and tls_key_file go together (the client certificate "
        "and its key)");
  }
  grpc::SslCredentialsOptions ssl;
  if (!o.tls_ca_file.empty()) {
    absl::StatusOr<std::string> ca = ReadFile(o.tls_ca_file, "tls_ca_file");
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *ca;
  }
  if (!o.tls_cert_file.empty()) {
    absl::StatusOr<std::string> cert =
        ReadFile(o.tls_cert_file, "tls_cert_file");
    if (!cert.ok()) return cert.status();
    absl::StatusOr<std::string> key = ReadFile(o.tls_key_file, "tls_key_file");
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *cert;
    ssl.pem_private_key = *key;
  }
  return grpc::SslCredentials(ssl);
}

std::shared_ptr<grpc::Channel> ChannelOrThrow(const ClientOptions& options) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = MakeChannel(options);
  if (!channel.ok()) {
    throw std::invalid_argument(std::string(channel.status().message()));
  }
  return *std::move(channel);
}

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const ClientOptions& options) {
  absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
      Credentials(options);
  if (!credentials.ok()) return credentials.status();
  grpc::ChannelArguments args;
  // Large batches fit the flow-control window: no window-update round trips.
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  args.SetMaxReceiveMessageSize(64 << 20);
  if (!options.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(options.tls_server_name);
  }
  std::vector<
      std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>>
      interceptors;
  if (!options.token.empty()) {
    interceptors.push_back(std::make_unique<BearerTokenFactory>(options.token));
  }
  return grpc::experimental::CreateCustomChannelWithInterceptors(
      options.target, *credentials, args, std::move(interceptors));
}

Client::Client(const ClientOptions& options)
    : Client(ChannelOrThrow(options), options.timeout) {}

Client::Client(std::shared_ptr<grpc::Channel> channel, absl::Duration timeout)
    : channel_(std::move(channel)),
      timeout_(timeout),
      robot_(v1::RobotService::NewStub(channel_)),
      kinematics_(v1::KinematicsService::NewStub(channel_)),
      workspace_(v1::WorkspaceService::NewStub(channel_)),
      motion_(v1::MotionService::NewStub(channel_)),
      debug_(v1::DebugService::NewStub(channel_)),
      calibration_(v1::CalibrationService::NewStub(channel_)),
      cell_(v1::CellService::NewStub(channel_)) {}

template <typename Stub, typename Request, typename Response>
absl::StatusOr<Response> Client::Call(
    Stub& stub,
    grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                 Response*),
    const Request& request, absl::Duration timeout) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       absl::ToChronoMilliseconds(timeout));
  Response response;
  const grpc::Status status = (stub.*method)(&context, request, &response);
  if (!status.ok()) return FromGrpcStatus(status);
  return response;
}

absl::StatusOr<std::string> Client::Health(const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(channel_);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  absl::StatusOr<grpc::health::v1::HealthCheckResponse> r =
      Call(*stub, &grpc::health::v1::Health::Stub::Check, request);
  if (!r.ok()) return r.status();
  return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(r->status());
}

absl::StatusOr<v1::GetRobotInfoResponse> Client::GetRobotInfo() {
  return Call(*robot_, &v1::RobotService::Stub::GetRobotInfo,
              v1::GetRobotInfoRequest{});
}

#define D2_CLIENT_METHOD(stub, Service, Method)              \
  absl::StatusOr<v1::Method##Response> Client::Method(       \
      const v1::Method##Request& request) {                  \
    return Call(*stub, &v1::Service::Stub::Method, request); \
  }

D2_CLIENT_METHOD(kinematics_, KinematicsService, ForwardKinematics)
D2_CLIENT_METHOD(kinematics_, KinematicsService, InverseKinematics)
D2_CLIENT_METHOD(kinematics_, KinematicsService, ComputeJacobian)
D2_CLIENT_METHOD(kinematics_, KinematicsService, ForwardMotion)
D2_CLIENT_METHOD(kinematics_, KinematicsService, InverseMotion)
D2_CLIENT_METHOD(kinematics_, KinematicsService, BatchForwardKinematics)
D2_CLIENT_METHOD(kinematics_, KinematicsService, BatchInverseKinematics)
D2_CLIENT_METHOD(workspace_, WorkspaceService, CheckReachability)
D2_CLIENT_METHOD(workspace_, WorkspaceService, GetWorkspaceBoundary)
D2_CLIENT_METHOD(workspace_, WorkspaceService, GetInscribedRectangle)
D2_CLIENT_METHOD(workspace_, WorkspaceService, SampleWorkspaceGrid)
D2_CLIENT_METHOD(workspace_, WorkspaceService, CheckSegment)
D2_CLIENT_METHOD(workspace_, WorkspaceService, CheckArc)
D2_CLIENT_METHOD(motion_, MotionService, AcquireLease)
D2_CLIENT_METHOD(motion_, MotionService, RenewLease)
D2_CLIENT_METHOD(motion_, MotionService, ReleaseLease)
D2_CLIENT_METHOD(motion_, MotionService, Enable)
D2_CLIENT_METHOD(motion_, MotionService, Disable)
D2_CLIENT_METHOD(motion_, MotionService, ResetFaults)
D2_CLIENT_METHOD(motion_, MotionService, MoveJoints)
D2_CLIENT_METHOD(motion_, MotionService, MoveLinear)
D2_CLIENT_METHOD(motion_, MotionService, MoveArc)
D2_CLIENT_METHOD(motion_, MotionService, MovePath)
D2_CLIENT_METHOD(motion_, MotionService, PlanMotion)
D2_CLIENT_METHOD(motion_, MotionService, Stop)
D2_CLIENT_METHOD(motion_, MotionService, GetMotion)
D2_CLIENT_METHOD(motion_, MotionService, CancelMotion)
D2_CLIENT_METHOD(motion_, MotionService, ListMotions)
D2_CLIENT_METHOD(motion_, MotionService, GetRobotState)
D2_CLIENT_METHOD(motion_, MotionService, GetExecutionRecord)
D2_CLIENT_METHOD(motion_, MotionService, SetSpeedOverride)
D2_CLIENT_METHOD(debug_, DebugService, InjectFault)
D2_CLIENT_METHOD(calibration_, CalibrationService, ApplyCalibration)
D2_CLIENT_METHOD(calibration_, CalibrationService, RollbackCalibration)
D2_CLIENT_METHOD(calibration_, CalibrationService, ListCalibrations)
D2_CLIENT_METHOD(calibration_, CalibrationService, CreateCalibrationJob)
D2_CLIENT_METHOD(calibration_, CalibrationService, GetCalibrationJob)
D2_CLIENT_METHOD(calibration_, CalibrationService, ListCalibrationJobs)
D2_CLIENT_METHOD(calibration_, CalibrationService, CancelCalibrationJob)
D2_CLIENT_METHOD(cell_, CellService, CreateTaughtPoint)
D2_CLIENT_METHOD(cell_, CellService, GetTaughtPoint)
D2_CLIENT_METHOD(cell_, CellService, ListTaughtPoints)
D2_CLIENT_METHOD(cell_, CellService, RenameTaughtPoint)
D2_CLIENT_METHOD(cell_, CellService, DeleteTaughtPoint)
D2_CLIENT_METHOD(cell_, CellService, CreateWorkFrame)
D2_CLIENT_METHOD(cell_, CellService, ListWorkFrames)
D2_CLIENT_METHOD(cell_, CellService, DeleteWorkFrame)
D2_CLIENT_METHOD(cell_, CellService, GetToolOffset)
D2_CLIENT_METHOD(cell_, CellService, UpdateToolOffset)
#undef D2_CLIENT_METHOD

absl::StatusOr<v1::GetWorkspaceExtremesResponse>
Client::GetWorkspaceExtremes() {
  return Call(*workspace_, &v1::WorkspaceService::Stub::GetWorkspaceExtremes,
              v1::GetWorkspaceExtremesRequest{});
}

absl::StatusOr<v1::ForwardKinematicsResponse> Client::Fk(double theta1_rad,
                                                         double theta4_rad) {
  v1::ForwardKinematicsRequest request;
  request.mutable_joints()->set_theta1_rad(theta1_rad);
  request.mutable_joints()->set_theta4_rad(theta4_rad);
  return ForwardKinematics(request);
}

absl::StatusOr<v1::InverseKinematicsResponse> Client::Ik(double x_mm,
                                                         double y_mm) {
  v1::InverseKinematicsRequest request;
  request.mutable_tool()->set_x_mm(x_mm);
  request.mutable_tool()->set_y_mm(y_mm);
  return InverseKinematics(request);
}

// ---------------------------------------------------------------------------
// Motion.

namespace {

google::protobuf::Duration ToProto(absl::Duration d) {
  const int64_t ns = absl::ToInt64Nanoseconds(d);
  google::protobuf::Duration out;
  out.set_seconds(ns / 1'000'000'000);
  out.set_nanos(static_cast<int32_t>(ns % 1'000'000'000));
  return out;
}

absl::Duration FromProto(const google::protobuf::Duration& d) {
  return absl::Seconds(d.seconds()) + absl::Nanoseconds(d.nanos());
}

v1::ToolPoint Point(double x_mm, double y_mm) {
  v1::ToolPoint p;
  p.set_x_mm(x_mm);
  p.set_y_mm(y_mm);
  return p;
}

std::string WithoutPrefix(const std::string& name, absl::string_view prefix) {
  if (name.compare(0, prefix.size(), prefix.data(), prefix.size()) == 0) {
    return name.substr(prefix.size());
  }
  return name;
}

template <typename Request, typename Move>
Request MoveRequest(const std::string& lease_id, const Move& move,
                    const MoveOptions& options) {
  Request request;
  request.set_lease_id(lease_id);
  *request.mutable_move() = move;
  *request.mutable_limits() = options.limits;
  request.set_preempt(options.preempt);
  return request;
}

v1::PlanMotionRequest PlanRequest(const PlanOptions& options) {
  v1::PlanMotionRequest request;
  *request.mutable_limits() = options.limits;
  if (options.start) *request.mutable_start() = *options.start;
  *request.mutable_sample_interval() = ToProto(options.sample_interval);
  return request;
}

}  // namespace

v1::JointMove JointsTo(double theta1_rad, double theta4_rad) {
  v1::JointMove move;
  move.mutable_target()->set_theta1_rad(theta1_rad);
  move.mutable_target()->set_theta4_rad(theta4_rad);
  return move;
}

v1::LinearMove LineTo(double x_mm, double y_mm) {
  v1::LinearMove move;
  *move.mutable_target() = Point(x_mm, y_mm);
  return move;
}

v1::JointMove JointsToPoint(const std::string& point_id) {
  v1::JointMove move;
  move.set_taught_point(point_id);
  return move;
}

v1::LinearMove LineToPoint(const std::string& point_id) {
  v1::LinearMove move;
  move.set_taught_point(point_id);
  return move;
}

v1::ArcMove Arc(double center_x_mm, double center_y_mm, double sweep_rad) {
  v1::ArcMove move;
  *move.mutable_center() = Point(center_x_mm, center_y_mm);
  move.set_sweep_rad(sweep_rad);
  return move;
}

v1::ArcMove Circle(double center_x_mm, double center_y_mm, double radius_mm,
                   double start_angle_rad, double turns) {
  v1::ArcMove move;
  *move.mutable_center() = Point(center_x_mm, center_y_mm);
  move.set_turns(turns);
  move.set_radius_mm(radius_mm);
  move.set_start_angle_rad(start_angle_rad);
  return move;
}

v1::PathMove PathThrough(
    const std::vector<std::pair<double, double>>& waypoints_mm,
    double blend_mm) {
  v1::PathMove move;
  for (const auto& [x_mm, y_mm] : waypoints_mm) {
    *move.add_waypoints() = Point(x_mm, y_mm);
  }
  move.set_blend_mm(blend_mm);
  return move;
}

std::string ShortName(v1::MotionOutcome outcome) {
  return WithoutPrefix(v1::MotionOutcome_Name(outcome), "MOTION_OUTCOME_");
}

std::string ShortName(v1::ControllerState state) {
  return WithoutPrefix(v1::ControllerState_Name(state), "CONTROLLER_STATE_");
}

absl::Status OutcomeStatus(const v1::MotionStatus& motion) {
  if (motion.outcome() == v1::MOTION_OUTCOME_SUCCEEDED) {
    return absl::OkStatus();
  }
  return absl::AbortedError(absl::StrCat(
      "motion ", motion.motion_id(), " ",
      v1::MotionOutcome_Name(motion.outcome()), ": ", motion.end_reason()));
}

// --- Lease -------------------------------------------------------------------

Lease::Lease(Client* client, v1::Lease info, SteadyTime requested_at)
    : client_(client), info_(std::move(info)) {
  const std::chrono::nanoseconds ttl =
      absl::ToChronoNanoseconds(FromProto(info_.ttl()));
  thread_ = std::thread([this, ttl, requested_at] { Beat(ttl, requested_at); });
}

Lease::~Lease() { Release(); }

absl::Status Lease::heartbeat_status() const {
  std::lock_guard<std::mutex> lock(mu_);
  return heartbeat_status_;
}

int Lease::renewal_retries() const {
  std::lock_guard<std::mutex> lock(mu_);
  return renewal_retries_;
}

namespace {

// Failures that say nothing about the lease: the call did not get through
// (or not in time). Anything else is the server's answer about it.
bool RetryableRenewal(absl::StatusCode code) {
  return code == absl::StatusCode::kDeadlineExceeded ||
         code == absl::StatusCode::kUnavailable;
}

// Between retries: a refused connection fails at once, and gRPC's own
// reconnection backoff decides when it may work again.
constexpr std::chrono::milliseconds kRenewalRetryPause(10);
// The deadline of a renewal sent when, by this side's count, the lease has
// already lapsed (this thread woke late): the server's count runs a little
// longer, so it is still worth one try, and its answer is definitive.
constexpr std::chrono::milliseconds kLateRenewalTimeout(50);

}  // namespace

// `renewed`: when the last renewal that got through was sent (the acquire,
// first). The server extended the lease by the ttl when it handled that
// call, later than it was sent, so the lease is live until renewed + ttl at
// least: that is the budget of the next renewal and its retries.
void Lease::Beat(std::chrono::nanoseconds ttl, SteadyTime renewed) {
  using Clock = std::chrono::steady_clock;
  const Clock::duration period =
      std::max<Clock::duration>(ttl / 3, std::chrono::milliseconds(1));
  std::unique_lock<std::mutex> lock(mu_);
  while (
      !cv_.wait_until(lock, renewed + period, [this] { return stopping_; })) {
    const SteadyTime lapses = renewed + ttl;
    absl::Status last;
    int attempts = 0;
    while (true) {
      const SteadyTime sent = Clock::now();
      grpc::ClientContext context;
      context.set_deadline(
          std::chrono::system_clock::now() +
          std::max<Clock::duration>(lapses - sent, kLateRenewalTimeout));
      renewal_ = &context;
      lock.unlock();
      last = client_->Renew(lease_id(), &context);
      lock.lock();
      renewal_ = nullptr;
      ++attempts;
      if (stopping_) return;  // Release() cancelled it
      if (last.ok()) {
        renewed = sent;
        break;
      }
      if (!RetryableRenewal(last.code()) || Clock::now() >= lapses) break;
      ++renewal_retries_;
      if (cv_.wait_until(lock,
                         std::min(lapses, Clock::now() + kRenewalRetryPause),
                         [this] { return stopping_; })) {
        return;
      }
    }
    if (last.ok()) continue;
    if (RetryableRenewal(last.code())) {
      heartbeat_status_ = absl::Status(
          last.code(),
          absl::StrCat("lease heartbeat: no renewal got through within the "
                       "lease's ttl (",
                       attempts, " attempts); the last: ", last.message()));
    } else {  // the server's answer: lapsed, or not ours
      heartbeat_status_ = last;
    }
    return;
  }
}

void Lease::Release() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (released_) return;
    released_ = true;
    stopping_ = true;
    // A renewal may have all the lease's time left as its deadline.
    if (renewal_ != nullptr) renewal_->TryCancel();
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  client_->ForgetLease(lease_id());
  v1::ReleaseLeaseRequest request;
  request.set_lease_id(lease_id());
  (void)client_->ReleaseLease(request);  // an error: it already lapsed
}

// --- StateStream -------------------------------------------------------------

StateStream::StateStream(v1::MotionService::Stub& stub,
                         const v1::StreamStateRequest& request)
    : reader_(stub.StreamState(&context_, request)) {}

StateStream::~StateStream() {
  if (finished_) return;
  Cancel();
  v1::StreamStateResponse ignored;
  while (reader_->Read(&ignored)) {
  }
  (void)Finish();
}

bool StateStream::Read(v1::RobotState* state) {
  v1::StreamStateResponse message;
  if (!reader_->Read(&message)) return false;
  *state = std::move(*message.mutable_state());
  return true;
}

void StateStream::Cancel() {
  cancelled_ = true;
  context_.TryCancel();
}

absl::Status StateStream::Finish() {
  finished_ = true;
  const grpc::Status status = reader_->Finish();
  if (cancelled_ && status.error_code() == grpc::StatusCode::CANCELLED) {
    return absl::OkStatus();
  }
  return FromGrpcStatus(status);
}

JogStream::JogStream(v1::MotionService::Stub& stub, const v1::JogRequest& first)
    : writer_(stub.Jog(&context_, &response_)) {
  open_ = writer_->Write(first);
}

JogStream::~JogStream() {
  if (!finished_) (void)Finish();
}

bool JogStream::Send(double axis1_fraction, double axis2_fraction) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!open_ || finished_) return false;
  v1::JogRequest request;
  request.set_axis1_fraction(axis1_fraction);
  request.set_axis2_fraction(axis2_fraction);
  open_ = writer_->Write(request);
  return open_;
}

absl::StatusOr<v1::JogResponse> JogStream::Finish() {
  std::lock_guard<std::mutex> lock(mu_);
  finished_ = true;
  if (open_) (void)writer_->WritesDone();
  open_ = false;
  const grpc::Status status = writer_->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  return response_;
}

void JogStream::Cancel() { context_.TryCancel(); }

std::unique_ptr<JogStream> Client::Jog(v1::JogMode mode,
                                       const std::string& frame,
                                       double axis1_fraction,
                                       double axis2_fraction) {
  v1::JogRequest first;
  first.set_lease_id(lease_id());
  first.set_mode(mode);
  first.set_frame(frame);
  first.set_axis1_fraction(axis1_fraction);
  first.set_axis2_fraction(axis2_fraction);
  return std::unique_ptr<JogStream>(new JogStream(*motion_, first));
}

absl::Status Client::SetSpeedOverride(double percent) {
  v1::SetSpeedOverrideRequest request;
  request.set_lease_id(lease_id());
  request.set_speed_override_percent(percent);
  return SetSpeedOverride(request).status();
}

// --- Client: calibration jobs ------------------------------------------------

absl::StatusOr<v1::CalibrationJob> Client::WatchCalibrationJob(
    const std::string& name,
    const std::function<void(const v1::CalibrationJob&)>& on_update,
    absl::Duration timeout) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       absl::ToChronoMilliseconds(timeout));
  v1::WatchCalibrationJobRequest request;
  request.set_name(name);
  request.set_view(v1::CALIBRATION_JOB_VIEW_FULL);
  auto reader = calibration_->WatchCalibrationJob(&context, request);
  v1::WatchCalibrationJobResponse message;
  v1::CalibrationJob last;
  bool any = false;
  while (reader->Read(&message)) {
    last = std::move(*message.mutable_job());
    any = true;
    if (on_update) on_update(last);
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpcStatus(status);
  if (!any) {
    return absl::InternalError(
        absl::StrCat("the watch of ", name, " ended without a message"));
  }
  return last;
}

// --- Client: motion ----------------------------------------------------------

absl::StatusOr<v1::WaitMotionResponse> Client::WaitMotion(
    const v1::WaitMotionRequest& request, absl::Duration timeout) {
  return Call(*motion_, &v1::MotionService::Stub::WaitMotion, request, timeout);
}

std::unique_ptr<StateStream> Client::StreamState(
    const v1::StreamStateRequest& request) {
  return std::unique_ptr<StateStream>(new StateStream(*motion_, request));
}

absl::Status Client::Renew(const std::string& lease_id,
                           grpc::ClientContext* context) {
  v1::RenewLeaseRequest request;
  request.set_lease_id(lease_id);
  v1::RenewLeaseResponse response;
  return FromGrpcStatus(motion_->RenewLease(context, request, &response));
}

void Client::ForgetLease(const std::string& lease_id) {
  std::lock_guard<std::mutex> lock(*lease_mu_);
  if (lease_id_ == lease_id) lease_id_.clear();
}

std::string Client::lease_id() const {
  std::lock_guard<std::mutex> lock(*lease_mu_);
  return lease_id_;
}

absl::StatusOr<std::unique_ptr<Lease>> Client::TakeLease(
    const std::string& holder, std::optional<absl::Duration> ttl) {
  v1::AcquireLeaseRequest request;
  request.set_holder(holder);
  if (ttl) *request.mutable_ttl() = ToProto(*ttl);
  const std::chrono::steady_clock::time_point sent =
      std::chrono::steady_clock::now();
  absl::StatusOr<v1::AcquireLeaseResponse> r = AcquireLease(request);
  if (!r.ok()) return r.status();
  std::unique_ptr<Lease> lease(new Lease(this, r->lease(), sent));
  std::lock_guard<std::mutex> lock(*lease_mu_);
  lease_id_ = lease->lease_id();
  return lease;
}

absl::StatusOr<v1::RobotState> Client::Enable() {
  v1::EnableRequest request;
  request.set_lease_id(lease_id());
  absl::StatusOr<v1::EnableResponse> r = Enable(request);
  if (!r.ok()) return r.status();
  return r->state();
}

absl::Status Client::Disable() {
  return Disable(v1::DisableRequest{}).status();
}

absl::StatusOr<v1::RobotState> Client::ResetFaults() {
  v1::ResetFaultsRequest request;
  request.set_lease_id(lease_id());
  absl::StatusOr<v1::ResetFaultsResponse> r = ResetFaults(request);
  if (!r.ok()) return r.status();
  return r->state();
}

template <typename Response>
absl::StatusOr<v1::MotionStatus> Client::Started(
    const absl::StatusOr<Response>& started, const MoveOptions& options) {
  if (!started.ok()) return started.status();
  if (!options.wait) return started->motion();
  return Wait(started->motion().motion_id(), options.wait_timeout, true);
}

absl::StatusOr<v1::MotionStatus> Client::Move(const v1::JointMove& move,
                                              const MoveOptions& options) {
  return Started(
      MoveJoints(MoveRequest<v1::MoveJointsRequest>(lease_id(), move, options)),
      options);
}

absl::StatusOr<v1::MotionStatus> Client::Move(const v1::LinearMove& move,
                                              const MoveOptions& options) {
  return Started(
      MoveLinear(MoveRequest<v1::MoveLinearRequest>(lease_id(), move, options)),
      options);
}

absl::StatusOr<v1::MotionStatus> Client::Move(const v1::ArcMove& move,
                                              const MoveOptions& options) {
  return Started(
      MoveArc(MoveRequest<v1::MoveArcRequest>(lease_id(), move, options)),
      options);
}

absl::StatusOr<v1::MotionStatus> Client::Move(const v1::PathMove& move,
                                              const MoveOptions& options) {
  return Started(
      MovePath(MoveRequest<v1::MovePathRequest>(lease_id(), move, options)),
      options);
}

absl::StatusOr<v1::PlanMotionResponse> Client::Plan(
    const v1::JointMove& move, const PlanOptions& options) {
  v1::PlanMotionRequest request = PlanRequest(options);
  *request.mutable_joints() = move;
  return PlanMotion(request);
}

absl::StatusOr<v1::PlanMotionResponse> Client::Plan(
    const v1::LinearMove& move, const PlanOptions& options) {
  v1::PlanMotionRequest request = PlanRequest(options);
  *request.mutable_linear() = move;
  return PlanMotion(request);
}

absl::StatusOr<v1::PlanMotionResponse> Client::Plan(
    const v1::ArcMove& move, const PlanOptions& options) {
  v1::PlanMotionRequest request = PlanRequest(options);
  *request.mutable_arc() = move;
  return PlanMotion(request);
}

absl::StatusOr<v1::PlanMotionResponse> Client::Plan(
    const v1::PathMove& move, const PlanOptions& options) {
  v1::PlanMotionRequest request = PlanRequest(options);
  *request.mutable_path() = move;
  return PlanMotion(request);
}

absl::StatusOr<v1::StopCategory> StopCategoryOf(int category) {
  switch (category) {
    case 0:
      return v1::STOP_CATEGORY_IMMEDIATE_POWER_OFF;
    case 1:
      return v1::STOP_CATEGORY_CONTROLLED_POWER_OFF;
    case 2:
      return v1::STOP_CATEGORY_CONTROLLED_HOLD;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("stop category ", category, " is not one of 0, 1, 2"));
  }
}

absl::StatusOr<v1::StopResponse> Client::Stop(int category) {
  v1::StopRequest request;
  absl::StatusOr<v1::StopCategory> c = StopCategoryOf(category);
  if (!c.ok()) return c.status();
  request.set_category(*c);
  return Stop(request);
}

absl::StatusOr<v1::MotionStatus> Client::Wait(uint64_t motion_id,
                                              absl::Duration timeout,
                                              bool check) {
  v1::WaitMotionRequest request;
  request.set_motion_id(motion_id);
  absl::StatusOr<v1::WaitMotionResponse> r = WaitMotion(request, timeout);
  if (!r.ok()) return r.status();
  if (check) {
    if (absl::Status s = OutcomeStatus(r->motion()); !s.ok()) return s;
  }
  return r->motion();
}

absl::StatusOr<v1::MotionStatus> Client::Motion(uint64_t motion_id) {
  v1::GetMotionRequest request;
  request.set_motion_id(motion_id);
  absl::StatusOr<v1::GetMotionResponse> r = GetMotion(request);
  if (!r.ok()) return r.status();
  return r->motion();
}

absl::StatusOr<v1::RobotState> Client::State(const std::string& frame) {
  v1::GetRobotStateRequest request;
  request.set_frame(frame);
  absl::StatusOr<v1::GetRobotStateResponse> r = GetRobotState(request);
  if (!r.ok()) return r.status();
  return r->state();
}

absl::StatusOr<v1::GetExecutionRecordResponse> Client::Record(
    uint64_t motion_id) {
  v1::GetExecutionRecordRequest request;
  request.set_motion_id(motion_id);
  return GetExecutionRecord(request);
}

}  // namespace d2delta::client
