#include "d2delta/server/rpc_metrics.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace d2delta::server {

void RpcMetrics::Record(absl::string_view method, absl::string_view protocol,
                        absl::StatusCode code, double seconds) {
  const size_t bucket =
      std::lower_bound(kBucketsS.begin(), kBucketsS.end(), seconds) -
      kBucketsS.begin();  // == size(): only in +Inf
  std::lock_guard<std::mutex> lock(mu_);
  const Key key{std::string(method), std::string(protocol)};
  ++counts_[{key, code}];
  Latency& l = latency_[key];
  if (bucket < l.buckets.size()) ++l.buckets[bucket];
  ++l.count;
  l.sum_s += seconds;
}

void RpcMetrics::AppendExposition(std::string* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  absl::StrAppend(out,
                  "# HELP d2delta_rpc_requests_total Calls finished, by "
                  "method, gRPC status code and protocol (grpc, or connect: "
                  "HTTP).\n"
                  "# TYPE d2delta_rpc_requests_total counter\n");
  for (const auto& [key, n] : counts_) {
    absl::StrAppend(out, "d2delta_rpc_requests_total{method=\"",
                    key.first.first, "\",code=\"",
                    absl::StatusCodeToString(key.second), "\",protocol=\"",
                    key.first.second, "\"} ", n, "\n");
  }
  absl::StrAppend(out,
                  "# HELP d2delta_rpc_duration_seconds Time from a call's "
                  "start to its end (streams: their lifetime).\n"
                  "# TYPE d2delta_rpc_duration_seconds histogram\n");
  for (const auto& [key, l] : latency_) {
    const std::string labels = absl::StrCat("method=\"", key.first,
                                            "\",protocol=\"", key.second, "\"");
    uint64_t cumulative = 0;
    for (size_t i = 0; i < kBucketsS.size(); ++i) {
      cumulative += l.buckets[i];
      absl::StrAppend(out, "d2delta_rpc_duration_seconds_bucket{", labels,
                      ",le=\"", absl::StrFormat("%g", kBucketsS[i]), "\"} ",
                      cumulative, "\n");
    }
    absl::StrAppend(
        out, "d2delta_rpc_duration_seconds_bucket{", labels, ",le=\"+Inf\"} ",
        l.count, "\n", "d2delta_rpc_duration_seconds_sum{", labels, "} ",
        absl::StrFormat("%.9g", l.sum_s), "\n",
        "d2delta_rpc_duration_seconds_count{", labels, "} ", l.count, "\n");
  }
}

}  // namespace d2delta::server
