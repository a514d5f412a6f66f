#ifndef D2DELTA_SERVER_SRC_HTTP_HTTP_ENDPOINT_H_
#define D2DELTA_SERVER_SRC_HTTP_HTTP_ENDPOINT_H_

// Internal: d2deltad's HTTP listener (docs/http.md): the Connect protocol
// at /d2delta.v1.SERVICE/METHOD through the bridge, and the HMI's static
// files at /. It holds the HTTP-specific rules: content types, GET for
// side-effect-free methods, the stream limit, CORS, security headers, the
// Host check on loopback, and a shutdown that wakes every stream.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "d2delta/runtime/config.h"
#include "d2delta/server/runtime_names.h"
#include "http/connect_bridge.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace d2delta::server::http {

struct EndpointOptions {
  runtime::HttpSettings http;
  /// nullopt: plaintext (ResolveSettings confines it to loopback).
  std::optional<runtime::TlsSettings> tls;
  /// The largest request body (the JSON of the largest message gRPC takes).
  size_t max_body_bytes = 32 << 20;
};

class HttpEndpoint {
 public:
  /// Binds and serves. `bridge` and `log` outlive the endpoint.
  /// @return UNAVAILABLE when the address cannot be bound, INTERNAL when
  /// the TLS context cannot be made.
  static absl::StatusOr<std::unique_ptr<HttpEndpoint>> Start(
      const EndpointOptions& options, ConnectBridge* bridge, const Logger* log);
  ~HttpEndpoint();

  /// host:port bound.
  const std::string& address() const { return address_; }
  /// "http://host:port/" or "https://...".
  std::string url() const;
  /// Refuses new requests (503) and ends every stream now; the listener
  /// stays up until Stop.
  void BeginShutdown();
  /// Cancels what is left, stops the listener and joins its threads,
  /// waiting at most `max_wait`. @return false when a thread was still busy
  /// then (a client trickling its request, which cpp-httplib's per-read
  /// timeout does not bound): the listener thread is detached, and the
  /// caller must then leak the endpoint and its bridge (the process is
  /// exiting). Called by the destructor (without bound) if not before.
  bool Stop(std::chrono::milliseconds max_wait);

 private:
  HttpEndpoint(const EndpointOptions& options, ConnectBridge* bridge,
               const Logger* log);
  void Route();
  void Call(const httplib::Request& req, httplib::Response& res, bool get);
  void Unary(const MethodInfo& info, const CallRequest& base,
             const std::string& body, Codec codec, httplib::Response& res);
  void Stream(const MethodInfo& info, const CallRequest& base,
              const httplib::Request& req, httplib::Response& res);
  bool PreRoute(const httplib::Request& req, httplib::Response& res);
  /// A place among http.max_streams (streams and long polls), or null.
  std::shared_ptr<void> TakeStreamSlot();
  grpc::Status TooManyStreams() const;
  bool HostAllowed(const std::string& host) const;

  const EndpointOptions options_;
  ConnectBridge* const bridge_;
  const Logger* const log_;
  const bool loopback_;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool listen_done_ = false;  // guarded by mu_
  bool stopped_ = false;
  std::string address_;
  std::atomic<bool> closing_{false};
  std::atomic<int> streams_{0};
};

}  // namespace d2delta::server::http

#endif  // D2DELTA_SERVER_SRC_HTTP_HTTP_ENDPOINT_H_
