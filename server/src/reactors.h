#ifndef D2DELTA_SERVER_SRC_REACTORS_H_
#define D2DELTA_SERVER_SRC_REACTORS_H_

// Internal: what every handler shares besides unary.h. Authorize() is the
// call's access check (docs/security.md): unary handlers reach it through
// internal::Unary, streaming ones call it first and answer a denial with a
// Refused reactor.

#include <google/protobuf/message.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/strings/strip.h"
#include "absl/time/clock.h"
#include "d2delta/server/access.h"
#include "d2delta/server/rpc_metrics.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/service_context.h"
#include "d2delta/server/status_mapping.h"
#include "d2delta/server/stream_budget.h"
#include "peer.h"

namespace d2delta::server::internal {

/// The caller of this call, or why it may not call `method` of the
/// service `sc` serves.
inline absl::StatusOr<Caller> Authorize(const grpc::CallbackServerContext* ctx,
                                        const ServiceContext& sc,
                                        absl::string_view method) {
  std::vector<absl::string_view> values;
  const auto range = ctx->client_metadata().equal_range("authorization");
  for (auto it = range.first; it != range.second; ++it) {
    values.emplace_back(it->second.data(), it->second.size());
  }
  return sc.access->Authorize(sc.service, method, values,
                              internal::PeerOf(ctx));
}

/// Short text of a message for the audit trail (at most 400 bytes).
inline std::string AuditText(const google::protobuf::Message& message) {
  std::string text = message.ShortDebugString();
  if (text.size() > 400) text = text.substr(0, 397) + "...";
  return text;
}

/// Writes the audit line of a call to `method` of sc's service, if that
/// method is audited (Authorizer::Audited). `caller`: the caller's name,
/// or empty when the call was refused before one was known.
inline void AuditCall(const grpc::CallbackServerContext* ctx,
                      const ServiceContext& sc, absl::string_view method,
                      absl::string_view caller, const absl::Status& status,
                      const google::protobuf::Message* request,
                      const google::protobuf::Message* response) {
  if (sc.audit == nullptr || !sc.access->Audited(sc.service, method)) return;
  AuditEntry e;
  e.time = absl::Now();
  e.caller = caller.empty() ? "(refused)" : std::string(caller);
  e.peer = internal::PeerOf(ctx);
  e.method = absl::StrCat(sc.service, "/", method);
  e.code = status.code();
  e.message = std::string(status.message());
  if (request != nullptr) e.request = AuditText(*request);
  if (response != nullptr && status.ok()) e.response = AuditText(*response);
  if (absl::Status s = sc.audit->Record(e); !s.ok()) {
    sc.log->Error("audit", s.message());
  }
}

/// Counts one call in the metrics (d2delta_rpc_*), timed from `start`.
/// `protocol`: ProtocolOf(ctx).
inline void CountCall(const ServiceContext& sc, absl::string_view method,
                      absl::string_view protocol, absl::StatusCode code,
                      std::chrono::steady_clock::time_point start) {
  if (sc.metrics == nullptr) return;
  sc.metrics->Record(
      absl::StrCat(sc.service, "/", method), protocol, code,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count());
}

/// A streaming call's entry in the metrics: counted when the reactor is
/// destroyed (OnDone), with the code it finished with (set_code; default
/// OK) and its lifetime.
class CallRecord {
 public:
  CallRecord(const grpc::ServerContextBase* ctx, const ServiceContext& sc,
             absl::string_view method)
      : sc_(sc),
        method_(method),
        protocol_(ProtocolOf(ctx)),
        start_(std::chrono::steady_clock::now()) {}
  ~CallRecord() { CountCall(sc_, method_, protocol_, code_, start_); }
  CallRecord(const CallRecord&) = delete;
  CallRecord& operator=(const CallRecord&) = delete;
  void set_code(absl::StatusCode code) { code_ = code; }
  void set_code(const grpc::Status& status) {
    code_ = static_cast<absl::StatusCode>(status.error_code());
  }

 private:
  const ServiceContext& sc_;  // the service's, which outlives its calls
  const std::string method_;
  const absl::string_view protocol_;  // a literal
  const std::chrono::steady_clock::time_point start_;
  absl::StatusCode code_ = absl::StatusCode::kOk;
};

/// Who counts as one client for the stream limits: the token's name when
/// authentication is on, else the peer's address without its port (one
/// machine, however many connections).
inline std::string ClientKey(const Caller& caller, const std::string& peer,
                             bool authenticated) {
  if (authenticated) return "caller " + caller.name;
  // A machine is one client over gRPC and HTTP alike (PeerOf: "http:...").
  absl::string_view p = peer;
  absl::ConsumePrefix(&p, "http:");
  if (absl::StartsWith(p, "unix:")) return std::string(p);
  const size_t colon = p.rfind(':');
  return std::string(colon == absl::string_view::npos ? p : p.substr(0, colon));
}

/// A streaming call that may start: its caller, and its place in the
/// stream budget (held by the reactor, given back when it is destroyed).
struct OpenedStream {
  Caller caller;
  StreamBudget::Ticket ticket;
};

/// Authorize, then take a place in the stream budget (RESOURCE_EXHAUSTED
/// naming the limit when the client or the server is at it).
inline absl::StatusOr<OpenedStream> OpenStream(
    const grpc::CallbackServerContext* ctx, const ServiceContext& sc,
    absl::string_view method) {
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<Caller> caller = Authorize(ctx, sc, method);
  if (!caller.ok()) {
    AuditCall(ctx, sc, method, "", caller.status(), nullptr, nullptr);
    CountCall(sc, method, ProtocolOf(ctx), caller.status().code(), start);
    return caller.status();
  }
  absl::StatusOr<StreamBudget::Ticket> ticket = sc.streams->Acquire(
      ClientKey(*caller, internal::PeerOf(ctx), sc.access->enabled()));
  if (!ticket.ok()) {
    sc.log->Warning("stream", absl::StrCat("refused method=", method,
                                           " caller=", caller->name,
                                           " peer=", internal::PeerOf(ctx), " ",
                                           ticket.status().message()));
    CountCall(sc, method, ProtocolOf(ctx), ticket.status().code(), start);
    return ticket.status();
  }
  return OpenedStream{*std::move(caller), *std::move(ticket)};
}

/// A streaming call refused before it starts (denied, or a bad request):
/// finishes at once with `status`. Base is the call's reactor type
/// (grpc::ServerWriteReactor<Response>, ServerReadReactor<Request>,
/// ServerBidiReactor<Request, Response>).
template <typename Base>
class Refused final : public Base {
 public:
  explicit Refused(const absl::Status& status) {
    this->Finish(ToGrpcStatus(status));
  }
  void OnDone() override { delete this; }
};

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_REACTORS_H_
