#ifndef D2DELTA_RUNTIME_CONVERT_H_
#define D2DELTA_RUNTIME_CONVERT_H_

/// @file
/// Conversions between d2delta.v1 messages and core value types. Input
/// conversions validate shape (enum values, presence) and name the request
/// field on error; values (NaN, limits, reach) are the core's to judge.

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/core/batch_kinematics.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/path_check.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/workspace.h"
#include "d2delta/core/workspace_boundary.h"
#include "d2delta/v1/kinematics_service.pb.h"
#include "d2delta/v1/types.pb.h"
#include "d2delta/v1/workspace_service.pb.h"

namespace d2delta::runtime {

// Input -> core.
core::ToolPoint FromProto(const v1::ToolPoint& p);
core::JointAngles FromProto(const v1::JointAngles& q);
core::JointMotion FromProto(const v1::JointMotion& m);
core::ToolMotion FromProto(const v1::ToolMotion& m);

/// UNSPECIFIED -> `fallback`; an unknown value -> INVALID_ARGUMENT at `path`.
absl::StatusOr<core::AssemblyMode> FromProto(v1::AssemblyMode m,
                                             core::AssemblyMode fallback,
                                             absl::string_view path);
absl::StatusOr<core::ElbowMode> FromProto(v1::ElbowMode m,
                                          core::ElbowMode fallback,
                                          absl::string_view path);

/// Unset fields take `defaults`; the result is validated.
absl::StatusOr<core::SingularityMargins> FromProto(
    const v1::SingularityMargins& m, const core::SingularityMargins& defaults,
    absl::string_view path);

/// Fields that are set override `base` (used for the configuration file and
/// for state files); not validated here (RobotGeometry::Create does that).
absl::StatusOr<core::GeometrySpec> MergeGeometry(const v1::Geometry& g,
                                                 const core::GeometrySpec& base,
                                                 absl::string_view path);

// Core -> output.
v1::ToolPoint ToProto(const core::ToolPoint& p);
v1::JointAngles ToProto(const core::JointAngles& q);
v1::AssemblyMode ToProto(core::AssemblyMode m);
v1::ElbowMode ToProto(core::ElbowMode m);
v1::WorkingMode ToProto(const core::WorkingMode& m);
v1::Geometry ToProto(const core::GeometrySpec& g);
v1::SingularityMargins ToProto(const core::SingularityMargins& m);
v1::Configuration ToProto(const core::Configuration& c);
v1::SingularityMeasures ToProto(const core::SingularityMeasures& m);
v1::Matrix2 ToProto(const core::Matrix2& m);
v1::JointMotion ToProto(const core::JointMotion& m);
v1::ToolMotion ToProto(const core::ToolMotion& m);
v1::Rectangle ToProto(const core::RectangleMm& r);
v1::ReachFailure ToProto(core::ReachFailure f);
v1::PathCheckResult ToProto(const core::PathCheckResult& r);
v1::PointStatus ToProto(core::BatchStatus s);

core::RectangleMm FromProto(const v1::Rectangle& r);

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_CONVERT_H_
