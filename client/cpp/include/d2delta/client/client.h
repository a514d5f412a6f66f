#ifndef D2DELTA_CLIENT_CLIENT_H_
#define D2DELTA_CLIENT_CLIENT_H_

/// @file
/// The C++ client of d2deltad: one typed method per RPC, each returning
/// absl::StatusOr of the response message. A gRPC error becomes an
/// absl::Status with the same code and message; the server's ErrorInfo
/// reason, field and metadata are kept as payloads: ReasonOf(status) gives
/// the reason as the API's enum (v1::ERROR_REASON_LEASE_HELD, ...),
/// util::ErrorField() and util::ErrorMetadata() (d2delta/util/error_info.h)
/// the rest (docs/api.md "Errors").
///
/// Motion conveniences mirror the Python client (d2delta/_motion.py):
///
///     absl::StatusOr<std::unique_ptr<Lease>> lease = c.TakeLease("me@cell3");
///     c.Enable();
///     c.Move(LineTo(20, -155));                 // waits until it ends
///     MoveOptions fast;
///     fast.limits.set_tool_speed_mm_per_s(100);
///     absl::StatusOr<v1::MotionStatus> m =
///         c.Move(Circle(0, -155, 20, 0, 2), fast);
///     // record_csv.h:
///     WriteRecordCsv(*c.Record(m->motion_id()), "circle.csv");
///
/// Moves wait for their end by default and fail with ABORTED (the outcome
/// and end reason in the message) when the motion does not succeed.
///
/// Cartesian targets are TCP positions (point o plus the tool offset) in the
/// move's work frame (`frame`; empty: the robot frame); taught points, work
/// frames and the tool offset are CellService's (cell_service.proto):
///
///     v1::LinearMove in_tray = LineTo(5, 2);
///     in_tray.set_frame("tray");
///     c.Move(in_tray);
///     c.Move(JointsToPoint("home"));

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "d2delta/v1/calibration_service.grpc.pb.h"
#include "d2delta/v1/cell_service.grpc.pb.h"
#include "d2delta/v1/debug_service.grpc.pb.h"
#include "d2delta/v1/error_reason.pb.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"
#include "d2delta/v1/robot_service.grpc.pb.h"
#include "d2delta/v1/workspace_service.grpc.pb.h"

namespace d2delta::client {

struct ClientOptions {
  /// host:port of d2deltad.
  std::string target = "127.0.0.1:50051";
  /// Deadline of every call (for a move: the deadline to start).
  absl::Duration timeout = absl::Seconds(10);
  /// Sent with every call as "authorization: Bearer TOKEN" when the server
  /// has authentication on (docs/security.md). Empty: none.
  std::string token;
  /// TLS instead of plaintext. Also implied by any tls_* file below.
  bool tls = false;
  /// PEM CA bundle the server's certificate must verify against; empty:
  /// the system's roots.
  std::string tls_ca_file;
  /// The client's certificate and key (PEM), for servers that ask for one
  /// (mutual TLS). Both or neither.
  std::string tls_cert_file;
  std::string tls_key_file;
  /// The name checked against the server's certificate, when it differs
  /// from the target's host (an IP address, a tunnel).
  std::string tls_server_name;
};

/// The channel `options` describe: plaintext or TLS, and the token added to
/// every call by an interceptor. Connection is lazy.
/// @return NOT_FOUND naming a TLS file that cannot be read,
/// INVALID_ARGUMENT for a certificate without its key.
absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const ClientOptions& options);

/// grpc::Status -> absl::Status, keeping code, message and the details'
/// ErrorInfo reason and field.
absl::Status FromGrpcStatus(const grpc::Status& status);

/// The reason the server gave for a failed call (its ErrorInfo), as the
/// API's enum; ERROR_REASON_UNSPECIFIED for none (statuses of the gRPC
/// library itself, or made by the client).
v1::ErrorReason ReasonOf(const absl::Status& status);
/// "LEASE_HELD" for v1::ERROR_REASON_LEASE_HELD: the ErrorInfo.reason text.
std::string ReasonName(v1::ErrorReason reason);

/// IEC 60204-1 stop category 0, 1 or 2 as the API's StopCategory (whose
/// wire numbers are not the category numbers). @return INVALID_ARGUMENT
/// for another number.
absl::StatusOr<v1::StopCategory> StopCategoryOf(int category);

