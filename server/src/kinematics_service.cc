#include <memory>
#include <vector>

#include "absl/strings/str_cat.h"
#include "d2delta/core/batch_kinematics.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "reactors.h"
#include "unary.h"

namespace d2delta::server {
namespace {

// Columns x and y (or theta1 and theta4) must be equally long, non-empty and
// within the configured batch limit.
absl::Status CheckColumns(int a_size, int b_size, const char* a, const char* b,
                          int max_points) {
  if (a_size != b_size) {
    return InvalidField(
        b, absl::StrCat(b, " has ", b_size, " values but ", a, " has ", a_size,
                        "; the columns must be equally long"));
  }
  if (a_size == 0) {
    return InvalidField(a, absl::StrCat(a,
                                        " is empty: a batch needs at "
                                        "least one point"));
  }
  if (a_size > max_points) {
    return InvalidField(
        a, absl::StrCat(a, " has ", a_size, " points, more than the limit of ",
                        max_points, " (limits.max_batch_points)"));
  }
  return absl::OkStatus();
}

// Checked IK of columns x_mm/y_mm into theta1_rad/theta4_rad/statuses; shared
// by the batch call and the stream.
template <typename Request, typename Response>
absl::Status BatchIk(const core::RobotGeometry& g, int max_points,
                     const Request& request, Response* response) {
  const int n = request.x_mm_size();
  if (absl::Status s =
          CheckColumns(n, request.y_mm_size(), "x_mm", "y_mm", max_points);
      !s.ok()) {
    return s;
  }
  // Straight from the request's packed columns into the response's: large
  // temporaries would be fresh pages (page faults) on every call.
  response->mutable_theta1_rad()->Resize(n, 0.0);
  response->mutable_theta4_rad()->Resize(n, 0.0);
  thread_local std::vector<core::BatchStatus> status;
  status.resize(n);
  if (absl::Status s = core::InverseKinematicsBatch(
          g, absl::MakeConstSpan(request.x_mm().data(), n),
          absl::MakeConstSpan(request.y_mm().data(), n),
          absl::MakeSpan(response->mutable_theta1_rad()->mutable_data(), n),
          absl::MakeSpan(response->mutable_theta4_rad()->mutable_data(), n),
          absl::MakeSpan(status.data(), n));
      !s.ok()) {
    return s;
  }
  response->mutable_statuses()->Resize(n, 0);
  int* st = response->mutable_statuses()->mutable_data();
  for (int i = 0; i < n; ++i) st[i] = ToProto(status[i]);
  return absl::OkStatus();
}

// One reactor per stream: reads a chunk, answers it, reads the next. The
// geometry snapshot is taken once, so a stream sees one geometry throughout.
class StreamIkReactor final
    : public grpc::ServerBidiReactor<v1::StreamInverseKinematicsRequest,
                                     v1::StreamInverseKinematicsResponse> {
 public:
  StreamIkReactor(const grpc::CallbackServerContext* ctx,
                  const ServiceContext& sc, StreamBudget::Ticket ticket)
      : sc_(sc),
        geometry_(sc.geometry->Get()),
        ticket_(std::move(ticket)),
        record_(ctx, sc, "StreamInverseKinematics") {
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {  // the client closed its side: done
      Finish(grpc::Status::OK);
      return;
    }
    response_.Clear();
    const absl::Status s = BatchIk(*geometry_, sc_.settings->max_batch_points,
                                   request_, &response_);
    if (!s.ok()) {
      record_.set_code(s.code());
      Finish(ToGrpcStatus(s));
      return;
    }
    StartWrite(&response_);
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      record_.set_code(absl::StatusCode::kCancelled);
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "stream write failed"));
      return;
    }
    StartRead(&request_);
  }

  void OnDone() override { delete this; }

 private:
  const ServiceContext& sc_;
  std::shared_ptr<const core::RobotGeometry> geometry_;
  StreamBudget::Ticket ticket_;
  internal::CallRecord record_;
  v1::StreamInverseKinematicsRequest request_;
  v1::StreamInverseKinematicsResponse response_;
};

}  // namespace

