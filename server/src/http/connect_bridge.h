#ifndef D2DELTA_SERVER_SRC_HTTP_CONNECT_BRIDGE_H_
#define D2DELTA_SERVER_SRC_HTTP_CONNECT_BRIDGE_H_

// Internal: Connect calls -> the very same gRPC handlers. Every HTTP call
// goes through the server's in-process channel with the generic stub, so
// tokens, roles, the audit trail, limits and metrics apply as for gRPC
// (docs/http.md). The bridge blocks only HTTP threads (unary: until the
// call ends; streams: while waiting for the next message), never a gRPC
// callback thread.

#include <google/protobuf/descriptor.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/server/access.h"
#include "d2delta/server/rpc_metrics.h"
#include "http/connect_protocol.h"

namespace d2delta::server::http {

/// What the HTTP layer read from one request.
struct CallRequest {
  /// "/d2delta.v1.Service/Method".
  std::string path;
  /// The message, binary proto, already decoded and checked.
  std::string message;
  /// The Authorization header ("Bearer TOKEN"), or empty.
  std::string authorization;
  /// "http:ipv4:A:P": the client, for logs, audit and stream limits.
  std::string peer;
  /// Connect-Timeout-Ms; nullopt: none.
  std::optional<int64_t> timeout_ms;
};

/// A method the bridge can serve, found by path.
struct MethodInfo {
  const google::protobuf::MethodDescriptor* method = nullptr;
  bool server_streaming = false;
  /// Client or bidi streaming: refused over HTTP (RefuseClientStream).
  bool client_streaming = false;
  /// idempotency_level NO_SIDE_EFFECTS: may be called with GET.
  bool get_allowed = false;
};

/// The binary answer of a unary call, or its failure.
struct UnaryResult {
  grpc::Status status;
  std::string message;
};

class ConnectStream;

class ConnectBridge {
 public:
  /// `channel`: the server's in-process channel. `access` and `metrics`
  /// are the server's; they outlive the bridge.
  ConnectBridge(std::shared_ptr<grpc::Channel> channel,
                const Authorizer* access, RpcMetrics* metrics);
  ~ConnectBridge();

  /// The method at `path` in package d2delta.v1. @return NOT_FOUND naming
  /// the path.
  absl::StatusOr<MethodInfo> Resolve(absl::string_view path) const;

  /// Runs a unary call and waits for its end (UNAVAILABLE once shutting
  /// down). Blocks the calling HTTP thread only.
  UnaryResult Unary(const CallRequest& request);

  /// Starts a server stream; read it with ConnectStream::Next.
  std::shared_ptr<ConnectStream> OpenStream(const CallRequest& request);

  /// A client- or bidi-streaming method: authorizes the caller exactly as
  /// the gRPC handler would, then refuses with UNIMPLEMENTED (reason
  /// NOT_SUPPORTED) naming the unary methods to use instead.
  grpc::Status RefuseClientStream(const MethodInfo& info,
                                  const CallRequest& request);

  /// Shutdown, first step: refuses new calls and cancels every stream
  /// (they never end by themselves); unary calls in flight go on.
  void CancelStreams();
  /// Shutdown, last step: cancels the unary calls still in flight too.
  void CancelAll();

 private:
  friend class ConnectStream;
  void Prepare(grpc::ClientContext* ctx, const CallRequest& request) const;
  bool Track(grpc::ClientContext* ctx, bool stream);
  void Untrack(grpc::ClientContext* ctx);

  std::shared_ptr<grpc::Channel> channel_;
  grpc::GenericStub stub_;
  const Authorizer* const access_;
  RpcMetrics* const metrics_;
  std::mutex mu_;
  std::set<grpc::ClientContext*> unary_;    // guarded by mu_
  std::set<grpc::ClientContext*> streams_;  // guarded by mu_
  bool closing_ = false;                    // guarded by mu_
};

/// One server stream over the bridge. The reactor reads ahead at most
/// kQueued messages; beyond that it stops reading, so gRPC's flow control
/// (and the handler's stall check) see a slow browser as they see a slow
/// gRPC client.
class ConnectStream final
    : public grpc::ClientBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  static constexpr size_t kQueued = 8;

  enum class Event { kMessage, kEnd, kIdle };
  /// Waits up to `wait` for the next message (binary, in *message) or the
  /// end (status()). kIdle: neither came.
  Event Next(std::chrono::milliseconds wait, std::string* message);
  /// The call's final status (valid after Next returned kEnd).
  grpc::Status status();
  /// Cancels the call (the client went away) and waits for its end.
  void Close();
  ~ConnectStream() override;

  void OnReadDone(bool ok) override;
  void OnDone(const grpc::Status& status) override;

 private:
  friend class ConnectBridge;
  ConnectStream(ConnectBridge* bridge, const CallRequest& request);
  void Start(const std::string& path);

  ConnectBridge* const bridge_;
  grpc::ClientContext ctx_;
  grpc::ByteBuffer request_;
  grpc::ByteBuffer reading_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> queue_;  // guarded by mu_
  bool paused_ = false;            // guarded by mu_: no read outstanding
  bool closed_ = false;            // guarded by mu_: Close was called
  bool done_ = false;              // guarded by mu_
  bool tracked_ = false;
  grpc::Status status_;  // guarded by mu_
};

/// "ipv4:A:P" / "ipv6:[A]:P" with the prefix "http:".
std::string HttpPeer(const std::string& remote_addr, int remote_port);

}  // namespace d2delta::server::http

#endif  // D2DELTA_SERVER_SRC_HTTP_CONNECT_BRIDGE_H_
