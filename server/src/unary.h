#ifndef D2DELTA_SERVER_SRC_UNARY_H_
#define D2DELTA_SERVER_SRC_UNARY_H_

// Internal: the one path every unary handler takes. It checks the deadline,
// runs the handler, turns exceptions into INTERNAL (a bug), maps the status,
// logs one line at debug level, and finishes the reactor. Authorisation
// (issue 9) slots in here.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <exception>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "d2delta/server/service_context.h"
#include "d2delta/server/status_mapping.h"

namespace d2delta::server::internal {

template <typename Handler>
grpc::ServerUnaryReactor* Unary(grpc::CallbackServerContext* ctx,
                                const ServiceContext& sc,
                                absl::string_view method, Handler&& handler) {
  const auto start = std::chrono::steady_clock::now();
  absl::Status status;
  if (ctx->deadline() < std::chrono::system_clock::now()) {
    status = absl::DeadlineExceededError(
        absl::StrCat(method, ": the deadline passed before the call started"));
  } else {
    try {
      status = handler();
    } catch (const std::exception& e) {
      status = absl::InternalError(absl::StrCat(method, ": ", e.what()));
    }
  }
  grpc::ServerUnaryReactor* reactor = ctx->DefaultReactor();
  reactor->Finish(ToGrpcStatus(status));
  if (sc.log->Enabled(LogLevel::kDebug) ||
      status.code() == absl::StatusCode::kInternal) {
    const double us = std::chrono::duration<double, std::micro>(
                          std::chrono::steady_clock::now() - start)
                          .count();
    sc.log->Log(status.code() == absl::StatusCode::kInternal ? LogLevel::kError
                                                             : LogLevel::kDebug,
                "rpc",
                absl::StrCat("method=", method, " peer=", ctx->peer(),
                             " code=", absl::StatusCodeToString(status.code()),
                             " us=", static_cast<long>(us)));
  }
  return reactor;
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_UNARY_H_