grpc::ServerUnaryReactor* KinematicsServiceImpl::ForwardKinematics(
    grpc::CallbackServerContext* ctx,
    const v1::ForwardKinematicsRequest* request,
    v1::ForwardKinematicsResponse* response) {
  return internal::Unary(
      ctx, sc_, "ForwardKinematics", *request, response, [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        absl::StatusOr<core::AssemblyMode> mode = FromProto(
            request->assembly_mode(), g->assembly_mode(), "assembly_mode");
        if (!mode.ok()) return mode.status();
        const core::JointAngles q = FromProto(request->joints());
        absl::StatusOr<core::Configuration> pose =
            core::ForwardKinematics(*g, q, *mode);
        if (!pose.ok()) return WithFieldPrefix(pose.status(), "joints");
        *response->mutable_configuration() = ToProto(*pose);
        const absl::Status limits = core::CheckJointLimits(*g, q);
        response->set_within_limits(limits.ok());
        if (!limits.ok())
          response->set_limit_violation(std::string(limits.message()));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* KinematicsServiceImpl::InverseKinematics(
    grpc::CallbackServerContext* ctx,
    const v1::InverseKinematicsRequest* request,
    v1::InverseKinematicsResponse* response) {
  return internal::Unary(
      ctx, sc_, "InverseKinematics", *request, response, [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        const core::ToolPoint tool = FromProto(request->tool());
        const v1::WorkingMode& wm = request->working_mode();
        const bool mode_set = wm.left() != v1::ELBOW_MODE_UNSPECIFIED ||
                              wm.right() != v1::ELBOW_MODE_UNSPECIFIED;
        absl::StatusOr<core::ElbowMode> left =
            FromProto(wm.left(), g->working_mode().left, "working_mode.left");
        if (!left.ok()) return left.status();
        absl::StatusOr<core::ElbowMode> right = FromProto(
            wm.right(), g->working_mode().right, "working_mode.right");
        if (!right.ok()) return right.status();
        auto add = [&](const core::IkSolution& s) {
          v1::IkSolution* out = response->add_solutions();
          *out->mutable_working_mode() = ToProto(s.working_mode);
          *out->mutable_joints() = ToProto(s.joints);
          out->set_assembly_mode(ToProto(s.assembly_mode));
          out->set_within_limits(s.within_limits);
        };
        if (request->all_solutions()) {
          if (mode_set) {
            return InvalidField("working_mode",
                                "working_mode must be unset when all_solutions "
                                "is true");
          }
          absl::StatusOr<core::AllIkSolutions> all =
              core::InverseKinematicsAll(*g, tool);
          if (!all.ok()) return WithFieldPrefix(all.status(), "tool");
          for (int i = 0; i < all->count; ++i) add(all->solutions[i]);
          return absl::OkStatus();
        }
        if (!mode_set) {
          absl::StatusOr<core::JointAngles> q =
              core::InverseKinematics(*g, tool);
          if (!q.ok()) return WithFieldPrefix(q.status(), "tool");
          add({g->working_mode(), *q, g->assembly_mode(), true});
          return absl::OkStatus();
        }
        const core::WorkingMode mode = {*left, *right};
        absl::StatusOr<core::JointAngles> q =
            core::InverseKinematics(*g, tool, mode);
        if (!q.ok()) return WithFieldPrefix(q.status(), "tool");
        add({mode, *q, core::ConfigurationOf(*g, *q, tool).assembly_mode,
             core::CheckJointLimits(*g, *q).ok()});
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* KinematicsServiceImpl::ComputeJacobian(
    grpc::CallbackServerContext* ctx, const v1::ComputeJacobianRequest* request,
    v1::ComputeJacobianResponse* response) {
  return internal::Unary(
      ctx, sc_, "ComputeJacobian", *request, response, [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        absl::StatusOr<core::SingularityMargins> margins = FromProto(
            request->margins(), sc_.settings->default_margins, "margins");
        if (!margins.ok()) return margins.status();
        absl::StatusOr<core::Configuration> pose =
            core::ForwardKinematics(*g, FromProto(request->joints()));
        if (!pose.ok()) return WithFieldPrefix(pose.status(), "joints");
        *response->mutable_configuration() = ToProto(*pose);
        const core::ConstraintJacobians j =
            core::ComputeConstraintJacobians(*g, *pose);
        *response->mutable_j_o_mm() = ToProto(j.j_o_mm);
        *response->mutable_j_q_mm2_per_rad() = ToProto(j.j_q_mm2_per_rad);
        absl::StatusOr<core::Matrix2> tool = core::ToolJacobian(*g, *pose);
        if (tool.ok())
          *response->mutable_tool_jacobian_mm_per_rad() = ToProto(*tool);
        *response->mutable_singularity() =
            ToProto(core::MeasureSingularity(*g, *pose, *margins));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* KinematicsServiceImpl::ForwardMotion(
    grpc::CallbackServerContext* ctx, const v1::ForwardMotionRequest* request,
    v1::ForwardMotionResponse* response) {
  return internal::Unary(
      ctx, sc_, "ForwardMotion", *request, response, [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        absl::StatusOr<core::ToolMotion> m =
            core::ForwardMotion(*g, FromProto(request->joint_motion()));
        if (!m.ok()) return m.status();
        *response->mutable_tool_motion() = ToProto(*m);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* KinematicsServiceImpl::InverseMotion(
    grpc::CallbackServerContext* ctx, const v1::InverseMotionRequest* request,
    v1::InverseMotionResponse* response) {
  return internal::Unary(
      ctx, sc_, "InverseMotion", *request, response, [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        absl::StatusOr<core::JointMotion> m =
            core::InverseMotion(*g, FromProto(request->tool_motion()));
        if (!m.ok()) return m.status();
        *response->mutable_joint_motion() = ToProto(*m);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* KinematicsServiceImpl::BatchForwardKinematics(
    grpc::CallbackServerContext* ctx,
    const v1::BatchForwardKinematicsRequest* request,
    v1::BatchForwardKinematicsResponse* response) {
  return internal::Unary(
      ctx, sc_, "BatchForwardKinematics", *request, response,
      [&]() -> absl::Status {
        const auto g = sc_.geometry->Get();
        const int n = request->theta1_rad_size();
        if (absl::Status s =
                CheckColumns(n, request->theta4_rad_size(), "theta1_rad",
                             "theta4_rad", sc_.settings->max_batch_points);
            !s.ok()) {
          return s;
        }
        std::vector<core::JointAngles> joints(n);
        for (int i = 0; i < n; ++i) {
          joints[i] = {request->theta1_rad(i), request->theta4_rad(i)};
        }
        std::vector<core::ToolPoint> tools(n);
        std::vector<core::BatchStatus> status(n);
        if (absl::Status s = core::ForwardKinematicsBatch(
                *g, joints, absl::MakeSpan(tools), absl::MakeSpan(status));
            !s.ok()) {
          return s;
        }
        response->mutable_x_mm()->Resize(n, 0.0);
        response->mutable_y_mm()->Resize(n, 0.0);
        response->mutable_statuses()->Resize(n, 0);
        for (int i = 0; i < n; ++i) {
          response->set_x_mm(i, tools[i].x_mm);
          response->set_y_mm(i, tools[i].y_mm);
          response->set_statuses(i, ToProto(status[i]));
        }
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* KinematicsServiceImpl::BatchInverseKinematics(
    grpc::CallbackServerContext* ctx,
    const v1::BatchInverseKinematicsRequest* request,
    v1::BatchInverseKinematicsResponse* response) {
  return internal::Unary(ctx, sc_, "BatchInverseKinematics", *request, response,
                         [&]() -> absl::Status {
                           return BatchIk(*sc_.geometry->Get(),
                                          sc_.settings->max_batch_points,
                                          *request, response);
                         });
}

grpc::ServerBidiReactor<v1::StreamInverseKinematicsRequest,
                        v1::StreamInverseKinematicsResponse>*
KinematicsServiceImpl::StreamInverseKinematics(
    grpc::CallbackServerContext* ctx) {
  absl::StatusOr<internal::OpenedStream> opened =
      internal::OpenStream(ctx, sc_, "StreamInverseKinematics");
  if (!opened.ok()) {
    return new internal::Refused<
        grpc::ServerBidiReactor<v1::StreamInverseKinematicsRequest,
                                v1::StreamInverseKinematicsResponse>>(
        opened.status());
  }
  return new StreamIkReactor(ctx, sc_, std::move(opened->ticket));
}

}  // namespace d2delta::server
