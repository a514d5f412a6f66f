#ifndef D2DELTA_SERVER_SRC_UNARY_H_
#define D2DELTA_SERVER_SRC_UNARY_H_

// Internal: the one path every unary handler takes. It checks the deadline
// and the caller's access (reactors.h), runs the handler, turns exceptions
// into INTERNAL (a bug), maps the status, logs one line at debug level
// (with the caller's name), and finishes the reactor; at once (Unary) or
// when a hand-over answers (DeferredUnary).

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/service_context.h"
#include "d2delta/server/status_mapping.h"
#include "reactors.h"

namespace d2delta::server::internal {

/// Audits, finishes `reactor` with `status`, counts and logs the call
/// (the end of every unary call).
inline void EndUnary(grpc::CallbackServerContext* ctx, const ServiceContext& sc,
                     absl::string_view method, const std::string& caller,
                     const absl::Status& status,
                     const google::protobuf::Message& request,
                     const google::protobuf::Message* response,
                     std::chrono::steady_clock::time_point start,
                     grpc::ServerUnaryReactor* reactor) {
  // Everything that reads the call (its context, request, caller) happens
  // before Finish: a call answered from another thread (a hand-over) may be
  // done, and its reactor deleted, as soon as Finish returns.
  AuditCall(ctx, sc, method, caller, status, &request, response);
  CountCall(sc, method, ProtocolOf(ctx), status.code(), start);
  if (sc.log->Enabled(LogLevel::kDebug) ||
      status.code() == absl::StatusCode::kInternal) {
    const double us = std::chrono::duration<double, std::micro>(
                          std::chrono::steady_clock::now() - start)
                          .count();
    sc.log->Log(status.code() == absl::StatusCode::kInternal ? LogLevel::kError
                                                             : LogLevel::kDebug,
                "rpc",
                absl::StrCat("method=", method,
                             " caller=", caller.empty() ? "-" : caller,
                             " peer=", internal::PeerOf(ctx),
                             " code=", absl::StatusCodeToString(status.code()),
                             " us=", static_cast<long>(us)));
  }
  reactor->Finish(ToGrpcStatus(status));
}

// The deadline and the caller's access, checked before any handler runs.
inline absl::StatusOr<Caller> Admit(grpc::CallbackServerContext* ctx,
                                    const ServiceContext& sc,
                                    absl::string_view method) {
  if (ctx->deadline() < std::chrono::system_clock::now()) {
    return util::WithErrorInfo(
        absl::DeadlineExceededError(absl::StrCat(
            method, ": the deadline passed before the call started")),
        util::kReasonDeadlinePassed);
  }
  return Authorize(ctx, sc, method);
}

/// `request` and `response` are the call's (for the audit trail).
template <typename Handler>
grpc::ServerUnaryReactor* Unary(grpc::CallbackServerContext* ctx,
                                const ServiceContext& sc,
                                absl::string_view method,
                                const google::protobuf::Message& request,
                                const google::protobuf::Message* response,
                                Handler&& handler) {
  const auto start = std::chrono::steady_clock::now();
  absl::Status status;
  absl::StatusOr<Caller> caller = Admit(ctx, sc, method);
  if (!caller.ok()) {
    status = caller.status();
  } else {
    try {
      // A handler may take the caller (for the audit trail), or nothing.
      if constexpr (std::is_invocable_v<Handler, const Caller&>) {
        status = handler(*caller);
      } else {
        status = handler();
      }
    } catch (const std::exception& e) {
      status = absl::InternalError(absl::StrCat(method, ": ", e.what()));
    }
  }
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  EndUnary(ctx, sc, method, caller.ok() ? caller->name : "", status, request,
           response, start, reactor);
  return reactor;
}

/// A unary call answered later, from another thread (a hand-over, see
/// MotionRuntime): Answer() exactly once. A client that cancels or whose
/// deadline passes cancels the HandOver, which then answers CANCELLED; the
/// call is never finished before its answer, so whoever holds the reactor
/// may use it until then.
class DeferredUnaryReactor final : public grpc::ServerUnaryReactor {
 public:
  DeferredUnaryReactor(grpc::CallbackServerContext* ctx,
                       const ServiceContext& sc, absl::string_view method,
                       const google::protobuf::Message& request,
                       const google::protobuf::Message* response,
                       std::string caller)
      : ctx_(ctx),
        sc_(sc),
        method_(method),
        request_(request),
        response_(response),
        caller_(std::move(caller)) {}

  /// Cancelled with the call.
  const std::shared_ptr<HandOver>& handover() const { return handover_; }
  /// Ends the call (audit, metrics, log). After it, `this` may be gone.
  void Answer(const absl::Status& status) {
    EndUnary(ctx_, sc_, method_, caller_, status, request_, response_, start_,
             this);
  }

  void OnCancel() override { handover_->Cancel(); }
  void OnDone() override { delete this; }

 private:
  grpc::CallbackServerContext* const ctx_;
  const ServiceContext& sc_;
  const absl::string_view method_;
  const google::protobuf::Message& request_;
  const google::protobuf::Message* const response_;
  const std::string caller_;
  const std::chrono::steady_clock::time_point start_ =
      std::chrono::steady_clock::now();
  const std::shared_ptr<HandOver> handover_ = std::make_shared<HandOver>();
};

/// Like Unary, for a handler that answers later: `handler(caller, reactor)`
/// returns a status to answer at once (an error, or OK when the handler is
/// done already), or std::nullopt when it has started a hand-over that will
/// call reactor->Answer().
template <typename Handler>
grpc::ServerUnaryReactor* DeferredUnary(
    grpc::CallbackServerContext* ctx, const ServiceContext& sc,
    absl::string_view method, const google::protobuf::Message& request,
    const google::protobuf::Message* response, Handler&& handler) {
  absl::StatusOr<Caller> caller = Admit(ctx, sc, method);
  auto* reactor = new DeferredUnaryReactor(ctx, sc, method, request, response,
                                           caller.ok() ? caller->name : "");
  if (!caller.ok()) {
    reactor->Answer(caller.status());
    return reactor;
  }
  std::optional<absl::Status> now;
  try {
    now = handler(*caller, reactor);
  } catch (const std::exception& e) {
    now = absl::InternalError(absl::StrCat(method, ": ", e.what()));
  }
  if (now.has_value()) reactor->Answer(*now);
  return reactor;
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_UNARY_H_