/// Builders of the moves (for Client::Move and Client::Plan).
v1::JointMove JointsTo(double theta1_rad, double theta4_rad);
v1::LinearMove LineTo(double x_mm, double y_mm);
/// To a taught point (CellService): its joints, or a line to its point o.
v1::JointMove JointsToPoint(const std::string& point_id);
v1::LinearMove LineToPoint(const std::string& point_id);
/// An arc about the centre from where the tool is, by a signed sweep
/// (counter-clockwise positive).
v1::ArcMove Arc(double center_x_mm, double center_y_mm, double sweep_rad);
/// A circle as specified; the tool must be at its start point (within 1 um).
/// Negative turns run clockwise.
v1::ArcMove Circle(double center_x_mm, double center_y_mm, double radius_mm,
                   double start_angle_rad = 0.0, double turns = 1.0);
/// Straight lines from where the tool is through the waypoints (x_mm, y_mm),
/// inner corners rounded by `blend_mm` (0: sharp, the motion stops there).
v1::PathMove PathThrough(
    const std::vector<std::pair<double, double>>& waypoints_mm,
    double blend_mm = 0.0);

/// "MOTION_OUTCOME_SUCCEEDED" -> "SUCCEEDED"; likewise for the states.
std::string ShortName(v1::MotionOutcome outcome);
std::string ShortName(v1::ControllerState state);

/// OK when the motion succeeded, else ABORTED "motion ID OUTCOME: reason"
/// (the Python client's error).
absl::Status OutcomeStatus(const v1::MotionStatus& motion);

struct MoveOptions {
  /// Unset fields take the configured limits.
  v1::MotionLimits limits;
  /// Stop a running motion (it reports PREEMPTED) and start from there.
  bool preempt = false;
  /// Wait for the end, and fail (ABORTED) unless the motion succeeded;
  /// false: return as soon as it has started.
  bool wait = true;
  /// Deadline of that wait.
  absl::Duration wait_timeout = absl::Hours(1);
};

struct PlanOptions {
  /// Unset fields take the configured limits.
  v1::MotionLimits limits;
  /// Plan from these joints instead of the current position.
  std::optional<v1::JointAngles> start;
  /// Spacing of the returned samples; zero: none.
  absl::Duration sample_interval = absl::Milliseconds(10);
};

class Client;

/// The motion lease, kept alive by a heartbeat thread (RenewLease every
/// ttl / 3). Destroying it releases the lease, which stops a running
/// motion. Must not outlive its Client.
class Lease {
 public:
  ~Lease();
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;

  const v1::Lease& info() const { return info_; }
  const std::string& lease_id() const { return info_.lease_id(); }
  /// OK while the heartbeat runs; its error once it gave up (the lease
  /// lapsed or the server went away).
  ///
  /// The heartbeat renews every ttl/3. A renewal that fails with
  /// DEADLINE_EXCEEDED or UNAVAILABLE (a slow or restarting server, a
  /// stalled machine) is retried until the lease would lapse, and each
  /// attempt may take all the time the lease has left: one slow call does
  /// not lose a lease that is still live. Any other error (FAILED_PRECONDITION:
  /// the lease lapsed or is someone else's) ends it at once.
  absl::Status heartbeat_status() const;
  /// Renewal attempts that failed and were retried (diagnostics).
  int renewal_retries() const;
  /// Stops the heartbeat (cancelling a renewal in flight) and gives the
  /// lease up (a running motion stops). Idempotent; a lease that already
  /// lapsed is not an error.
  void Release();

 private:
  friend class Client;
  using SteadyTime = std::chrono::steady_clock::time_point;
  /// `requested_at`: when the AcquireLease call was sent (the server's ttl
  /// runs from later than that).
  Lease(Client* client, v1::Lease info, SteadyTime requested_at);
  void Beat(std::chrono::nanoseconds ttl, SteadyTime renewed);

  Client* const client_;
  const v1::Lease info_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;
  bool released_ = false;
  absl::Status heartbeat_status_;
  int renewal_retries_ = 0;
  /// The renewal in flight, for Release() to cancel; guarded by mu_.
  grpc::ClientContext* renewal_ = nullptr;
  std::thread thread_;
};

/// A live StreamState call. Read() blocks for the next state; Cancel() may
/// be called from any thread (a signal watcher) and ends the stream.
class StateStream {
 public:
  ~StateStream();
  StateStream(const StateStream&) = delete;
  StateStream& operator=(const StateStream&) = delete;

  /// The next state; false once the stream has ended (then call Finish()).
  bool Read(v1::RobotState* state);
  void Cancel();
  /// How the stream ended: OK when by Cancel(). Call once.
  absl::Status Finish();

