#ifndef D2DELTA_SERVER_SRC_UNARY_H_
#define D2DELTA_SERVER_SRC_UNARY_H_

// Internal: the one path every unary handler takes. It checks the deadline
// and the caller's access (reactors.h), runs the handler, turns exceptions
// into INTERNAL (a bug), maps the status, logs one line at debug level
// (with the caller's name), and finishes the reactor.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <exception>
#include <type_traits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "d2delta/server/service_context.h"
#include "d2delta/server/status_mapping.h"
#include "reactors.h"

namespace d2delta::server::internal {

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
  absl::StatusOr<Caller> caller;
  if (ctx->deadline() < std::chrono::system_clock::now()) {
    status = absl::DeadlineExceededError(
        absl::StrCat(method, ": the deadline passed before the call started"));
  } else if (caller = Authorize(ctx, sc, method); !caller.ok()) {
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
  AuditCall(ctx, sc, method, caller.ok() ? caller->name : "", status, &request,
            response);
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  reactor->Finish(ToGrpcStatus(status));
  CountCall(sc, method, status.code(), start);
  if (sc.log->Enabled(LogLevel::kDebug) ||
      status.code() == absl::StatusCode::kInternal) {
    const double us = std::chrono::duration<double, std::micro>(
                          std::chrono::steady_clock::now() - start)
                          .count();
    sc.log->Log(status.code() == absl::StatusCode::kInternal ? LogLevel::kError
                                                             : LogLevel::kDebug,
                "rpc",
                absl::StrCat("method=", method,
                             " caller=", caller.ok() ? caller->name : "-",
                             " peer=", ctx->peer(),
                             " code=", absl::StatusCodeToString(status.code()),
                             " us=", static_cast<long>(us)));
  }
  return reactor;
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_UNARY_H_
