#include "d2delta/client/client.h"

#include <chrono>

#include "d2delta/core/error_info.h"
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
        out = core::WithErrorInfo(
            out, info.reason(),
            field == info.metadata().end() ? "" : field->second);
      }
    }
  }
  return out;
}

namespace {

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target) {
  grpc::ChannelArguments args;
  // Large batches fit the flow-control window: no window-update round trips.
  args.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 8 << 20);
  args.SetMaxReceiveMessageSize(64 << 20);
  return grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(),
                                   args);
}

}  // namespace

Client::Client(const ClientOptions& options)
    : Client(MakeChannel(options.target), options.timeout) {}

Client::Client(std::shared_ptr<grpc::Channel> channel, absl::Duration timeout)
    : channel_(std::move(channel)),
      timeout_(timeout),
      robot_(v1::RobotService::NewStub(channel_)),
      kinematics_(v1::KinematicsService::NewStub(channel_)),
      workspace_(v1::WorkspaceService::NewStub(channel_)) {}

template <typename Stub, typename Request, typename Response>
absl::StatusOr<Response> Client::Call(
    Stub& stub,
    grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                 Response*),
    const Request& request) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       absl::ToChronoMilliseconds(timeout_));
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

}  // namespace d2delta::client
