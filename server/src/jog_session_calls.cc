// The motion service's unary jog sessions (StartJog, UpdateJog, EndJog):
// the streaming Jog call's jog, driven by one call per command, for clients
// without client streaming. The session lives in the runtime
// (runtime::JogSessions) between calls.

#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "jog_common.h"
#include "motion_calls.h"
#include "motion_convert.h"
#include "reactors.h"
#include "unary.h"

namespace d2delta::server {
namespace {

// The session `jog_id` if `lease_id` is the lease it runs under (renewed:
// each jog call is also the heartbeat).
absl::StatusOr<JogSessionEntry> SessionFor(MotionRuntime& rt,
                                           const std::string& lease_id,
                                           uint64_t jog_id, bool count) {
  absl::StatusOr<JogSessionEntry> e =
      count ? rt.jog_sessions().CountCommand(jog_id)
            : rt.jog_sessions().Find(jog_id);
  if (!e.ok()) return e.status();
  if (e->lease_id != lease_id) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "jog ", jog_id, " runs under another lease than lease_id '",
            lease_id, "'")),
        util::kReasonLeaseHeld, {{util::kMetaJogId, absl::StrCat(jog_id)}},
        "lease_id");
  }
  return e;
}

}  // namespace

grpc::ServerUnaryReactor* MotionServiceImpl::StartJog(
    grpc::CallbackServerContext* ctx, const v1::StartJogRequest* request,
    v1::StartJogResponse* response) {
  return internal::DeferredUnary(
      ctx, sc_, "StartJog", *request, response,
      [&](const Caller&, internal::DeferredUnaryReactor* reactor)
          -> std::optional<absl::Status> {
        MotionRuntime& rt = *sc_.motion;
        absl::StatusOr<internal::CheckedJogStart> start =
            internal::CheckJogStart(sc_, request->lease_id(), request->mode(),
                                    request->frame(), request->axis1_fraction(),
                                    request->axis2_fraction());
        if (!start.ok()) return start.status();
        JogSessionEntry entry;
        entry.lease_id = request->lease_id();
        entry.frame = start->frame;
        entry.start_ns = rt.clock().NowNs();
        rt.StartJog(
            std::move(start->request), reactor->handover(),
            [reactor, response, &rt, entry](
                absl::StatusOr<std::shared_ptr<core::JogSession>> jog) mutable {
              if (jog.ok()) {
                entry.jog = *jog;
                response->set_jog_id((*jog)->id());
                *response->mutable_deadman_timeout() =
                    internal::SecondsToDuration(
                        static_cast<double>(rt.settings().jog_timeout_ns) *
                        1e-9);
                rt.jog_sessions().Add(std::move(entry));
              }
              reactor->Answer(jog.status());
            });
        return std::nullopt;
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::UpdateJog(
    grpc::CallbackServerContext* ctx, const v1::UpdateJogRequest* request,
    v1::UpdateJogResponse* response) {
  return internal::Unary(
      ctx, sc_, "UpdateJog", *request, response, [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        absl::StatusOr<JogSessionEntry> e =
            SessionFor(rt, request->lease_id(), request->jog_id(), true);
        if (!e.ok()) return e.status();
        core::JogSession& jog = *e->jog;
        if (jog.finished()) return internal::JogEndStatus(sc_, jog, false);
        double f[2] = {0.0, 0.0};
        if (absl::Status s = internal::JogFractions(
                jog.options().mode, e->frame, request->axis1_fraction(),
                request->axis2_fraction(), f);
            !s.ok()) {
          return s;
        }
        if (absl::StatusOr<core::LeaseInfo> renewed =
                rt.leases().Renew(request->lease_id());
            !renewed.ok()) {
          return renewed.status();  // a lapsed lease ends the jog anyway
        }
        jog.Command(f[0], f[1], rt.clock().NowNs());
        const core::ControllerSnapshot snap = rt.controller().Snapshot();
        if (snap.active_jog_id == jog.id() && snap.jog_hold[0] != '\0') {
          response->set_limit(snap.jog_hold);
          v1::JogDirection inward;
          if (internal::LastHoldInward(jog, e->frame, &inward)) {
            *response->mutable_limit_inward() = inward;
          }
        }
        response->set_limit_holds(jog.hold_count());
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* MotionServiceImpl::EndJog(
    grpc::CallbackServerContext* ctx, const v1::EndJogRequest* request,
    v1::EndJogResponse* response) {
  return internal::DeferredUnary(
      ctx, sc_, "EndJog", *request, response,
      [&](const Caller&, internal::DeferredUnaryReactor* reactor)
          -> std::optional<absl::Status> {
        MotionRuntime& rt = *sc_.motion;
        absl::StatusOr<JogSessionEntry> e =
            SessionFor(rt, request->lease_id(), request->jog_id(), false);
        if (!e.ok()) return e.status();
        e->jog->End();  // brakes to rest, if it still runs
        // Answered once at rest, from the ticker (as WaitMotion).
        const ServiceContext& sc = sc_;
        ticker_->Add(reactor, [reactor, response, entry = *e, &sc](int64_t) {
          if (!entry.jog->finished() && !reactor->handover()->cancelled()) {
            return true;
          }
          if (entry.jog->finished()) {
            internal::FillJogSummary(sc, *entry.jog, entry.frame,
                                     entry.commands, entry.start_ns, response);
            reactor->Answer(absl::OkStatus());
          } else {
            reactor->Answer(util::WithErrorInfo(
                absl::CancelledError("the client cancelled EndJog"),
                util::kReasonCallerCancelled));
          }
          return false;
        });
        return std::nullopt;
      });
}

}  // namespace d2delta::server
