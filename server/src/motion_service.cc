// The motion service adapter: converts messages, checks the lease and the
// request's shape, and calls MotionRuntime; no motion logic here.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>

#include "absl/strings/str_cat.h"
#include "d2delta/server/cell_store.h"
#include "d2delta/server/convert.h"
#include "d2delta/server/motion_runtime.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "motion_config.h"
#include "motion_convert.h"
#include "reactors.h"
#include "ticker.h"
#include "unary.h"

namespace d2delta::server {
namespace {

using internal::DurationToNs;

// Whether the client set a deadline (gRPC reports none as the far future).
bool HasDeadline(const grpc::CallbackServerContext* ctx) {
  return ctx->deadline() < std::chrono::system_clock::time_point::max() -
                               std::chrono::hours(24 * 365);
}

// The call's gRPC deadline on the controller's clock: a motion that cannot
// start before it is rejected by the loop.
int64_t StartDeadlineNs(const grpc::CallbackServerContext* ctx,
                        const core::Clock& clock) {
  const auto deadline = ctx->deadline();
  if (!HasDeadline(ctx)) return std::numeric_limits<int64_t>::max();
  const int64_t remaining_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(
          deadline - std::chrono::system_clock::now())
          .count();
  return clock.NowNs() + remaining_ns;
}

absl::StatusOr<core::MotionLimits> Limits(const v1::MotionLimits& request,
                                          const MotionRuntime& runtime) {
  absl::StatusOr<core::MotionLimits> l =
      MergeLimits(request, runtime.settings().limits);
  if (!l.ok()) return WithFieldPrefix(l.status(), "limits");
  return l;
}

template <typename Request, typename Response, typename ToSpec>
grpc::ServerUnaryReactor* Move(grpc::CallbackServerContext* ctx,
                               const ServiceContext& sc, const char* method,
                               const Request* request, Response* response,
                               ToSpec to_spec) {
  return internal::DeferredUnary(
      ctx, sc, method, *request, response,
      [&](const Caller&, internal::DeferredUnaryReactor* reactor)
          -> std::optional<absl::Status> {
        MotionRuntime& rt = *sc.motion;
        if (absl::Status s = rt.leases().Check(request->lease_id()); !s.ok()) {
          return s;
        }
        if (!request->has_move())
          return InvalidField("move", "move is required");
        StartRequest start;
        // One snapshot of the geometry and the cell data for the whole call.
        start.geometry = sc.geometry->Get();
        const std::shared_ptr<const CellData> cell = sc.cell->Snapshot();
        absl::StatusOr<MoveSpec> spec =
            to_spec(request->move(),
                    internal::CellTargets{cell.get(), start.geometry.get()});
        if (!spec.ok()) return spec.status();
        absl::StatusOr<core::MotionLimits> limits =
            Limits(request->limits(), rt);
        if (!limits.ok()) return limits.status();
        start.spec = *std::move(spec);
        start.limits = *limits;
        start.margins = sc.settings->default_margins;
        start.preempt = request->preempt();
        start.start_deadline_ns = StartDeadlineNs(ctx, rt.clock());
        start.lease_id = request->lease_id();
        rt.StartMotion(std::move(start), reactor->handover(),
                       [reactor, response, &rt](absl::StatusOr<MotionEntry> e) {
                         if (e.ok()) {
                           *response->mutable_motion() =
                               internal::ToProto(*e, rt.clock());
                         }
                         reactor->Answer(e.status());
                       });
        return std::nullopt;
      });
}

absl::StatusOr<MotionEntry> FindMotion(const MotionRuntime& rt, uint64_t id) {
  std::optional<MotionEntry> e = rt.Find(id);
  if (!e) {
    return absl::NotFoundError(absl::StrCat(
        "motion_id ", id, " is not known (the server keeps the last ",
        rt.settings().records_kept, " motions)"));
  }
  return *e;
}

// The robot state now: the controller's snapshot, the tool by FK, the TCP
// in `frame` (named `frame_id`; default: the robot frame), the lease and
// the backend's bus counters.
v1::RobotState StateNow(const ServiceContext& sc,
                        const std::string& frame_id = "",
                        const core::WorkFrame& frame = core::WorkFrame{}) {
  MotionRuntime& rt = *sc.motion;
  v1::RobotState state = internal::ToProto(
      rt.controller().Snapshot(), *sc.geometry->Get(), rt.leases(), rt.clock(),
      *sc.cell->Snapshot(), frame_id, frame);
  internal::FillBusDiagnostics(rt.backend(), &state);
  state.set_realtime(rt.controller().realtime());
  // The override as set, not as the loop last published it: a state read
  // right after SetSpeedOverride shows the new value.
  state.set_speed_override_percent(rt.controller().speed_override() * 100.0);
  return state;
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

// One StreamState call: the ticker writes a state message whenever the
// interval has passed and no write is in flight.
class StateStream final
    : public grpc::ServerWriteReactor<v1::StreamStateResponse> {
 public:
  // `frame`: the placement of `frame_id` when the call started, kept for
  // the whole stream (a later change or deletion of the frame does not
  // silently change what the coordinates mean).
  StateStream(const ServiceContext& sc, internal::Ticker* ticker,
              grpc::CallbackServerContext* ctx, int64_t interval_ns,
              std::string frame_id, const core::WorkFrame& frame,
              internal::OpenedStream opened)
      : sc_(sc),
        ticker_(ticker),
        ctx_(ctx),
        interval_ns_(interval_ns),
        frame_id_(std::move(frame_id)),
        frame_(frame),
        caller_(std::move(opened.caller.name)),
        ticket_(std::move(opened.ticket)) {
    ticker_->Add(this, [this](int64_t now_ns) { return Tick(now_ns); });
  }
  void OnWriteDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_ = false;
    if (!ok) finishing_ = true;
    if (finishing_ && !finished_) {
      finished_ = true;
      if (!ok) record_.set_code(absl::StatusCode::kCancelled);
      Finish(grpc::Status::OK);
    }
  }
  void OnCancel() override {
    std::lock_guard<std::mutex> lock(mu_);
    finishing_ = true;
    record_.set_code(absl::StatusCode::kCancelled);
    if (!in_flight_ && !finished_) {
      finished_ = true;
      Finish(grpc::Status::CANCELLED);
    }
  }
  void OnDone() override {
    ticker_->Remove(this);
    delete this;
  }

 private:
  bool Tick(int64_t now_ns) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finishing_ || finished_) return false;
    // A client that stopped reading: its write has waited for flow-control
    // room too long. Drop it rather than keep its stream (and a place in
    // the stream budget) forever; the server never queues for it.
    if (in_flight_ &&
        now_ns - write_started_ns_ > sc_.settings->stalled_stream_timeout_ns) {
      sc_.log->Warning(
          "stream", absl::StrCat("dropped StreamState caller=", caller_,
                                 " peer=", ctx_->peer(), ": not read for ",
                                 static_cast<double>(
                                     sc_.settings->stalled_stream_timeout_ns) /
                                     1e9,
                                 " s (limits.stalled_stream_timeout)"));
      finishing_ = true;
      ctx_->TryCancel();  // the write then completes, failed: OnWriteDone
      return false;
    }
    if (in_flight_ || (next_ns_ != 0 && now_ns < next_ns_)) return true;
    // Keep the requested rate without drift; after a stall, resume from now
    // rather than sending the missed messages back to back.
    next_ns_ = (next_ns_ == 0 ? now_ns : next_ns_) + interval_ns_;
    if (next_ns_ < now_ns) next_ns_ = now_ns + interval_ns_;
    *message_.mutable_state() = StateNow(sc_, frame_id_, frame_);
    in_flight_ = true;
    write_started_ns_ = now_ns;
    StartWrite(&message_);
    return true;
  }

