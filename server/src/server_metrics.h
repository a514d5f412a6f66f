#ifndef D2DELTA_SERVER_SRC_SERVER_METRICS_H_
#define D2DELTA_SERVER_SRC_SERVER_METRICS_H_

// Internal: the whole /metrics page (docs/operating.md, Metrics): the
// calls, the control loop, faults, the lease, the bus, streams, the audit
// trail.

#include <string>

#include "d2delta/server/rpc_metrics.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/stream_budget.h"

namespace d2delta::server::internal {

struct MetricsSources {
  const RpcMetrics* rpc = nullptr;
  MotionRuntime* motion = nullptr;
  const StreamBudget* streams = nullptr;
  const AuditLog* audit = nullptr;
};

std::string RenderMetrics(const MetricsSources& sources);

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_SERVER_METRICS_H_
