#ifndef D2DELTA_SERVER_SRC_MOTION_CONVERT_H_
#define D2DELTA_SERVER_SRC_MOTION_CONVERT_H_

// Internal: messages of motion_service.proto <-> core and runtime types.

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "d2delta/core/controller.h"
#include "d2delta/core/lease.h"
#include "d2delta/core/trajectory.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/v1/motion_service.pb.h"
#include "google/protobuf/duration.pb.h"
#include "google/protobuf/timestamp.pb.h"

namespace d2delta::server::internal {

/// Steady-clock nanoseconds -> wall-clock timestamp (by the current offset).
google::protobuf::Timestamp SteadyToTimestamp(int64_t steady_ns,
                                              const core::Clock& clock);
google::protobuf::Duration SecondsToDuration(double seconds);
int64_t DurationToNs(const google::protobuf::Duration& d);

/// NaN/inf in either coordinate: INVALID_ARGUMENT naming `path`.x_mm/y_mm.
absl::Status FinitePoint(const std::string& path, const v1::ToolPoint& p);

/// What cell references in a move resolve against (one snapshot per call).
struct CellTargets {
  const CellData* data = nullptr;
  const core::RobotGeometry* geometry = nullptr;
};

/// Checks finiteness and shape and resolves the cell references (taught
/// points, work frames, the tool offset): the MoveSpec holds point-o
/// targets in the robot frame. Errors name the field ("move.frame: no work
/// frame \"x\" (known: ...)").
absl::StatusOr<MoveSpec> FromProto(const v1::JointMove& m,
                                   const CellTargets& cell);
absl::StatusOr<MoveSpec> FromProto(const v1::LinearMove& m,
                                   const CellTargets& cell);
absl::StatusOr<MoveSpec> FromProto(const v1::ArcMove& m,
                                   const CellTargets& cell);
absl::StatusOr<MoveSpec> FromProto(const v1::PathMove& m, int max_points,
                                   const CellTargets& cell);

v1::ControllerState ToProto(core::ControllerState s);
v1::MotionOutcome ToProto(core::MotionOutcome o);
v1::Lease ToProto(const core::LeaseInfo& lease, const core::Clock& clock);
v1::MotionStatus ToProto(const MotionEntry& entry, const core::Clock& clock);

/// A requested stop category; unset and unknown values are the mildest
/// stop, a controlled hold (a stop is never refused).
core::StopCategory FromProto(v1::StopCategory category);

/// A stream's interval: `interval` if set, else `default_ns`; it must be in
/// [min_ns, 60 s] (`min_text` says the lower bound in words).
/// @return INVALID_ARGUMENT naming `field`.
absl::StatusOr<int64_t> IntervalNs(bool has,
                                   const google::protobuf::Duration& interval,
                                   int64_t default_ns, int64_t min_ns,
                                   const char* field, const char* min_text);
/// How far motion `m` got, given its outcome read once before (so that a
/// final outcome and its progress agree).
v1::MotionProgress ProgressOf(const core::Motion& m,
                              core::MotionOutcome outcome);
/// The state message from a snapshot: tool by FK of the measured joints,
/// the TCP (tool + offset) in `tcp_frame` (named `tcp_frame_id`, "" for
/// the robot frame).
v1::RobotState ToProto(const core::ControllerSnapshot& s,
                       const core::RobotGeometry& geometry,
                       const core::LeaseManager& leases,
                       const core::Clock& clock, const CellData& cell,
                       const std::string& tcp_frame_id,
                       const core::WorkFrame& tcp_frame);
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