  const ServiceContext sc_;
  internal::Ticker* const ticker_;
  grpc::CallbackServerContext* const ctx_;
  const int64_t interval_ns_;
  const std::string frame_id_;
  const core::WorkFrame frame_;
  const std::string caller_;
  StreamBudget::Ticket ticket_;
  internal::CallRecord record_{sc_, "StreamState"};
  int64_t write_started_ns_ = 0;
  std::mutex mu_;
  int64_t next_ns_ = 0;
  bool in_flight_ = false, finishing_ = false, finished_ = false;
  v1::StreamStateResponse message_;
};

// A StreamState call refused before it starts (denied, bad request).
using RefusedStream =
    internal::Refused<grpc::ServerWriteReactor<v1::StreamStateResponse>>;

// One Jog call. The first message starts the jog; each one re-arms the
// deadman (and renews the lease, so a jogging client needs no separate
// heartbeat). The call finishes when the jog has ended: OK after the
// client's half-close, ABORTED when something else ended it. A cancelled
// call (the client went away) brakes the jog to rest like a half-close.
class JogCall final : public grpc::ServerReadReactor<v1::JogRequest> {
 public:
  JogCall(const ServiceContext& sc, internal::Ticker* ticker,
          grpc::CallbackServerContext* ctx, v1::JogResponse* response,
          internal::OpenedStream opened)
      : sc_(sc),
        ticker_(ticker),
        ctx_(ctx),
        response_(response),
        caller_(std::move(opened.caller.name)),
        ticket_(std::move(opened.ticket)) {
    start_ns_ = sc_.motion->clock().NowNs();
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_) return;
    if (!ok) {  // half-close (or a broken call)
      if (jog_ == nullptr) {
        FinishLocked(InvalidField("mode", "the jog call sent no message"));
        return;
      }
      client_ended_ = true;
      jog_->End();
      WatchLocked();
      return;
    }
    absl::Status s;
    if (jog_ == nullptr) {
      first_request_ = request_;  // for the audit trail
      s = StartLocked();
      if (s.ok()) return;  // OnJogStarted reads on once the loop has it
    } else {
      s = CommandLocked();
    }
    if (!s.ok()) {
      if (jog_ != nullptr) jog_->End();
      if (jog_ == nullptr || jog_->finished()) {
        FinishLocked(s);
      } else {
        pending_error_ = s;  // finish once the jog is at rest
        WatchLocked();
      }
      return;
    }
    StartRead(&request_);
  }

  void OnCancel() override {
    std::lock_guard<std::mutex> lock(mu_);
    // A start still waiting answers CANCELLED (OnJogStarted finishes then):
    // the call must outlive the hand-over.
    handover_->Cancel();
    if (starting_) return;
    if (jog_ != nullptr) jog_->End();
    FinishLocked(absl::CancelledError("the client cancelled the jog call"));
  }

  void OnDone() override {
    ticker_->Remove(this);
    delete this;
  }

 private:
  absl::Status StartLocked() {
    MotionRuntime& rt = *sc_.motion;
    if (absl::Status s = rt.leases().Check(request_.lease_id()); !s.ok()) {
      return s;
    }
    switch (request_.mode()) {
      case v1::JOG_MODE_JOINT:
        mode_ = core::JogMode::kJoint;
        break;
      case v1::JOG_MODE_CARTESIAN:
        mode_ = core::JogMode::kCartesian;
        break;
      default:
        return InvalidField(
            "mode",
            absl::StrCat("mode = ", request_.mode(),
                         " must be JOG_MODE_JOINT or JOG_MODE_CARTESIAN"));
    }
    if (mode_ == core::JogMode::kCartesian) {
      absl::StatusOr<core::WorkFrame> frame =
          sc_.cell->Snapshot()->Frame("frame", request_.frame());
      if (!frame.ok()) return frame.status();
      frame_ = *frame;
    } else if (!request_.frame().empty()) {
      return InvalidField("frame", "a joint jog has no frame");
    }
    lease_id_ = request_.lease_id();
    double f[2] = {0.0, 0.0};
    if (absl::Status s = Fractions(f); !s.ok()) return s;
    JogRequest start;
    start.mode = mode_;
    start.fraction1 = f[0];
    start.fraction2 = f[1];
    start.geometry = sc_.geometry->Get();
    start.margins = sc_.settings->default_margins;
    start.lease_id = lease_id_;
    starting_ = true;
    rt.StartJog(std::move(start), handover_,
                [this](absl::StatusOr<std::shared_ptr<core::JogSession>> jog) {
                  OnJogStarted(std::move(jog));
                });
    return absl::OkStatus();
  }

  // The hand-over's answer (on the runtime's thread).
  void OnJogStarted(absl::StatusOr<std::shared_ptr<core::JogSession>> jog) {
    std::lock_guard<std::mutex> lock(mu_);
    starting_ = false;
    if (!jog.ok()) {
      FinishLocked(
          jog.status().code() == absl::StatusCode::kCancelled
              ? absl::CancelledError("the client cancelled the jog call")
              : jog.status());
      return;
    }
    jog_ = *std::move(jog);
    commands_ = 1;
    if (handover_->cancelled()) {  // cancelled as it started
      jog_->End();
      FinishLocked(absl::CancelledError("the client cancelled the jog call"));
      return;
    }
    // Ends the call when the loop ends the jog (deadman, stop, fault).
    WatchLocked();
    StartRead(&request_);
  }

  absl::Status CommandLocked() {
    double f[2] = {0.0, 0.0};
    if (absl::Status s = Fractions(f); !s.ok()) return s;
    MotionRuntime& rt = *sc_.motion;
    (void)rt.leases().Renew(lease_id_);  // a lapsed lease ends the jog
    jog_->Command(f[0], f[1], rt.clock().NowNs());
    ++commands_;
    return absl::OkStatus();
  }

  // The request's fractions, checked, as robot-frame axes.
  absl::Status Fractions(double* f) const {
    const double a = request_.axis1_fraction(), b = request_.axis2_fraction();
    const char* names[2] = {"axis1_fraction", "axis2_fraction"};
    const double v[2] = {a, b};
    for (int i = 0; i < 2; ++i) {
      if (!std::isfinite(v[i]) || v[i] < -1.0 || v[i] > 1.0) {
        return InvalidField(names[i], absl::StrCat(names[i], " = ", v[i],
                                                   " must be in [-1, 1]"));
      }
    }
    if (mode_ == core::JogMode::kCartesian) {
      const core::Point2Mm r = frame_.VectorToRobot({a, b});
      f[0] = r.x_mm;
      f[1] = r.y_mm;
    } else {
      f[0] = a;
      f[1] = b;
    }
    return absl::OkStatus();
  }

  void WatchLocked() {
    if (watching_) return;
    watching_ = true;
    ticker_->Add(this, [this](int64_t) {
      std::lock_guard<std::mutex> lock(mu_);
      if (finished_) return false;
      if (!jog_->finished()) return true;
      FinishLocked(EndStatus());
      return false;
    });
  }

  absl::Status EndStatus() {
    if (!pending_error_.ok()) return pending_error_;
    const core::JogEndReason reason = jog_->end_reason();
    MotionRuntime& rt = *sc_.motion;
    const core::ControllerSnapshot snap = rt.controller().Snapshot();
    response_->set_end_reason(core::ToString(reason));
    response_->set_limit_holds(jog_->hold_count());
    response_->set_last_limit(jog_->last_hold());
    *response_->mutable_final_joints() = ToProto(snap.commanded);
    if (absl::StatusOr<core::Configuration> c =
            core::ForwardKinematics(*sc_.geometry->Get(), snap.commanded);
        c.ok()) {
      *response_->mutable_final_tool() = ToProto(c->tool);
    }
    response_->set_commands(commands_);
    *response_->mutable_duration() = internal::SecondsToDuration(
        static_cast<double>(rt.clock().NowNs() - start_ns_) * 1e-9);
    if (reason == core::JogEndReason::kClientEnded && client_ended_) {
      return absl::OkStatus();
    }
    std::string why = core::ToString(reason);
    if (reason == core::JogEndReason::kDeadman) {
      why = absl::StrCat(
          why, " (", static_cast<double>(rt.settings().jog_timeout_ns) * 1e-6,
          " ms)");
    } else if (reason == core::JogEndReason::kFault) {
      why = absl::StrCat(why, ": ", core::ToString(snap.fault));
    }
    return absl::AbortedError(
        absl::StrCat("jog ", jog_->id(), " ended: ", why));
  }

  void FinishLocked(const absl::Status& s) {
    if (finished_) return;
    finished_ = true;
    record_.set_code(s.code());
    Finish(ToGrpcStatus(s));
    // One line per jog: how it started and how it ended.
    internal::AuditCall(ctx_, sc_, "Jog", caller_, s, &first_request_,
                        response_);
  }

  const ServiceContext sc_;
  internal::Ticker* const ticker_;
  grpc::CallbackServerContext* const ctx_;
  v1::JogResponse* const response_;
  const std::string caller_;
  StreamBudget::Ticket ticket_;
  internal::CallRecord record_{sc_, "Jog"};
  v1::JogRequest first_request_;
  std::mutex mu_;
  v1::JogRequest request_;
  std::shared_ptr<core::JogSession> jog_;
  core::JogMode mode_ = core::JogMode::kJoint;
  core::WorkFrame frame_;
  std::string lease_id_;
  absl::Status pending_error_;
  const std::shared_ptr<HandOver> handover_ = std::make_shared<HandOver>();
  int64_t start_ns_ = 0;
  int64_t commands_ = 0;
  bool starting_ = false;  // a hand-over is pending: do not finish
  bool client_ended_ = false, watching_ = false, finished_ = false;
};

}  // namespace

