#ifndef D2DELTA_SERVER_RPC_METRICS_H_
#define D2DELTA_SERVER_RPC_METRICS_H_

/// @file
/// Counts and latencies of the server's calls, by method and status code,
/// in Prometheus text exposition format (docs/operating.md, Metrics).

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace d2delta::server {

class RpcMetrics {
 public:
  /// Upper bounds of the latency histogram's buckets, seconds (+Inf last).
  static constexpr std::array<double, 16> kBucketsS = {
      1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2,
      5e-2, 0.1,    0.25, 0.5,  1.0,    2.5,  5.0,  10.0};

  /// One finished call of `method` ("d2delta.v1.X/Method") that came in
  /// over `protocol` ("grpc", or "connect": HTTP). Thread-safe.
  void Record(absl::string_view method, absl::string_view protocol,
              absl::StatusCode code, double seconds);

  /// d2delta_rpc_requests_total{method,code,protocol} and
  /// d2delta_rpc_duration_seconds{method,protocol} (histogram), with HELP
  /// and TYPE.
  void AppendExposition(std::string* out) const;

 private:
  struct Latency {
    std::array<uint64_t, kBucketsS.size()> buckets{};  // not cumulative
    uint64_t count = 0;
    double sum_s = 0.0;
  };
  mutable std::mutex mu_;
  // (method, protocol) -> ...
  using Key = std::pair<std::string, std::string>;
  std::map<std::pair<Key, absl::StatusCode>, uint64_t> counts_;
  std::map<Key, Latency> latency_;
};

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_RPC_METRICS_H_
