#ifndef D2DELTA_SERVER_SERVICE_CONTEXT_H_
#define D2DELTA_SERVER_SERVICE_CONTEXT_H_

/// @file
/// What every service adapter shares: settings, the geometry in use (which a
/// calibration may replace while calls run) and the logger.

#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "absl/time/time.h"
#include "d2delta/core/geometry.h"
#include "d2delta/server/runtime_names.h"

namespace d2delta::server {

class Authorizer;
class StreamBudget;
class RpcMetrics;
class ReplyDelays;

struct ServiceContext {
  const ServerSettings* settings = nullptr;
  GeometryStore* geometry = nullptr;
  const Logger* log = nullptr;
  absl::Time start_time;
  MotionRuntime* motion = nullptr;
  CellStore* cell = nullptr;  ///< Taught points, frames, tool offset.
  /// Decides every call (docs/security.md). Never null in a server.
  const Authorizer* access = nullptr;
  /// Bounds the streaming calls open at once. Never null in a server.
  StreamBudget* streams = nullptr;
  /// The audit trail; null: none (tests that build contexts by hand).
  AuditLog* audit = nullptr;
  /// Call counts and latencies; null: not counted.
  RpcMetrics* metrics = nullptr;
  /// The answers of calls with a request_id (safe retries); null: request
  /// ids are ignored (tests that build contexts by hand).
  RequestIds* request_ids = nullptr;
  /// DebugService.DelayReplies' delays; null: none.
  ReplyDelays* reply_delays = nullptr;
  /// The full name of the service this copy serves ("d2delta.v1.X"), for
  /// the access check.
  const char* service = "";
};

/// `context` for the service named `service` (its service_full_name()).
inline ServiceContext ForService(ServiceContext context, const char* service) {
  context.service = service;
  return context;
}

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_SERVICE_CONTEXT_H_
