#ifndef D2DELTA_SERVER_SRC_MOTION_CONVERT_H_
#define D2DELTA_SERVER_SRC_MOTION_CONVERT_H_

// Internal: messages of motion_service.proto <-> core and runtime types.

#include <cstdint>

#include "absl/status/statusor.h"
#include "d2delta/core/controller.h"
#include "d2delta/core/lease.h"
#include "d2delta/core/trajectory.h"
#include "d2delta/server/motion_runtime.h"
#include "d2delta/v1/motion_service.pb.h"
#include "google/protobuf/duration.pb.h"
#include "google/protobuf/timestamp.pb.h"

namespace d2delta::server::internal {

/// Steady-clock nanoseconds -> wall-clock timestamp (by the current offset).
google::protobuf::Timestamp SteadyToTimestamp(int64_t steady_ns,
                                              const core::Clock& clock);
google::protobuf::Duration SecondsToDuration(double seconds);
int64_t DurationToNs(const google::protobuf::Duration& d);

/// Checks finiteness and shape; `path` prefixes field names in errors.
absl::StatusOr<MoveSpec> FromProto(const v1::JointMove& m);
absl::StatusOr<MoveSpec> FromProto(const v1::LinearMove& m);
absl::StatusOr<MoveSpec> FromProto(const v1::ArcMove& m);
absl::StatusOr<MoveSpec> FromProto(const v1::PathMove& m, int max_points);

v1::ControllerState ToProto(core::ControllerState s);
v1::MotionOutcome ToProto(core::MotionOutcome o);
v1::Lease ToProto(const core::LeaseInfo& lease, const core::Clock& clock);
v1::MotionStatus ToProto(const MotionEntry& entry, const core::Clock& clock);
/// The state message from a snapshot: tool by FK of the measured joints.
v1::RobotState ToProto(const core::ControllerSnapshot& s,
                       const core::RobotGeometry& geometry,
                       const core::LeaseManager& leases,
                       const core::Clock& clock);
/// The bus counters of a backend that has them (modbus); nothing otherwise.
void FillBusDiagnostics(const core::Backend& backend, v1::RobotState* state);
v1::TrajectorySample ToProto(const core::TrajectorySample& s);
/// The whole record of a motion: planned (recomputed from the recorded path
/// states), commanded and measured with the derived tool motion.
void FillRecord(const MotionEntry& entry, double period_s,
                const core::Clock& clock,
                v1::GetExecutionRecordResponse* response);

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_MOTION_CONVERT_H_