grpc::ServerReadReactor<v1::JogRequest>* MotionServiceImpl::Jog(
    grpc::CallbackServerContext* ctx, v1::JogResponse* response) {
  absl::StatusOr<internal::OpenedStream> opened =
      internal::OpenStream(ctx, sc_, "Jog");
  if (!opened.ok()) {
    return new internal::Refused<grpc::ServerReadReactor<v1::JogRequest>>(
        opened.status());
  }
  return new JogCall(sc_, ticker_, ctx, response, *std::move(opened));
}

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
            return absl::FailedPreconditionError(absl::StrCat(
                "raising the speed override (", current, " % -> ", p,
                " %) needs the lease; lowering it does not: ", s.message()));
          }
        }
        if (absl::Status s = rt.controller().SetSpeedOverride(p / 100.0);
            !s.ok()) {
          return s;
        }
        response->set_speed_override_percent(p);
        sc_.log->Info("override",
                      absl::StrCat("percent=", p, " peer=", ctx->peer()));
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
                                            "\" peer=", ctx->peer()));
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
  return Move(ctx, sc_, "MoveJoints", request, response,
              [](const v1::JointMove& m, const internal::CellTargets& c) {
                return internal::FromProto(m, c);
              });
}

grpc::ServerUnaryReactor* MotionServiceImpl::MoveLinear(
    grpc::CallbackServerContext* ctx, const v1::MoveLinearRequest* request,
    v1::MoveLinearResponse* response) {
  return Move(ctx, sc_, "MoveLinear", request, response,
              [](const v1::LinearMove& m, const internal::CellTargets& c) {
                return internal::FromProto(m, c);
              });
}