 private:
  friend class Client;
  StateStream(v1::MotionService::Stub& stub,
              const v1::StreamStateRequest& request);

  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReader<v1::StreamStateResponse>> reader_;
  std::atomic<bool> cancelled_{false};
  bool finished_ = false;
};

/// A live Jog call (client-streaming; docs/operating.md). The robot moves
/// only while the stream is fed: Send() at least every jog timeout (200 ms
/// by default; 50 ms is a good period) re-arms the server's deadman.
/// Finish() half-closes: the server brakes to rest and answers.
class JogStream {
 public:
  ~JogStream();
  JogStream(const JogStream&) = delete;
  JogStream& operator=(const JogStream&) = delete;

  /// The wanted velocity of both axes, fractions of the jog limit in
  /// [-1, 1]. Thread-safe. @return false once the server has ended the
  /// call (then Finish() says why).
  bool Send(double axis1_fraction, double axis2_fraction);
  /// Half-closes and waits for the answer: OK with the JogResponse after
  /// braking to rest; ABORTED when the deadman, a stop, a lease lapse or a
  /// fault ended the jog; FAILED_PRECONDITION when it could not start.
  /// Call once.
  absl::StatusOr<v1::JogResponse> Finish();
  /// Ends the call at once (the server brakes the robot to rest).
  void Cancel();

 private:
  friend class Client;
  JogStream(v1::MotionService::Stub& stub, const v1::JogRequest& first);

  grpc::ClientContext context_;
  v1::JogResponse response_;
  std::unique_ptr<grpc::ClientWriter<v1::JogRequest>> writer_;
  std::mutex mu_;
  bool open_ = true;
  bool finished_ = false;
};

class Client {
 public:
  /// Creates a channel (connection is lazy; the first call connects).
  /// @throws std::invalid_argument when MakeChannel fails (a TLS file
  /// cannot be read); call MakeChannel first to get a Status instead.
  explicit Client(const ClientOptions& options);
  /// On a channel of the caller's (MakeChannel, or a custom one).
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

  /// MotionService, one method per RPC.
  absl::StatusOr<v1::AcquireLeaseResponse> AcquireLease(
      const v1::AcquireLeaseRequest& request);
  absl::StatusOr<v1::RenewLeaseResponse> RenewLease(
      const v1::RenewLeaseRequest& request);
  absl::StatusOr<v1::ReleaseLeaseResponse> ReleaseLease(
      const v1::ReleaseLeaseRequest& request);
  absl::StatusOr<v1::EnableResponse> Enable(const v1::EnableRequest& request);
  absl::StatusOr<v1::DisableResponse> Disable(
      const v1::DisableRequest& request);
  absl::StatusOr<v1::ResetFaultsResponse> ResetFaults(
      const v1::ResetFaultsRequest& request);
  absl::StatusOr<v1::MoveJointsResponse> MoveJoints(
      const v1::MoveJointsRequest& request);
  absl::StatusOr<v1::MoveLinearResponse> MoveLinear(
      const v1::MoveLinearRequest& request);
  absl::StatusOr<v1::MoveArcResponse> MoveArc(
      const v1::MoveArcRequest& request);
  absl::StatusOr<v1::MovePathResponse> MovePath(
      const v1::MovePathRequest& request);
  absl::StatusOr<v1::PlanMotionResponse> PlanMotion(
      const v1::PlanMotionRequest& request);
  absl::StatusOr<v1::StopResponse> Stop(const v1::StopRequest& request);
  /// WaitMotion has its own deadline: a motion may outlast the call timeout.
  absl::StatusOr<v1::WaitMotionResponse> WaitMotion(
      const v1::WaitMotionRequest& request, absl::Duration timeout);
  absl::StatusOr<v1::GetMotionResponse> GetMotion(
      const v1::GetMotionRequest& request);
  absl::StatusOr<v1::CancelMotionResponse> CancelMotion(
      const v1::CancelMotionRequest& request);
  absl::StatusOr<v1::ListMotionsResponse> ListMotions(
      const v1::ListMotionsRequest& request);
  absl::StatusOr<v1::GetRobotStateResponse> GetRobotState(
      const v1::GetRobotStateRequest& request);
  absl::StatusOr<v1::GetExecutionRecordResponse> GetExecutionRecord(
      const v1::GetExecutionRecordRequest& request);
  /// A live state stream (no deadline; Cancel() ends it).
  absl::StatusOr<v1::SetSpeedOverrideResponse> SetSpeedOverride(
      const v1::SetSpeedOverrideRequest& request);
  /// Starts a jog with the held lease and its first command. The stream
  /// reports a refusal (lease, state) at Finish() (or Send() returns false).
  std::unique_ptr<JogStream> Jog(v1::JogMode mode, const std::string& frame,
                                 double axis1_fraction, double axis2_fraction);
  /// The speed override in percent with the held lease (if any; lowering
  /// needs none).
  absl::Status SetSpeedOverride(double percent);
  std::unique_ptr<StateStream> StreamState(
      const v1::StreamStateRequest& request);
  /// DebugService (simulated backend only).
  absl::StatusOr<v1::InjectFaultResponse> InjectFault(
      const v1::InjectFaultRequest& request);

