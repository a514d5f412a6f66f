#ifndef D2DELTA_CLIENT_CLIENT_H_
#define D2DELTA_CLIENT_CLIENT_H_

/// @file
/// The C++ client of d2deltad: one typed method per RPC, each returning
/// absl::StatusOr of the response message. A gRPC error becomes an
/// absl::Status with the same code and message; the server's ErrorInfo
/// reason and field are kept as payloads (d2delta/core/error_info.h:
/// ErrorReason(), ErrorField()).

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/robot_service.grpc.pb.h"
#include "d2delta/v1/workspace_service.grpc.pb.h"

namespace d2delta::client {

struct ClientOptions {
  /// host:port of d2deltad.
  std::string target = "127.0.0.1:50051";
  /// Deadline of every call.
  absl::Duration timeout = absl::Seconds(10);
};

/// grpc::Status -> absl::Status, keeping code, message and the details'
/// ErrorInfo reason and field.
absl::Status FromGrpcStatus(const grpc::Status& status);

class Client {
 public:
  /// Creates a channel (connection is lazy; the first call connects).
  explicit Client(const ClientOptions& options);
  /// For tests and custom channels (TLS later).
  Client(std::shared_ptr<grpc::Channel> channel, absl::Duration timeout);

  /// grpc.health.v1 Check: "SERVING", "NOT_SERVING", ... of `service` ("" =
  /// the whole server).
  absl::StatusOr<std::string> Health(const std::string& service = "");

  absl::StatusOr<v1::GetRobotInfoResponse> GetRobotInfo();

  absl::StatusOr<v1::ForwardKinematicsResponse> ForwardKinematics(
      const v1::ForwardKinematicsRequest& request);
  absl::StatusOr<v1::InverseKinematicsResponse> InverseKinematics(
      const v1::InverseKinematicsRequest& request);
  absl::StatusOr<v1::ComputeJacobianResponse> ComputeJacobian(
      const v1::ComputeJacobianRequest& request);
  absl::StatusOr<v1::ForwardMotionResponse> ForwardMotion(
      const v1::ForwardMotionRequest& request);
  absl::StatusOr<v1::InverseMotionResponse> InverseMotion(
      const v1::InverseMotionRequest& request);
  absl::StatusOr<v1::BatchForwardKinematicsResponse> BatchForwardKinematics(
      const v1::BatchForwardKinematicsRequest& request);
  absl::StatusOr<v1::BatchInverseKinematicsResponse> BatchInverseKinematics(
      const v1::BatchInverseKinematicsRequest& request);

  absl::StatusOr<v1::CheckReachabilityResponse> CheckReachability(
      const v1::CheckReachabilityRequest& request);
  absl::StatusOr<v1::GetWorkspaceBoundaryResponse> GetWorkspaceBoundary(
      const v1::GetWorkspaceBoundaryRequest& request);
  absl::StatusOr<v1::GetWorkspaceExtremesResponse> GetWorkspaceExtremes();
  absl::StatusOr<v1::GetInscribedRectangleResponse> GetInscribedRectangle(
      const v1::GetInscribedRectangleRequest& request);
  absl::StatusOr<v1::SampleWorkspaceGridResponse> SampleWorkspaceGrid(
      const v1::SampleWorkspaceGridRequest& request);
  absl::StatusOr<v1::CheckSegmentResponse> CheckSegment(
      const v1::CheckSegmentRequest& request);
  absl::StatusOr<v1::CheckArcResponse> CheckArc(
      const v1::CheckArcRequest& request);

  /// Conveniences for the common calls.
  absl::StatusOr<v1::ForwardKinematicsResponse> Fk(double theta1_rad,
                                                   double theta4_rad);
  absl::StatusOr<v1::InverseKinematicsResponse> Ik(double x_mm, double y_mm);

  v1::KinematicsService::Stub& kinematics_stub() { return *kinematics_; }
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }

 private:
  template <typename Stub, typename Request, typename Response>
  absl::StatusOr<Response> Call(
      Stub& stub,
      grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                   Response*),
      const Request& request);

  std::shared_ptr<grpc::Channel> channel_;
  absl::Duration timeout_;
  std::unique_ptr<v1::RobotService::Stub> robot_;
  std::unique_ptr<v1::KinematicsService::Stub> kinematics_;
  std::unique_ptr<v1::WorkspaceService::Stub> workspace_;
};

}  // namespace d2delta::client

#endif  // D2DELTA_CLIENT_CLIENT_H_
