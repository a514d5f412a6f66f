#ifndef D2DELTA_SERVER_SRC_MOTION_CALLS_H_
#define D2DELTA_SERVER_SRC_MOTION_CALLS_H_

// Internal: what the motion service's calls share (motion_service.cc,
// state_stream.cc, jog_call.cc).

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/frames.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/service_context.h"
#include "d2delta/v1/motion_service.pb.h"

namespace d2delta::server::internal {

/// Whether the client set a deadline (gRPC reports none as the far future).
bool HasDeadline(const grpc::CallbackServerContext* ctx);

/// The call's gRPC deadline on the controller's clock: a motion that cannot
/// start before it is rejected by the loop.
int64_t StartDeadlineNs(const grpc::CallbackServerContext* ctx,
                        const core::Clock& clock);

/// The robot state now: the controller's snapshot, the tool by FK, the TCP
/// in `frame` (named `frame_id`; default: the robot frame), the lease and
/// the backend's bus counters.
v1::RobotState StateNow(const ServiceContext& sc,
                        const std::string& frame_id = "",
                        const core::WorkFrame& frame = core::WorkFrame{});

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_MOTION_CALLS_H_