  // Calibration (calibration_service.proto).
  absl::StatusOr<v1::ApplyCalibrationResponse> ApplyCalibration(
      const v1::ApplyCalibrationRequest& request);
  absl::StatusOr<v1::RollbackCalibrationResponse> RollbackCalibration(
      const v1::RollbackCalibrationRequest& request);
  absl::StatusOr<v1::ListCalibrationsResponse> ListCalibrations(
      const v1::ListCalibrationsRequest& request = {});
  absl::StatusOr<v1::CreateCalibrationJobResponse> CreateCalibrationJob(
      const v1::CreateCalibrationJobRequest& request);
  absl::StatusOr<v1::GetCalibrationJobResponse> GetCalibrationJob(
      const v1::GetCalibrationJobRequest& request);
  absl::StatusOr<v1::ListCalibrationJobsResponse> ListCalibrationJobs(
      const v1::ListCalibrationJobsRequest& request = {});
  absl::StatusOr<v1::CancelCalibrationJobResponse> CancelCalibrationJob(
      const v1::CancelCalibrationJobRequest& request);
  /// Follows job `name` to its end (WatchCalibrationJob), calling
  /// `on_update` (may be empty) with every message, the last included.
  /// @return the final job with the full report (view FULL), or the call's
  ///   error (DEADLINE_EXCEEDED after `timeout`; the job keeps running).
  absl::StatusOr<v1::CalibrationJob> WatchCalibrationJob(
      const std::string& name,
      const std::function<void(const v1::CalibrationJob&)>& on_update = {},
      absl::Duration timeout = absl::Hours(1));

  // Cell: taught points, work frames, tool offset (cell_service.proto).
  absl::StatusOr<v1::CreateTaughtPointResponse> CreateTaughtPoint(
      const v1::CreateTaughtPointRequest& request);
  absl::StatusOr<v1::GetTaughtPointResponse> GetTaughtPoint(
      const v1::GetTaughtPointRequest& request);
  absl::StatusOr<v1::ListTaughtPointsResponse> ListTaughtPoints(
      const v1::ListTaughtPointsRequest& request = {});
  absl::StatusOr<v1::RenameTaughtPointResponse> RenameTaughtPoint(
      const v1::RenameTaughtPointRequest& request);
  absl::StatusOr<v1::DeleteTaughtPointResponse> DeleteTaughtPoint(
      const v1::DeleteTaughtPointRequest& request);
  absl::StatusOr<v1::CreateWorkFrameResponse> CreateWorkFrame(
      const v1::CreateWorkFrameRequest& request);
  absl::StatusOr<v1::ListWorkFramesResponse> ListWorkFrames(
      const v1::ListWorkFramesRequest& request = {});
  absl::StatusOr<v1::DeleteWorkFrameResponse> DeleteWorkFrame(
      const v1::DeleteWorkFrameRequest& request);
  absl::StatusOr<v1::GetToolOffsetResponse> GetToolOffset(
      const v1::GetToolOffsetRequest& request = {});
  absl::StatusOr<v1::UpdateToolOffsetResponse> UpdateToolOffset(
      const v1::UpdateToolOffsetRequest& request);

  /// Conveniences for the common calls.
  absl::StatusOr<v1::ForwardKinematicsResponse> Fk(double theta1_rad,
                                                   double theta4_rad);
  absl::StatusOr<v1::InverseKinematicsResponse> Ik(double x_mm, double y_mm);

