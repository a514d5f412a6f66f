#ifndef D2DELTA_SERVER_SRC_PEER_H_
#define D2DELTA_SERVER_SRC_PEER_H_

// Internal: who a call comes from. HTTP calls (the Connect protocol,
// http/connect_bridge.h) reach the handlers through the server's in-process
// channel, whose peer is the same for every browser ("unknown" in gRPC
// 1.51); the bridge sends each client's real address in kHttpPeerMetadata,
// which is believed only from the in-process peer: a network client cannot
// claim another address by sending it (tests/python/test_http.py).

#include <grpcpp/grpcpp.h>

#include <string>

#include "absl/strings/string_view.h"

namespace d2delta::server::internal {

/// The metadata key carrying an HTTP client's address ("http:ipv4:A:P").
inline constexpr char kHttpPeerMetadata[] = "x-d2delta-http-peer";
/// Whether the call came over the in-process channel: every network
/// transport names its peer "scheme:address" (ipv4:, ipv6:, unix:), the
/// in-process one does not ("unknown"; "inproc" in some gRPC versions).
inline bool InProcess(const grpc::ServerContextBase* ctx) {
  return ctx->peer().find(':') == std::string::npos;
}

/// The HTTP client's address if the call came through the bridge, else "".
inline std::string HttpPeerOf(const grpc::ServerContextBase* ctx) {
  if (!InProcess(ctx)) return "";
  const auto it = ctx->client_metadata().find(kHttpPeerMetadata);
  if (it == ctx->client_metadata().end()) return "";
  return std::string(it->second.data(), it->second.size());
}

/// The caller's address for logs, the audit trail and the per-client
/// stream limits: gRPC's peer, or the HTTP client's through the bridge.
inline std::string PeerOf(const grpc::ServerContextBase* ctx) {
  std::string http = HttpPeerOf(ctx);
  return http.empty() ? ctx->peer() : http;
}

/// "connect" for calls through the HTTP bridge, else "grpc" (the metrics'
/// protocol label).
inline absl::string_view ProtocolOf(const grpc::ServerContextBase* ctx) {
  return HttpPeerOf(ctx).empty() ? "grpc" : "connect";
}

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_PEER_H_
