// The cell service adapter: names, frames and poses in, CellStore calls,
// messages out. The store validates and persists; this file converts.

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "motion_convert.h"
#include "pagination.h"
#include "request_id.h"
#include "unary.h"

namespace d2delta::server {
namespace {

v1::TaughtPoint ToProto(const std::string& name, const TaughtPointRecord& p) {
  v1::TaughtPoint out;
  out.set_point_id(name);
  *out.mutable_joints() = server::ToProto(p.joints);
  *out.mutable_tool() = server::ToProto(p.tool);
  out.mutable_create_time()->set_seconds(p.create_unix_ns / 1'000'000'000);
  out.mutable_create_time()->set_nanos(
      static_cast<int32_t>(p.create_unix_ns % 1'000'000'000));
  return out;
}

v1::WorkFrame ToProto(const std::string& name, const core::WorkFrame& f) {
  v1::WorkFrame out;
  out.set_frame_id(name);
  out.set_x_mm(f.x_mm);
  out.set_y_mm(f.y_mm);
  out.set_rotation_rad(f.rotation_rad);
  return out;
}

// Frames and the tool offset change where Cartesian targets lead: not
// under a running motion.
absl::Status NotWhileMoving(MotionRuntime& rt, const char* what) {
  const core::ControllerState s = rt.controller().Snapshot().state;
  if (s == core::ControllerState::kMoving ||
      s == core::ControllerState::kStopping) {
    return util::Error(
        absl::FailedPreconditionError(
            absl::StrCat("cannot change ", what, " while a motion runs (state ",
                         core::ToString(s), "): stop it or wait for it first")),
        util::kReasonChangeUnderMotion,
        {{util::kMetaState, core::ToString(s)}});
  }
  return absl::OkStatus();
}

}  // namespace

grpc::ServerUnaryReactor* CellServiceImpl::CreateTaughtPoint(
    grpc::CallbackServerContext* ctx,
    const v1::CreateTaughtPointRequest* request,
    v1::CreateTaughtPointResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "CreateTaughtPoint", *request, response, /*persisted=*/true,
      [&]() -> absl::Status {
        std::shared_ptr<const core::RobotGeometry> g = sc_.geometry->Get();
        const std::shared_ptr<const CellData> cell = store_->Snapshot();
        TaughtPointRecord p;
        if (!request->frame().empty() &&
            request->pose_case() != v1::CreateTaughtPointRequest::kTcp) {
          return InvalidField("frame", "frame is only used with tcp");
        }
        switch (request->pose_case()) {
          case v1::CreateTaughtPointRequest::kJoints:
            p.joints = server::FromProto(request->joints());
            break;
          case v1::CreateTaughtPointRequest::kTcp: {
            if (absl::Status s = internal::FinitePoint("tcp", request->tcp());
                !s.ok()) {
              return s;
            }
            absl::StatusOr<core::WorkFrame> frame =
                cell->Frame("frame", request->frame());
            if (!frame.ok()) return frame.status();
            const core::ToolPoint o = core::ToolPointForTcp(
                *frame, cell->tool_offset, server::FromProto(request->tcp()));
            absl::StatusOr<core::JointAngles> q =
                core::InverseKinematics(*g, o);
            if (!q.ok()) {
              return WithFieldPrefix(
                  absl::Status(
                      q.status().code(),
                      absl::StrCat("tcp (", request->tcp().x_mm(), ", ",
                                   request->tcp().y_mm(), ") mm in ",
                                   request->frame().empty()
                                       ? std::string("the robot frame")
                                       : "frame " + request->frame(),
                                   ": ", q.status().message())),
                  "tcp");
            }
            p.joints = *q;
            break;
          }
          case v1::CreateTaughtPointRequest::POSE_NOT_SET: {
            const core::ControllerSnapshot s =
                sc_.motion->controller().Snapshot();
            if (!s.feedback_valid) {
              return util::WithErrorInfo(
                  absl::FailedPreconditionError(
                      "no pose given and the robot's feedback is lost: give "
                      "joints or tcp, or restore the feedback first"),
                  util::kReasonFeedbackLost);
            }
            p.joints = s.measured;
            break;
          }
        }
        if (!std::isfinite(p.joints.theta1_rad) ||
            !std::isfinite(p.joints.theta4_rad)) {
          return InvalidField("joints", "joints must be finite");
        }
        if (absl::Status s = core::CheckJointLimits(*g, p.joints); !s.ok()) {
          return WithFieldPrefix(s, "joints");
        }
        absl::StatusOr<core::Configuration> fk =
            core::ForwardKinematics(*g, p.joints);
        if (!fk.ok()) return WithFieldPrefix(fk.status(), "joints");
        p.tool = fk->tool;
        p.create_unix_ns = absl::ToUnixNanos(absl::Now());
        if (absl::Status s =
                store_->PutPoint(request->point_id(), p, request->replace());
            !s.ok()) {
          return s;
        }
        *response->mutable_point() = ToProto(request->point_id(), p);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::GetTaughtPoint(
    grpc::CallbackServerContext* ctx, const v1::GetTaughtPointRequest* request,
    v1::GetTaughtPointResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetTaughtPoint", *request, response, [&]() -> absl::Status {
        absl::StatusOr<TaughtPointRecord> p =
            store_->Snapshot()->Point("point_id", request->point_id());
        if (!p.ok()) return p.status();
        *response->mutable_point() = ToProto(request->point_id(), *p);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::ListTaughtPoints(
    grpc::CallbackServerContext* ctx,
    const v1::ListTaughtPointsRequest* request,
    v1::ListTaughtPointsResponse* response) {
  return internal::Unary(
      ctx, sc_, "ListTaughtPoints", *request, response, [&]() -> absl::Status {
        const std::shared_ptr<const CellData> cell = store_->Snapshot();
        std::string next;
        absl::StatusOr<std::vector<std::string>> page =
            internal::PageOfKeys(cell->points, request->page_size(),
                                 request->page_token(), "points", &next);
        if (!page.ok()) return page.status();
        for (const std::string& name : *page) {
          *response->add_points() = ToProto(name, cell->points.at(name));
        }
        response->set_next_page_token(next);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::RenameTaughtPoint(
    grpc::CallbackServerContext* ctx,
    const v1::RenameTaughtPointRequest* request,
    v1::RenameTaughtPointResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "RenameTaughtPoint", *request, response, /*persisted=*/true,
      [&]() -> absl::Status {
        absl::StatusOr<TaughtPointRecord> p =
            store_->RenamePoint(request->point_id(), request->new_point_id());
        if (!p.ok()) return p.status();
        *response->mutable_point() = ToProto(request->new_point_id(), *p);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::DeleteTaughtPoint(
    grpc::CallbackServerContext* ctx,
    const v1::DeleteTaughtPointRequest* request,
    v1::DeleteTaughtPointResponse* response) {
  return internal::UnaryOnce(ctx, sc_, "DeleteTaughtPoint", *request, response,
                             /*persisted=*/true, [&]() -> absl::Status {
                               return store_->DeletePoint(request->point_id());
                             });
}

grpc::ServerUnaryReactor* CellServiceImpl::CreateWorkFrame(
    grpc::CallbackServerContext* ctx, const v1::CreateWorkFrameRequest* request,
    v1::CreateWorkFrameResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "CreateWorkFrame", *request, response, /*persisted=*/true,
      [&]() -> absl::Status {
        const v1::WorkFrame& w = request->frame();
        const bool exists = store_->Snapshot()->frames.count(w.frame_id()) != 0;
        if (exists && request->replace()) {
          if (absl::Status s = NotWhileMoving(*sc_.motion, "a work frame");
              !s.ok()) {
            return s;
          }
        }
        const core::WorkFrame f{w.x_mm(), w.y_mm(), w.rotation_rad()};
        if (absl::Status s =
                store_->PutFrame(w.frame_id(), f, request->replace());
            !s.ok()) {
          return s;
        }
        *response->mutable_frame() = ToProto(w.frame_id(), f);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::ListWorkFrames(
    grpc::CallbackServerContext* ctx, const v1::ListWorkFramesRequest* request,
    v1::ListWorkFramesResponse* response) {
  return internal::Unary(
      ctx, sc_, "ListWorkFrames", *request, response, [&]() -> absl::Status {
        const std::shared_ptr<const CellData> cell = store_->Snapshot();
        std::string next;
        absl::StatusOr<std::vector<std::string>> page =
            internal::PageOfKeys(cell->frames, request->page_size(),
                                 request->page_token(), "frames", &next);
        if (!page.ok()) return page.status();
        for (const std::string& name : *page) {
          *response->add_frames() = ToProto(name, cell->frames.at(name));
        }
        response->set_next_page_token(next);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::DeleteWorkFrame(
    grpc::CallbackServerContext* ctx, const v1::DeleteWorkFrameRequest* request,
    v1::DeleteWorkFrameResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "DeleteWorkFrame", *request, response, /*persisted=*/true,
      [&]() -> absl::Status {
        // An unknown name is NOT_FOUND whether or not the robot moves.
        if (store_->Snapshot()->frames.count(request->frame_id()) != 0) {
          if (absl::Status s = NotWhileMoving(*sc_.motion, "a work frame");
              !s.ok()) {
            return s;
          }
        }
        return store_->DeleteFrame(request->frame_id());
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::GetToolOffset(
    grpc::CallbackServerContext* ctx, const v1::GetToolOffsetRequest* request,
    v1::GetToolOffsetResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetToolOffset", *request, response, [&]() -> absl::Status {
        const core::ToolOffset t = store_->Snapshot()->tool_offset;
        response->mutable_tool_offset()->set_x_mm(t.x_mm);
        response->mutable_tool_offset()->set_y_mm(t.y_mm);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CellServiceImpl::UpdateToolOffset(
    grpc::CallbackServerContext* ctx,
    const v1::UpdateToolOffsetRequest* request,
    v1::UpdateToolOffsetResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "UpdateToolOffset", *request, response, /*persisted=*/true,
      [&]() -> absl::Status {
        if (absl::Status s = NotWhileMoving(*sc_.motion, "the tool offset");
            !s.ok()) {
          return s;
        }
        const core::ToolOffset t{request->tool_offset().x_mm(),
                                 request->tool_offset().y_mm()};
        if (absl::Status s = store_->SetToolOffset(t); !s.ok()) return s;
        *response->mutable_tool_offset() = request->tool_offset();
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