  /// Motion conveniences (the Python client's). Takes the lease (`ttl`
  /// unset: the server's default, 500 ms) and starts its heartbeat; until
  /// it is released, Enable(), ResetFaults() and Move() carry it.
  absl::StatusOr<std::unique_ptr<Lease>> TakeLease(
      const std::string& holder,
      std::optional<absl::Duration> ttl = std::nullopt);
  /// The lease id the conveniences send ("" while none is held).
  std::string lease_id() const;
  /// Powers the drives (bumpless); the state once IDLE.
  absl::StatusOr<v1::RobotState> Enable();
  /// Category 1 stop (no lease needed).
  absl::Status Disable();
  /// Clears latched faults; the state once DISABLED.
  absl::StatusOr<v1::RobotState> ResetFaults();
  /// Starts a move with the held lease; see MoveOptions::wait.
  absl::StatusOr<v1::MotionStatus> Move(const v1::JointMove& move,
                                        const MoveOptions& options = {});
  absl::StatusOr<v1::MotionStatus> Move(const v1::LinearMove& move,
                                        const MoveOptions& options = {});
  absl::StatusOr<v1::MotionStatus> Move(const v1::ArcMove& move,
                                        const MoveOptions& options = {});
  absl::StatusOr<v1::MotionStatus> Move(const v1::PathMove& move,
                                        const MoveOptions& options = {});
  /// Dry run (no lease): duration, peaks, margins, binding limits, samples.
  absl::StatusOr<v1::PlanMotionResponse> Plan(const v1::JointMove& move,
                                              const PlanOptions& options = {});
  absl::StatusOr<v1::PlanMotionResponse> Plan(const v1::LinearMove& move,
                                              const PlanOptions& options = {});
  absl::StatusOr<v1::PlanMotionResponse> Plan(const v1::ArcMove& move,
                                              const PlanOptions& options = {});
  absl::StatusOr<v1::PlanMotionResponse> Plan(const v1::PathMove& move,
                                              const PlanOptions& options = {});
  /// Stops now: category 0 (power off), 1 (stop, then off), 2 (stop).
  /// @return INVALID_ARGUMENT for another category.
  absl::StatusOr<v1::StopResponse> Stop(int category = 2);
  /// Waits until the motion ends; with `check`, ABORTED unless it
  /// succeeded (OutcomeStatus), else the status whatever happened.
  absl::StatusOr<v1::MotionStatus> Wait(uint64_t motion_id,
                                        absl::Duration timeout = absl::Hours(1),
                                        bool check = true);
  absl::StatusOr<v1::MotionStatus> Motion(uint64_t motion_id);
  /// The RobotState now (GetRobotState), its `tcp` in work frame `frame`
  /// ("": the robot frame; unknown: NOT_FOUND).
  absl::StatusOr<v1::RobotState> State(const std::string& frame = "");
  /// Planned and measured trace of a recent motion.
  absl::StatusOr<v1::GetExecutionRecordResponse> Record(uint64_t motion_id);

  v1::KinematicsService::Stub& kinematics_stub() { return *kinematics_; }
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }

 private:
  friend class Lease;

  template <typename Stub, typename Request, typename Response>
  absl::StatusOr<Response> Call(
      Stub& stub,
      grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                   Response*),
      const Request& request, absl::Duration timeout);
  template <typename Stub, typename Request, typename Response>
  absl::StatusOr<Response> Call(
      Stub& stub,
      grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                   Response*),
      const Request& request) {
    return Call(stub, method, request, timeout_);
  }
  template <typename Response>
  absl::StatusOr<v1::MotionStatus> Started(
      const absl::StatusOr<Response>& started, const MoveOptions& options);
  /// The heartbeat's call, on the caller's context (its deadline, and
  /// TryCancel from Release()).
  absl::Status Renew(const std::string& lease_id, grpc::ClientContext* context);
  /// Clears lease_id() if it is `lease_id`.
  void ForgetLease(const std::string& lease_id);

  std::shared_ptr<grpc::Channel> channel_;
  absl::Duration timeout_;
  std::unique_ptr<v1::RobotService::Stub> robot_;
  std::unique_ptr<v1::KinematicsService::Stub> kinematics_;
  std::unique_ptr<v1::WorkspaceService::Stub> workspace_;
  std::unique_ptr<v1::MotionService::Stub> motion_;
  std::unique_ptr<v1::DebugService::Stub> debug_;
  std::unique_ptr<v1::CalibrationService::Stub> calibration_;
  std::unique_ptr<v1::CellService::Stub> cell_;
  /// Guards lease_id_ (a pointer, so that a Client stays movable).
  std::unique_ptr<std::mutex> lease_mu_ = std::make_unique<std::mutex>();
  std::string lease_id_;
};

}  // namespace d2delta::client

#endif  // D2DELTA_CLIENT_CLIENT_H_
