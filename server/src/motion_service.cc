// The motion service adapter: converts messages, checks the lease and the
// request's shape, and calls MotionRuntime; no motion logic here. The
// state stream and the jog call have files of their own (state_stream.cc,
// jog_call.cc).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "d2delta/server/reply_delays.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "motion_calls.h"
#include "motion_convert.h"
#include "reactors.h"
#include "request_id.h"
#include "unary.h"

namespace d2delta::server {
namespace {

using internal::DurationToNs;
using internal::HasDeadline;
using internal::StartDeadlineNs;
using internal::StateNow;

absl::StatusOr<core::MotionLimits> Limits(const v1::MotionLimits& request,
                                          const MotionRuntime& runtime) {
  absl::StatusOr<core::MotionLimits> l =
      MergeLimits(request, runtime.settings().limits);
  if (!l.ok()) return WithFieldPrefix(l.status(), "limits");
  return l;
}

// The runtime names the fields of the move it planned as the move spec's
// ("target", "radius_mm"); in the request they sit under "move".
absl::Status InMoveRequest(const absl::Status& s) {
  const std::string field = util::ErrorField(s);
  if (field.empty() || absl::StartsWith(field, "move") ||
      absl::StartsWith(field, "limits") || field == "lease_id") {
    return s;
  }
  return WithFieldPrefix(s, "move");
}

// Answers a move: at once, or `delay_ns` later from the ticker (the test
// hook DebugService.DelayReplies; the move has started either way).
void AnswerMove(internal::DeferredUnaryReactor* reactor,
                internal::Ticker* ticker, int64_t delay_ns,
                const absl::Status& status) {
  if (delay_ns <= 0) {
    reactor->Answer(status);
    return;
  }
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::nanoseconds(delay_ns);
  ticker->Add(reactor, [reactor, until, status](int64_t) {
    if (std::chrono::steady_clock::now() < until) return true;
    reactor->Answer(status);
    return false;
  });
}

// PlanMotion's move is a oneof ("linear", "arc", ...), where the moves'
// requests have "move": the same errors, named by PlanMotion's fields.
absl::Status InPlanRequest(const absl::Status& s, absl::string_view oneof) {
  std::string field = util::ErrorField(s);
  if (field.empty() || absl::StartsWith(field, "limits") ||
      absl::StartsWith(field, "start") ||
      absl::StartsWith(field, "sample_interval")) {
    return s;
  }
  if (field == "move" || absl::StartsWith(field, "move.")) {
    field = field.substr(std::min<size_t>(field.size(), 5));
  }
  const std::string path =
      field.empty() ? std::string(oneof) : absl::StrCat(oneof, ".", field);
  const std::string message =
      absl::StrReplaceAll(s.message(), {{"move.", absl::StrCat(oneof, ".")}});
  return util::WithErrorInfo(util::WithMessage(s, message),
                             util::ErrorReason(s), path);
}

template <typename Request, typename Response, typename ToSpec>
grpc::ServerUnaryReactor* Move(grpc::CallbackServerContext* ctx,
                               const ServiceContext& sc,
                               internal::Ticker* ticker, const char* method,
                               const Request* request, Response* response,
                               ToSpec to_spec) {
  return internal::DeferredUnary(
      ctx, sc, method, *request, response,
      [&](const Caller&, internal::DeferredUnaryReactor* reactor)
          -> std::optional<absl::Status> {
        MotionRuntime& rt = *sc.motion;
        // A retry of a move that started gets its answer; it never moves
        // again (docs/api.md "Retries").
        auto once = std::make_shared<internal::RequestIdCall>(
            ctx, sc, method, *request, response, /*persisted=*/false);
        if (once->answer().has_value()) return *once->answer();
        // Refusals before the hand-over: the id is free for a retry.
        auto refuse = [&](absl::Status s) {
          once->Done(s);
          return s;
        };
        if (absl::Status s = rt.leases().Check(request->lease_id()); !s.ok()) {
          return refuse(s);
        }
        if (!request->has_move()) {
          return refuse(InvalidField("move", "move is required"));
        }
        StartRequest start;
        // One snapshot of the geometry and the cell data for the whole call.
        start.geometry = sc.geometry->Get();
        const std::shared_ptr<const CellData> cell = sc.cell->Snapshot();
        absl::StatusOr<MoveSpec> spec =
            to_spec(request->move(),
                    internal::CellTargets{cell.get(), start.geometry.get()});
        if (!spec.ok()) return refuse(spec.status());
        absl::StatusOr<core::MotionLimits> limits =
            Limits(request->limits(), rt);
        if (!limits.ok()) return refuse(limits.status());
        start.spec = *std::move(spec);
        start.limits = *limits;
        start.margins = sc.settings->default_margins;
        start.preempt = request->preempt();
        start.start_deadline_ns = StartDeadlineNs(ctx, rt.clock());
        start.lease_id = request->lease_id();
        rt.StartMotion(
            std::move(start), reactor->handover(),
            [reactor, response, &rt, &sc, ticker, method,
             once](absl::StatusOr<MotionEntry> e) {
              if (e.ok()) {
                *response->mutable_motion() = internal::ToProto(*e, rt.clock());
              }
              const absl::Status status = InMoveRequest(e.status());
              once->Done(status);  // before any delay: a retry finds it
              AnswerMove(reactor, ticker,
                         sc.reply_delays == nullptr || !status.ok()
                             ? 0
                             : sc.reply_delays->Take(method),
                         status);
            });
        return std::nullopt;
      });
}

// Answers a state change (Enable, ResetFaults) with the state it led to.
template <typename Response>
StatusAnswer AnswerWithState(const ServiceContext& sc,
                             internal::DeferredUnaryReactor* reactor,
                             Response* response) {
  return [&sc, reactor, response](absl::Status s) {
    if (s.ok()) *response->mutable_state() = StateNow(sc);
    reactor->Answer(s);
  };
}

}  // namespace

grpc::ServerUnaryReactor* MotionServiceImpl::SetSpeedOverride(
    grpc::CallbackServerContext* ctx,
    const v1::SetSpeedOverrideRequest* request,
    v1::SetSpeedOverrideResponse* response) {
  return internal::Unary(
      ctx, sc_, "SetSpeedOverride", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        const double p = request->speed_override_percent();
        if (!std::isfinite(p) || p < 0.0 || p > 100.0) {
          return InvalidField("speed_override_percent",
                              absl::StrCat("speed_override_percent = ", p,
                                           " must be in [0, 100]"));
        }
        // Slowing down is always allowed (like a stop); speeding up needs the
        // live lease, when there is one.
        const double current = rt.controller().speed_override() * 100.0;
        if (p > current && rt.leases().Current().has_value()) {
          if (absl::Status s = rt.leases().Check(request->lease_id());
              !s.ok()) {
            return util::Error(
                absl::FailedPreconditionError(absl::StrCat(
                    "raising the speed override (", current, " % -> ", p,
                    " %) needs the lease; lowering it does not: ",
                    s.message())),
                util::ErrorReason(s), {}, "lease_id");
          }
        }
        if (absl::Status s = rt.controller().SetSpeedOverride(p / 100.0);
            !s.ok()) {
          return s;
        }
        response->set_speed_override_percent(p);
        sc_.log->Info(
            "override",
            absl::StrCat("percent=", p, " peer=", internal::PeerOf(ctx)));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::AcquireLease(
    grpc::CallbackServerContext* ctx, const v1::AcquireLeaseRequest* request,
    v1::AcquireLeaseResponse* response) {
  return internal::Unary(
      ctx, sc_, "AcquireLease", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        const int64_t ttl = request->has_ttl() ? DurationToNs(request->ttl())
                                               : rt.settings().lease_ttl_ns;
        absl::StatusOr<core::LeaseInfo> lease =
            rt.leases().Acquire(request->holder(), ttl);
        if (!lease.ok()) return lease.status();
        *response->mutable_lease() = internal::ToProto(*lease, rt.clock());
        sc_.log->Info("lease", absl::StrCat("acquired holder=\"", lease->holder,
                                            "\" peer=", internal::PeerOf(ctx)));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::TakeOverLease(
    grpc::CallbackServerContext* ctx, const v1::TakeOverLeaseRequest* request,
    v1::TakeOverLeaseResponse* response) {
  return internal::Unary(
      ctx, sc_, "TakeOverLease", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        const int64_t ttl = request->has_ttl() ? DurationToNs(request->ttl())
                                               : rt.settings().lease_ttl_ns;
        std::string previous;
        absl::StatusOr<core::LeaseInfo> lease =
            rt.TakeOverLease(request->holder(), ttl, &previous);
        if (!lease.ok()) return lease.status();
        *response->mutable_lease() = internal::ToProto(*lease, rt.clock());
        response->set_previous_holder(previous);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::RenewLease(
    grpc::CallbackServerContext* ctx, const v1::RenewLeaseRequest* request,
    v1::RenewLeaseResponse* response) {
  return internal::Unary(
      ctx, sc_, "RenewLease", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        absl::StatusOr<core::LeaseInfo> lease =
            rt.leases().Renew(request->lease_id());
        if (!lease.ok()) return lease.status();
        *response->mutable_lease() = internal::ToProto(*lease, rt.clock());
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::ReleaseLease(
    grpc::CallbackServerContext* ctx, const v1::ReleaseLeaseRequest* request,
    v1::ReleaseLeaseResponse* response) {
  return internal::Unary(
      ctx, sc_, "ReleaseLease", *request, response, [&]() -> absl::Status {
        return sc_.motion->leases().Release(request->lease_id());
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::Enable(
    grpc::CallbackServerContext* ctx, const v1::EnableRequest* request,
    v1::EnableResponse* response) {
  return internal::DeferredUnary(
      ctx, sc_, "Enable", *request, response,
      [&](const Caller&, internal::DeferredUnaryReactor* reactor)
          -> std::optional<absl::Status> {
        MotionRuntime& rt = *sc_.motion;
        if (absl::Status s = rt.leases().Check(request->lease_id()); !s.ok())
          return s;
        rt.Enable(reactor->handover(), AnswerWithState(sc_, reactor, response));
        return std::nullopt;
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::Disable(
    grpc::CallbackServerContext* ctx, const v1::DisableRequest* request,
    v1::DisableResponse* response) {
  return internal::Unary(ctx, sc_, "Disable", *request, response,
                         [&]() -> absl::Status {
                           sc_.motion->controller().Disable();
                           return absl::OkStatus();
                         });
}

grpc::ServerUnaryReactor* MotionServiceImpl::ResetFaults(
    grpc::CallbackServerContext* ctx, const v1::ResetFaultsRequest* request,
    v1::ResetFaultsResponse* response) {
  return internal::DeferredUnary(
      ctx, sc_, "ResetFaults", *request, response,
      [&](const Caller&, internal::DeferredUnaryReactor* reactor)
          -> std::optional<absl::Status> {
        MotionRuntime& rt = *sc_.motion;
        if (absl::Status s = rt.leases().Check(request->lease_id()); !s.ok())
          return s;
        rt.ResetFaults(reactor->handover(),
                       AnswerWithState(sc_, reactor, response));
        return std::nullopt;
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::MoveJoints(
    grpc::CallbackServerContext* ctx, const v1::MoveJointsRequest* request,
    v1::MoveJointsResponse* response) {
  return Move(ctx, sc_, ticker_, "MoveJoints", request, response,
              [](const v1::JointMove& m, const internal::CellTargets& c) {
                return internal::FromProto(m, c);
              });
}

grpc::ServerUnaryReactor* MotionServiceImpl::MoveLinear(
    grpc::CallbackServerContext* ctx, const v1::MoveLinearRequest* request,
    v1::MoveLinearResponse* response) {
  return Move(ctx, sc_, ticker_, "MoveLinear", request, response,
              [](const v1::LinearMove& m, const internal::CellTargets& c) {
                return internal::FromProto(m, c);
              });
}

grpc::ServerUnaryReactor* MotionServiceImpl::MoveArc(
    grpc::CallbackServerContext* ctx, const v1::MoveArcRequest* request,
    v1::MoveArcResponse* response) {
  return Move(ctx, sc_, ticker_, "MoveArc", request, response,
              [](const v1::ArcMove& m, const internal::CellTargets& c) {
                return internal::FromProto(m, c);
              });
}

grpc::ServerUnaryReactor* MotionServiceImpl::MovePath(
    grpc::CallbackServerContext* ctx, const v1::MovePathRequest* request,
    v1::MovePathResponse* response) {
  const int max_points = sc_.settings->max_batch_points;
  return Move(
      ctx, sc_, ticker_, "MovePath", request, response,
      [max_points](const v1::PathMove& m, const internal::CellTargets& c) {
        return internal::FromProto(m, max_points, c);
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::PlanMotion(
    grpc::CallbackServerContext* ctx, const v1::PlanMotionRequest* request,
    v1::PlanMotionResponse* response) {
  return internal::Unary(
      ctx, sc_, "PlanMotion", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        const std::shared_ptr<const core::RobotGeometry> geometry =
            sc_.geometry->Get();
        const std::shared_ptr<const CellData> cell = sc_.cell->Snapshot();
        const internal::CellTargets targets{cell.get(), geometry.get()};
        absl::StatusOr<MoveSpec> spec = absl::InvalidArgumentError("");
        switch (request->move_case()) {
          case v1::PlanMotionRequest::kJoints:
            spec = internal::FromProto(request->joints(), targets);
            break;
          case v1::PlanMotionRequest::kLinear:
            spec = internal::FromProto(request->linear(), targets);
            break;
          case v1::PlanMotionRequest::kArc:
            spec = internal::FromProto(request->arc(), targets);
            break;
          case v1::PlanMotionRequest::kPath:
            spec = internal::FromProto(request->path(),
                                       sc_.settings->max_batch_points, targets);
            break;
          case v1::PlanMotionRequest::MOVE_NOT_SET:
            return InvalidField("move",
                                "one of joints, linear, arc, path is required");
        }
        const std::string oneof(
            v1::PlanMotionRequest::descriptor()
                ->FindFieldByNumber(static_cast<int>(request->move_case()))
                ->name());
        if (!spec.ok()) return InPlanRequest(spec.status(), oneof);
        absl::StatusOr<core::MotionLimits> limits =
            Limits(request->limits(), rt);
        if (!limits.ok()) return limits.status();
        core::PlanOptions options;
        options.margins = sc_.settings->default_margins;
        options.period_s = rt.controller().period_s();
        options.report_interval_s = 0.01;
        if (request->has_sample_interval()) {
          const int64_t ns = DurationToNs(request->sample_interval());
          if (ns < 0) {
            return InvalidField("sample_interval",
                                "sample_interval must be >= 0");
          }
          options.report_interval_s = static_cast<double>(ns) * 1e-9;
        }
        const core::JointAngles from =
            request->has_start() ? FromProto(request->start())
                                 : rt.controller().Snapshot().commanded;
        core::PlanReport report;
        absl::StatusOr<std::shared_ptr<const core::Trajectory>> t =
            rt.Plan(*spec, from, *limits, geometry, options, &report);
        if (!t.ok()) return InPlanRequest(t.status(), oneof);
        *response->mutable_duration() =
            internal::SecondsToDuration(report.duration_s);
        response->set_length(report.length);
        response->mutable_peak_joint_velocity()->set_theta1_rad_per_s(
            report.peak_joint_velocity_rad_per_s[0]);
        response->mutable_peak_joint_velocity()->set_theta4_rad_per_s(
            report.peak_joint_velocity_rad_per_s[1]);
        response->mutable_peak_joint_acceleration()->set_theta1_rad_per_s2(
            report.peak_joint_acceleration_rad_per_s2[0]);
        response->mutable_peak_joint_acceleration()->set_theta4_rad_per_s2(
            report.peak_joint_acceleration_rad_per_s2[1]);
        response->set_peak_tool_speed_mm_per_s(report.peak_tool_speed_mm_per_s);
        response->set_peak_tool_acceleration_mm_per_s2(
            report.peak_tool_acceleration_mm_per_s2);
        response->set_min_type1_margin_rad(report.min_type1_margin_rad);
        response->set_min_type2_margin_rad(report.min_type2_margin_rad);
        for (const std::string& b : report.binding_limits)
          response->add_binding_limits(b);
        for (const core::TrajectorySample& s : report.samples) {
          *response->add_samples() = internal::ToProto(s);
        }
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::Stop(
    grpc::CallbackServerContext* ctx, const v1::StopRequest* request,
    v1::StopResponse* response) {
  // Inline and lock-free: the request is an atomic the loop reads every
  // cycle. No lease: every authenticated caller may stop the robot (the
  // check is a hash lookup, and an unauthenticated stop is still logged).
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<Caller> caller = internal::Authorize(ctx, sc_, "Stop");
  if (!caller.ok()) {
    sc_.log->Warning("stop",
                     absl::StrCat("refused peer=", internal::PeerOf(ctx), " ",
                                  caller.status().message()));
    grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
    reactor->Finish(ToGrpcStatus(caller.status()));
    internal::AuditCall(ctx, sc_, "Stop", "", caller.status(), request,
                        nullptr);
    internal::CountCall(sc_, "Stop", internal::ProtocolOf(ctx),
                        caller.status().code(), start);
    return reactor;
  }
  core::Controller& c = sc_.motion->controller();
  const core::StopCategory category = internal::FromProto(request->category());
  c.RequestStop(category);
  // Read after the request: the cycle that takes it is this one or the
  // next (Controller::started_cycle), however long this thread was
  // preempted before.
  response->set_request_cycle(c.started_cycle());
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  sc_.log->Info("stop", absl::StrCat("category=", static_cast<int>(category),
                                     " caller=", caller->name,
                                     " peer=", internal::PeerOf(ctx)));
  // After the reply: the trail never delays a stop.
  internal::AuditCall(ctx, sc_, "Stop", caller->name, absl::OkStatus(), request,
                      response);
  internal::CountCall(sc_, "Stop", internal::ProtocolOf(ctx),
                      absl::StatusCode::kOk, start);
  return reactor;
}

grpc::ServerUnaryReactor* MotionServiceImpl::WaitMotion(
    grpc::CallbackServerContext* ctx, const v1::WaitMotionRequest* request,
    v1::WaitMotionResponse* response) {
  MotionRuntime& rt = *sc_.motion;
  absl::StatusOr<MotionEntry> entry = rt.Get(request->motion_id());
  // Denied calls, unknown motions and finished ones: answered at once.
  if (!internal::Authorize(ctx, sc_, "WaitMotion").ok() || !entry.ok() ||
      core::IsFinal(entry->motion->outcome())) {
    return internal::Unary(
        ctx, sc_, "WaitMotion", *request, response, [&]() -> absl::Status {
          if (!entry.ok()) return entry.status();
          *response->mutable_motion() = internal::ToProto(*entry, rt.clock());
          return absl::OkStatus();
        });
  }
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  MotionEntry e = *entry;
  // A client without a deadline gets the server's (limits.
  // default_wait_timeout): no call waits forever.
  const auto deadline =
      HasDeadline(ctx)
          ? ctx->deadline()
          : std::chrono::system_clock::now() +
                std::chrono::nanoseconds(sc_.settings->default_wait_timeout_ns);
  const auto start = std::chrono::steady_clock::now();
  const ServiceContext& sc = sc_;
  // Read now: the call may be gone once Finish returns.
  const absl::string_view protocol = internal::ProtocolOf(ctx);
  ticker_->Add(reactor, [ctx, reactor, response, e, &rt, deadline, start, &sc,
                         protocol](int64_t) {
    absl::Status end;
    if (core::IsFinal(e.motion->outcome())) {
      *response->mutable_motion() = internal::ToProto(e, rt.clock());
    } else if (ctx->IsCancelled()) {
      end = util::WithErrorInfo(
          absl::CancelledError("the client cancelled the wait"),
          util::kReasonCallerCancelled);
    } else if (std::chrono::system_clock::now() > deadline) {
      end = util::Error(
          absl::DeadlineExceededError(absl::StrCat(
              "motion ", e.motion->id(), " is still ",
              core::ToString(e.motion->outcome()), " at the call's deadline")),
          util::kReasonDeadlinePassed,
          {{util::kMetaMotionId, absl::StrCat(e.motion->id())}});
    } else {
      return true;
    }
    internal::CountCall(sc, "WaitMotion", protocol, end.code(), start);
    reactor->Finish(ToGrpcStatus(end));
    return false;
  });
  return reactor;
}

grpc::ServerUnaryReactor* MotionServiceImpl::GetMotion(
    grpc::CallbackServerContext* ctx, const v1::GetMotionRequest* request,
    v1::GetMotionResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetMotion", *request, response, [&]() -> absl::Status {
        absl::StatusOr<MotionEntry> e = sc_.motion->Get(request->motion_id());
        if (!e.ok()) return e.status();
        *response->mutable_motion() =
            internal::ToProto(*e, sc_.motion->clock());
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::GetExecutionRecord(
    grpc::CallbackServerContext* ctx,
    const v1::GetExecutionRecordRequest* request,
    v1::GetExecutionRecordResponse* response) {
  return internal::Unary(ctx, sc_, "GetExecutionRecord", *request, response,
                         [&]() -> absl::Status {
                           MotionRuntime& rt = *sc_.motion;
                           absl::StatusOr<MotionEntry> e =
                               rt.Get(request->motion_id());
                           if (!e.ok()) return e.status();
                           internal::FillRecord(*e, rt.controller().period_s(),
                                                rt.clock(), response);
                           return absl::OkStatus();
                         });
}

}  // namespace d2delta::server
