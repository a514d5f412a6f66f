#ifndef D2DELTA_SERVER_SRC_REQUEST_ID_H_
#define D2DELTA_SERVER_SRC_REQUEST_ID_H_

// Internal: a mutating call's request_id (AIP-155, runtime::RequestIds).
// The adapter of a call with a request_id looks it up before running it:
// a retry of a call that succeeded gets the first answer (the response is
// filled in, nothing runs), the same id with another request is
// INVALID_ARGUMENT (REQUEST_ID_REUSED), one whose first call still runs is
// ABORTED (REQUEST_IN_PROGRESS); a new one runs, and Done remembers its
// answer if it succeeded.

#include <grpcpp/grpcpp.h>

#include <string>

#include "absl/status/status.h"
#include "d2delta/server/service_context.h"
#include "google/protobuf/message.h"
#include "unary.h"

namespace d2delta::server::internal {

class RequestIdCall {
 public:
  /// `persisted`: the method's effect is persisted (its answer survives a
  /// restart). `response` is filled when the call is a retry.
  RequestIdCall(const grpc::CallbackServerContext* ctx,
                const ServiceContext& sc, const char* method,
                const google::protobuf::Message& request,
                google::protobuf::Message* response, bool persisted);

  /// Answer the call with this now (a retry's OK, or an error), without
  /// running it.
  const std::optional<absl::Status>& answer() const { return answer_; }
  /// After running it: remembers `status`'s answer (the response) if OK,
  /// else forgets the id (a failed call had no effect: a retry runs it).
  void Done(const absl::Status& status);
  /// A call that never got to Done (a handler that threw) frees its id.
  ~RequestIdCall();
  RequestIdCall(const RequestIdCall&) = delete;
  RequestIdCall& operator=(const RequestIdCall&) = delete;

 private:
  const ServiceContext& sc_;
  google::protobuf::Message* const response_;
  std::string key_;  // empty: no request_id, or answered
  std::optional<absl::Status> answer_;
};

/// internal::Unary for a method whose request has a request_id: a retry is
/// answered as the first call was, and `handler` runs once per id.
template <typename Request, typename Response, typename Handler>
grpc::ServerUnaryReactor* UnaryOnce(grpc::CallbackServerContext* ctx,
                                    const ServiceContext& sc,
                                    const char* method, const Request& request,
                                    Response* response, bool persisted,
                                    Handler&& handler) {
  return Unary(ctx, sc, method, request, response, [&]() -> absl::Status {
    RequestIdCall once(ctx, sc, method, request, response, persisted);
    if (once.answer().has_value()) return *once.answer();
    const absl::Status status = handler();
    once.Done(status);
    return status;
  });
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_REQUEST_ID_H_