grpc::ServerUnaryReactor* MotionServiceImpl::MoveArc(
    grpc::CallbackServerContext* ctx, const v1::MoveArcRequest* request,
    v1::MoveArcResponse* response) {
  return Move(ctx, sc_, "MoveArc", request, response,
              [](const v1::ArcMove& m, const internal::CellTargets& c) {
                return internal::FromProto(m, c);
              });
}

grpc::ServerUnaryReactor* MotionServiceImpl::MovePath(
    grpc::CallbackServerContext* ctx, const v1::MovePathRequest* request,
    v1::MovePathResponse* response) {
  const int max_points = sc_.settings->max_batch_points;
  return Move(
      ctx, sc_, "MovePath", request, response,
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
        if (!spec.ok()) return spec.status();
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
        if (!t.ok()) return t.status();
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
    sc_.log->Warning("stop", absl::StrCat("refused peer=", ctx->peer(), " ",
                                          caller.status().message()));
    grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
    reactor->Finish(ToGrpcStatus(caller.status()));
    internal::AuditCall(ctx, sc_, "Stop", "", caller.status(), request,
                        nullptr);
    internal::CountCall(sc_, "Stop", caller.status().code(), start);
    return reactor;
  }
  core::Controller& c = sc_.motion->controller();
  core::StopCategory category = core::StopCategory::kCategory2;
  switch (request->category()) {
    case v1::STOP_CATEGORY_0:
      category = core::StopCategory::kCategory0;
      break;
    case v1::STOP_CATEGORY_1:
      category = core::StopCategory::kCategory1;
      break;
    default:
      break;  // unspecified, 2, and unknown values: the mildest stop
  }
  c.RequestStop(category);
  // Read after the request: the cycle that takes it is this one or the
  // next (Controller::started_cycle), however long this thread was
  // preempted before.
  response->set_request_cycle(c.started_cycle());
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  sc_.log->Info("stop",
                absl::StrCat("category=", static_cast<int>(category),
                             " caller=", caller->name, " peer=", ctx->peer()));
  // After the reply: the trail never delays a stop.
  internal::AuditCall(ctx, sc_, "Stop", caller->name, absl::OkStatus(), request,
                      response);
  internal::CountCall(sc_, "Stop", absl::StatusCode::kOk, start);
  return reactor;
}

