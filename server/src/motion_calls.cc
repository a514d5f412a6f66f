#include "motion_calls.h"

#include <chrono>
#include <limits>
#include <optional>

#include "absl/strings/str_cat.h"
#include "d2delta/server/runtime_names.h"
#include "motion_convert.h"

namespace d2delta::server::internal {

bool HasDeadline(const grpc::CallbackServerContext* ctx) {
  return ctx->deadline() < std::chrono::system_clock::time_point::max() -
                               std::chrono::hours(24 * 365);
}

int64_t StartDeadlineNs(const grpc::CallbackServerContext* ctx,
                        const core::Clock& clock) {
  const auto deadline = ctx->deadline();
  if (!HasDeadline(ctx)) return std::numeric_limits<int64_t>::max();
  const int64_t remaining_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(
          deadline - std::chrono::system_clock::now())
          .count();
  return clock.NowNs() + remaining_ns;
}

v1::RobotState StateNow(const ServiceContext& sc, const std::string& frame_id,
                        const core::WorkFrame& frame) {
  MotionRuntime& rt = *sc.motion;
  v1::RobotState state = internal::ToProto(
      rt.controller().Snapshot(), *sc.geometry->Get(), rt.leases(), rt.clock(),
      *sc.cell->Snapshot(), frame_id, frame);
  internal::FillBusDiagnostics(rt.backend(), &state);
  state.set_realtime(rt.controller().realtime());
  // The override as set, not as the loop last published it: a state read
  // right after SetSpeedOverride shows the new value.
  state.set_speed_override_percent(rt.controller().speed_override() * 100.0);
  return state;
}

}  // namespace d2delta::server::internal
