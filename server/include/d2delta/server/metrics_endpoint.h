#ifndef D2DELTA_SERVER_METRICS_ENDPOINT_H_
#define D2DELTA_SERVER_METRICS_ENDPOINT_H_

/// @file
/// GET /metrics over plain HTTP (cpp-httplib), for Prometheus. Read-only; on
/// loopback by default (config metrics.listen_address).

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"

namespace httplib {
class Server;
}

namespace d2delta::server {

class MetricsEndpoint {
 public:
  /// Listens on `listen_address` (host:port; port 0 picks a free one) and
  /// answers GET /metrics with render() (Prometheus text format 0.0.4) on
  /// a thread of its own. @return UNAVAILABLE if the address cannot be
  /// bound, INVALID_ARGUMENT if it is not host:port.
  static absl::StatusOr<std::unique_ptr<MetricsEndpoint>> Start(
      const std::string& listen_address, std::function<std::string()> render);
  ~MetricsEndpoint();
  MetricsEndpoint(const MetricsEndpoint&) = delete;
  MetricsEndpoint& operator=(const MetricsEndpoint&) = delete;

  /// host:port actually bound.
  const std::string& address() const { return address_; }

 private:
  MetricsEndpoint() = default;
  std::unique_ptr<httplib::Server> http_;
  std::thread thread_;
  std::string address_;
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_METRICS_ENDPOINT_H_