grpc::ServerUnaryReactor* MotionServiceImpl::WaitMotion(
    grpc::CallbackServerContext* ctx, const v1::WaitMotionRequest* request,
    v1::WaitMotionResponse* response) {
  MotionRuntime& rt = *sc_.motion;
  absl::StatusOr<MotionEntry> entry = FindMotion(rt, request->motion_id());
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
  ticker_->Add(
      reactor, [ctx, reactor, response, e, &rt, deadline, start, &sc](int64_t) {
        absl::Status end;
        if (core::IsFinal(e.motion->outcome())) {
          *response->mutable_motion() = internal::ToProto(e, rt.clock());
        } else if (ctx->IsCancelled()) {
          end = absl::CancelledError("the client cancelled the wait");
        } else if (std::chrono::system_clock::now() > deadline) {
          end = absl::DeadlineExceededError(absl::StrCat(
              "motion ", e.motion->id(), " is still ",
              core::ToString(e.motion->outcome()), " at the call's deadline"));
        } else {
          return true;
        }
        reactor->Finish(ToGrpcStatus(end));
        internal::CountCall(sc, "WaitMotion", end.code(), start);
        return false;
      });
  return reactor;
}

grpc::ServerUnaryReactor* MotionServiceImpl::GetMotion(
    grpc::CallbackServerContext* ctx, const v1::GetMotionRequest* request,
    v1::GetMotionResponse* response) {
  return internal::Unary(ctx, sc_, "GetMotion", *request, response,
                         [&]() -> absl::Status {
                           absl::StatusOr<MotionEntry> e =
                               FindMotion(*sc_.motion, request->motion_id());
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
                               FindMotion(rt, request->motion_id());
                           if (!e.ok()) return e.status();
                           internal::FillRecord(*e, rt.controller().period_s(),
                                                rt.clock(), response);
                           return absl::OkStatus();
                         });
}

