#ifndef D2DELTA_UTIL_ERROR_INFO_H_
#define D2DELTA_UTIL_ERROR_INFO_H_

/// @file
/// Machine-readable details on core errors, carried as absl::Status payloads:
/// a reason (UPPER_SNAKE, stable across releases) and the name of the input
/// field at fault, local to the call ("theta1_rad", "x_mm", "l2_mm"). The
/// server turns them into google.rpc.ErrorInfo / BadRequest details without
/// parsing messages.

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace d2delta::util {

/// Reasons used by the core.
inline constexpr char kReasonNotFinite[] = "NOT_FINITE";
inline constexpr char kReasonInvalidValue[] = "INVALID_VALUE";
inline constexpr char kReasonBeyondReach[] = "BEYOND_REACH";
inline constexpr char kReasonJointLimit[] = "JOINT_LIMIT";
inline constexpr char kReasonAssemblyMode[] = "ASSEMBLY_MODE";
inline constexpr char kReasonDoesNotAssemble[] = "DOES_NOT_ASSEMBLE";
inline constexpr char kReasonSingularity[] = "SINGULARITY";
inline constexpr char kReasonInvalidGeometry[] = "INVALID_GEOMETRY";
/// A taught point or work frame name that is taken / not known.
inline constexpr char kReasonNameTaken[] = "NAME_TAKEN";
inline constexpr char kReasonUnknownName[] = "UNKNOWN_NAME";

/// Attaches `reason` and (if not empty) `field` to `status` and returns it.
absl::Status WithErrorInfo(absl::Status status, const std::string& reason,
                           const std::string& field = "");

/// The reason attached by WithErrorInfo, or "" if none.
std::string ErrorReason(const absl::Status& status);
/// The field attached by WithErrorInfo, or "" if none.
std::string ErrorField(const absl::Status& status);

/// An INVALID_ARGUMENT about request field `path` ("joints.theta1_rad"),
/// with reason INVALID_VALUE.
absl::Status InvalidField(absl::string_view path, absl::string_view message);

/// Prefixes the local field name of `status` with the request path of the
/// value that was passed down: ("joints", "theta1_rad") ->
/// "joints.theta1_rad". The message is prefixed the same way when it starts
/// with the field name.
absl::Status WithFieldPrefix(absl::Status status, absl::string_view prefix);

}  // namespace d2delta::util

#endif  // D2DELTA_UTIL_ERROR_INFO_H_
