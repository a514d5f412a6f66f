#ifndef D2DELTA_SERVER_SERVICES_H_
#define D2DELTA_SERVER_SERVICES_H_

/// @file
/// The gRPC service adapters (callback API). Each method converts the
/// request, calls the core, converts the result; no kinematics here.

#include <memory>

#include "d2delta/server/service_context.h"
#include "d2delta/v1/calibration_service.grpc.pb.h"
#include "d2delta/v1/cell_service.grpc.pb.h"
#include "d2delta/v1/debug_service.grpc.pb.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"
#include "d2delta/v1/robot_service.grpc.pb.h"
#include "d2delta/v1/workspace_service.grpc.pb.h"

namespace d2delta::server {

class RobotServiceImpl final : public v1::RobotService::CallbackService {
 public:
  explicit RobotServiceImpl(ServiceContext context)
      : sc_(ForService(context, v1::RobotService::service_full_name())) {}
  grpc::ServerUnaryReactor* GetRobotInfo(
      grpc::CallbackServerContext* ctx, const v1::GetRobotInfoRequest* request,
      v1::GetRobotInfoResponse* response) override;

 private:
  ServiceContext sc_;
};

class KinematicsServiceImpl final
    : public v1::KinematicsService::CallbackService {
 public:
  explicit KinematicsServiceImpl(ServiceContext context)
      : sc_(ForService(context, v1::KinematicsService::service_full_name())) {}
  grpc::ServerUnaryReactor* ForwardKinematics(
      grpc::CallbackServerContext* ctx,
      const v1::ForwardKinematicsRequest* request,
      v1::ForwardKinematicsResponse* response) override;
  grpc::ServerUnaryReactor* InverseKinematics(
      grpc::CallbackServerContext* ctx,
      const v1::InverseKinematicsRequest* request,
      v1::InverseKinematicsResponse* response) override;
  grpc::ServerUnaryReactor* ComputeJacobian(
      grpc::CallbackServerContext* ctx,
      const v1::ComputeJacobianRequest* request,
      v1::ComputeJacobianResponse* response) override;
  grpc::ServerUnaryReactor* ForwardMotion(
      grpc::CallbackServerContext* ctx, const v1::ForwardMotionRequest* request,
      v1::ForwardMotionResponse* response) override;
  grpc::ServerUnaryReactor* InverseMotion(
      grpc::CallbackServerContext* ctx, const v1::InverseMotionRequest* request,
      v1::InverseMotionResponse* response) override;
  grpc::ServerUnaryReactor* BatchForwardKinematics(
      grpc::CallbackServerContext* ctx,
      const v1::BatchForwardKinematicsRequest* request,
      v1::BatchForwardKinematicsResponse* response) override;
  grpc::ServerUnaryReactor* BatchInverseKinematics(
      grpc::CallbackServerContext* ctx,
      const v1::BatchInverseKinematicsRequest* request,
      v1::BatchInverseKinematicsResponse* response) override;
  grpc::ServerBidiReactor<v1::StreamInverseKinematicsRequest,
                          v1::StreamInverseKinematicsResponse>*
  StreamInverseKinematics(grpc::CallbackServerContext* ctx) override;

 private:
  ServiceContext sc_;
};

class WorkspaceServiceImpl final
    : public v1::WorkspaceService::CallbackService {
 public:
  explicit WorkspaceServiceImpl(ServiceContext context)
      : sc_(ForService(context, v1::WorkspaceService::service_full_name())) {}
  grpc::ServerUnaryReactor* CheckReachability(
      grpc::CallbackServerContext* ctx,
      const v1::CheckReachabilityRequest* request,
      v1::CheckReachabilityResponse* response) override;
  grpc::ServerUnaryReactor* GetWorkspaceBoundary(
      grpc::CallbackServerContext* ctx,
      const v1::GetWorkspaceBoundaryRequest* request,
      v1::GetWorkspaceBoundaryResponse* response) override;
  grpc::ServerUnaryReactor* GetWorkspaceExtremes(
      grpc::CallbackServerContext* ctx,
      const v1::GetWorkspaceExtremesRequest* request,
      v1::GetWorkspaceExtremesResponse* response) override;
  grpc::ServerUnaryReactor* GetInscribedRectangle(
      grpc::CallbackServerContext* ctx,
      const v1::GetInscribedRectangleRequest* request,
      v1::GetInscribedRectangleResponse* response) override;
  grpc::ServerUnaryReactor* SampleWorkspaceGrid(
      grpc::CallbackServerContext* ctx,
      const v1::SampleWorkspaceGridRequest* request,
      v1::SampleWorkspaceGridResponse* response) override;
  grpc::ServerUnaryReactor* CheckSegment(
      grpc::CallbackServerContext* ctx, const v1::CheckSegmentRequest* request,
      v1::CheckSegmentResponse* response) override;
  grpc::ServerUnaryReactor* CheckArc(grpc::CallbackServerContext* ctx,
                                     const v1::CheckArcRequest* request,
                                     v1::CheckArcResponse* response) override;

 private:
  ServiceContext sc_;
};

namespace internal {
class Ticker;
}

// Declares a unary handler of the callback API (MotionService, CellService).
#define D2DELTA_UNARY(Method)                                          \
  grpc::ServerUnaryReactor* Method(grpc::CallbackServerContext* ctx,   \
                                   const v1::Method##Request* request, \
                                   v1::Method##Response* response) override;

/// Motion execution (motion_service.proto). Needs sc.motion.
class MotionServiceImpl final : public v1::MotionService::CallbackService {
 public:
  /// @pre ticker outlives this and every call it serves.
  MotionServiceImpl(ServiceContext context, internal::Ticker* ticker)
      : sc_(ForService(context, v1::MotionService::service_full_name())),
        ticker_(ticker) {}

  D2DELTA_UNARY(AcquireLease)
  D2DELTA_UNARY(RenewLease)
  D2DELTA_UNARY(ReleaseLease)
  D2DELTA_UNARY(Enable)
  D2DELTA_UNARY(Disable)
  D2DELTA_UNARY(ResetFaults)
  D2DELTA_UNARY(MoveJoints)
  D2DELTA_UNARY(MoveLinear)
  D2DELTA_UNARY(MoveArc)
  D2DELTA_UNARY(MovePath)
  D2DELTA_UNARY(PlanMotion)
  D2DELTA_UNARY(Stop)
  D2DELTA_UNARY(WaitMotion)
  D2DELTA_UNARY(GetMotion)
  D2DELTA_UNARY(GetExecutionRecord)
  D2DELTA_UNARY(SetSpeedOverride)
  D2DELTA_UNARY(CancelMotion)
  D2DELTA_UNARY(TakeOverLease)
  D2DELTA_UNARY(StartJog)
  D2DELTA_UNARY(UpdateJog)
  D2DELTA_UNARY(EndJog)
  D2DELTA_UNARY(ListMotions)
  D2DELTA_UNARY(GetRobotState)
  grpc::ServerWriteReactor<v1::WatchMotionResponse>* WatchMotion(
      grpc::CallbackServerContext* ctx,
      const v1::WatchMotionRequest* request) override;
  grpc::ServerReadReactor<v1::JogRequest>* Jog(
      grpc::CallbackServerContext* ctx, v1::JogResponse* response) override;
  grpc::ServerWriteReactor<v1::StreamStateResponse>* StreamState(
      grpc::CallbackServerContext* ctx,
      const v1::StreamStateRequest* request) override;

 private:
  ServiceContext sc_;
  internal::Ticker* ticker_;
};

/// Fault injection into the simulated backend (served only when enabled).
class DebugServiceImpl final : public v1::DebugService::CallbackService {
 public:
  explicit DebugServiceImpl(ServiceContext context)
      : sc_(ForService(context, v1::DebugService::service_full_name())) {}
  grpc::ServerUnaryReactor* InjectFault(
      grpc::CallbackServerContext* ctx, const v1::InjectFaultRequest* request,
      v1::InjectFaultResponse* response) override;
  grpc::ServerUnaryReactor* DelayReplies(
      grpc::CallbackServerContext* ctx, const v1::DelayRepliesRequest* request,
      v1::DelayRepliesResponse* response) override;

 private:
  ServiceContext sc_;
};

class CellStore;

/// Taught points, work frames, tool offset (cell_service.proto). Needs
/// sc.motion (current pose, moving or not).
class CellServiceImpl final : public v1::CellService::CallbackService {
 public:
  /// @pre store outlives this and every call it serves.
  CellServiceImpl(ServiceContext context, CellStore* store)
      : sc_(ForService(context, v1::CellService::service_full_name())),
        store_(store) {}

  D2DELTA_UNARY(CreateTaughtPoint)
  D2DELTA_UNARY(GetTaughtPoint)
  D2DELTA_UNARY(ListTaughtPoints)
  D2DELTA_UNARY(RenameTaughtPoint)
  D2DELTA_UNARY(DeleteTaughtPoint)
  D2DELTA_UNARY(CreateWorkFrame)
  D2DELTA_UNARY(ListWorkFrames)
  D2DELTA_UNARY(DeleteWorkFrame)
  D2DELTA_UNARY(GetToolOffset)
  D2DELTA_UNARY(UpdateToolOffset)
#undef D2DELTA_UNARY

 private:
  ServiceContext sc_;
  CellStore* store_;
};

class GeometryVersions;
class CalibrationJobs;

/// Calibration jobs, and applying and rolling back calibrated geometries
/// (calibration_service.proto).
class CalibrationServiceImpl final
    : public v1::CalibrationService::CallbackService {
 public:
  /// @pre versions, jobs, ticker and context.motion outlive this.
  CalibrationServiceImpl(ServiceContext context, GeometryVersions* versions,
                         CalibrationJobs* jobs, internal::Ticker* ticker)
      : sc_(ForService(context, v1::CalibrationService::service_full_name())),
        versions_(versions),
        jobs_(jobs),
        ticker_(ticker) {}
  grpc::ServerUnaryReactor* CreateCalibrationJob(
      grpc::CallbackServerContext* ctx,
      const v1::CreateCalibrationJobRequest* request,
      v1::CreateCalibrationJobResponse* response) override;
  grpc::ServerUnaryReactor* GetCalibrationJob(
      grpc::CallbackServerContext* ctx,
      const v1::GetCalibrationJobRequest* request,
      v1::GetCalibrationJobResponse* response) override;
  grpc::ServerUnaryReactor* ListCalibrationJobs(
      grpc::CallbackServerContext* ctx,
      const v1::ListCalibrationJobsRequest* request,
      v1::ListCalibrationJobsResponse* response) override;
  grpc::ServerUnaryReactor* CancelCalibrationJob(
      grpc::CallbackServerContext* ctx,
      const v1::CancelCalibrationJobRequest* request,
      v1::CancelCalibrationJobResponse* response) override;
  grpc::ServerWriteReactor<v1::WatchCalibrationJobResponse>*
  WatchCalibrationJob(grpc::CallbackServerContext* ctx,
                      const v1::WatchCalibrationJobRequest* request) override;
  grpc::ServerUnaryReactor* ApplyCalibration(
      grpc::CallbackServerContext* ctx,
      const v1::ApplyCalibrationRequest* request,
      v1::ApplyCalibrationResponse* response) override;
  grpc::ServerUnaryReactor* RollbackCalibration(
      grpc::CallbackServerContext* ctx,
      const v1::RollbackCalibrationRequest* request,
      v1::RollbackCalibrationResponse* response) override;
  grpc::ServerUnaryReactor* ListCalibrations(
      grpc::CallbackServerContext* ctx,
      const v1::ListCalibrationsRequest* request,
      v1::ListCalibrationsResponse* response) override;

 private:
  ServiceContext sc_;
  GeometryVersions* versions_;
  CalibrationJobs* jobs_;
  internal::Ticker* ticker_;
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_SERVICES_H_