grpc::ServerWriteReactor<v1::StreamStateResponse>*
MotionServiceImpl::StreamState(grpc::CallbackServerContext* ctx,
                               const v1::StreamStateRequest* request) {
  absl::StatusOr<internal::OpenedStream> opened =
      internal::OpenStream(ctx, sc_, "StreamState");
  if (!opened.ok()) return new RefusedStream(opened.status());
  int64_t interval_ns = 10'000'000;
  if (request->has_interval()) interval_ns = DurationToNs(request->interval());
  if (interval_ns < 1'000'000 || interval_ns > 60'000'000'000) {
    return new RefusedStream(InvalidField(
        "interval",
        absl::StrCat("interval = ", static_cast<double>(interval_ns) * 1e-9,
                     " s is outside [1 ms (1 kHz), 60 s]")));
  }
  absl::StatusOr<core::WorkFrame> frame =
      sc_.cell->Snapshot()->Frame("frame", request->frame());
  if (!frame.ok()) return new RefusedStream(frame.status());
  return new StateStream(sc_, ticker_, ctx, interval_ns, request->frame(),
                         *frame, *std::move(opened));
}

grpc::ServerUnaryReactor* DebugServiceImpl::InjectFault(
    grpc::CallbackServerContext* ctx, const v1::InjectFaultRequest* request,
    v1::InjectFaultResponse* response) {
  return internal::Unary(
      ctx, sc_, "InjectFault", *request, response, [&]() -> absl::Status {
        core::SimBackend* sim = sc_.motion->sim();
        if (sim == nullptr) {
          return absl::FailedPreconditionError(
              absl::StrCat("backend \"", sc_.motion->backend_name(),
                           "\" has no fault injection (only \"sim\")"));
        }
        const bool clear = request->clear();
        switch (request->fault()) {
          case v1::SIMULATED_FAULT_DRIVE_THETA1:
          case v1::SIMULATED_FAULT_DRIVE_THETA4:
          case v1::SIMULATED_FAULT_ENCODER_DROPOUT:
          case v1::SIMULATED_FAULT_COMM_TIMEOUT: {
            const core::SimFault f =
                request->fault() == v1::SIMULATED_FAULT_DRIVE_THETA1
                    ? core::SimFault::kDriveTheta1
                : request->fault() == v1::SIMULATED_FAULT_DRIVE_THETA4
                    ? core::SimFault::kDriveTheta4
                : request->fault() == v1::SIMULATED_FAULT_ENCODER_DROPOUT
                    ? core::SimFault::kEncoderDropout
                    : core::SimFault::kCommTimeout;
            if (clear) {
              sim->ClearFault(f);
            } else {
              sim->InjectFault(f);
            }
            break;
          }
          case v1::SIMULATED_FAULT_EMERGENCY_STOP:
            sim->SetEmergencyStop(!clear);
            break;
          default:
            return InvalidField("fault",
                                absl::StrCat("fault = ", request->fault(),
                                             " is not a simulated fault"));
        }
        sc_.log->Warning(
            "debug", absl::StrCat("fault=", request->fault(), " clear=", clear,
                                  " peer=", ctx->peer()));
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
