#ifndef D2DELTA_UTIL_ERROR_INFO_H_
#define D2DELTA_UTIL_ERROR_INFO_H_

/// @file
/// Machine-readable details on core errors, carried as absl::Status payloads:
/// a reason (UPPER_SNAKE, stable across releases) and the name of the input
/// field at fault, local to the call ("theta1_rad", "x_mm", "l2_mm"). The
/// server turns them into google.rpc.ErrorInfo / BadRequest details without
/// parsing messages.

#include <initializer_list>
#include <map>
#include <string>
#include <utility>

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

/// Reasons of the service's own state and calls (proto/d2delta/v1/
/// error_reason.proto is the list of record; each constant is a value's
/// name without "ERROR_REASON_", checked by tests/server/error_reason_test).
inline constexpr char kReasonLimitExceeded[] = "LIMIT_EXCEEDED";
inline constexpr char kReasonUnknownId[] = "UNKNOWN_ID";
inline constexpr char kReasonLeaseRequired[] = "LEASE_REQUIRED";
inline constexpr char kReasonLeaseHeld[] = "LEASE_HELD";
inline constexpr char kReasonLeaseExpired[] = "LEASE_EXPIRED";
inline constexpr char kReasonLeaseTaken[] = "LEASE_TAKEN";
inline constexpr char kReasonNotEnabled[] = "NOT_ENABLED";
inline constexpr char kReasonControllerFault[] = "CONTROLLER_FAULT";
inline constexpr char kReasonControllerStopping[] = "CONTROLLER_STOPPING";
inline constexpr char kReasonMotionRunning[] = "MOTION_RUNNING";
inline constexpr char kReasonJogRunning[] = "JOG_RUNNING";
inline constexpr char kReasonNotAtPathStart[] = "NOT_AT_PATH_START";
inline constexpr char kReasonNotReferenced[] = "NOT_REFERENCED";
inline constexpr char kReasonEmergencyStopActive[] = "EMERGENCY_STOP_ACTIVE";
inline constexpr char kReasonFaultPersists[] = "FAULT_PERSISTS";
inline constexpr char kReasonNoFault[] = "NO_FAULT";
inline constexpr char kReasonBackendRefused[] = "BACKEND_REFUSED";
inline constexpr char kReasonStateChangeTimeout[] = "STATE_CHANGE_TIMEOUT";
inline constexpr char kReasonChangeUnderMotion[] = "CHANGE_UNDER_MOTION";
inline constexpr char kReasonFeedbackLost[] = "FEEDBACK_LOST";
inline constexpr char kReasonInterrupted[] = "INTERRUPTED";
inline constexpr char kReasonDeadmanTimeout[] = "DEADMAN_TIMEOUT";
inline constexpr char kReasonRequestIdReused[] = "REQUEST_ID_REUSED";
inline constexpr char kReasonRequestInProgress[] = "REQUEST_IN_PROGRESS";
inline constexpr char kReasonDeadlinePassed[] = "DEADLINE_PASSED";
inline constexpr char kReasonCallerCancelled[] = "CALLER_CANCELLED";
inline constexpr char kReasonShuttingDown[] = "SHUTTING_DOWN";
inline constexpr char kReasonTooManyStreams[] = "TOO_MANY_STREAMS";
inline constexpr char kReasonResourceLimit[] = "RESOURCE_LIMIT";
inline constexpr char kReasonNotSupported[] = "NOT_SUPPORTED";
inline constexpr char kReasonTokenMissing[] = "TOKEN_MISSING";
inline constexpr char kReasonTokenInvalid[] = "TOKEN_INVALID";
inline constexpr char kReasonRoleInsufficient[] = "ROLE_INSUFFICIENT";
inline constexpr char kReasonCalibrationNotApplicable[] =
    "CALIBRATION_NOT_APPLICABLE";
inline constexpr char kReasonInternalError[] = "INTERNAL_ERROR";

/// ErrorInfo.metadata keys (error_reason.proto). "field" is set through
/// WithErrorInfo's `field`.
inline constexpr char kMetaValue[] = "value";
inline constexpr char kMetaLimit[] = "limit";
inline constexpr char kMetaHolder[] = "holder";
inline constexpr char kMetaMotionId[] = "motion_id";
inline constexpr char kMetaJogId[] = "jog_id";
inline constexpr char kMetaFault[] = "fault";
inline constexpr char kMetaFaultWord[] = "fault_word";
inline constexpr char kMetaState[] = "state";
// A path refused because it runs further out from an edge its start is on:
// the edge, and the direction that leaves it inward ("0.123, 0.992": a unit
// vector of the tool in the robot frame, or "theta1+" / "theta4-" for a
// joint move).
inline constexpr char kMetaEdge[] = "edge";
inline constexpr char kMetaInward[] = "inward";

/// Attaches `reason` and (if not empty) `field` to `status` and returns it.
absl::Status WithErrorInfo(absl::Status status, const std::string& reason,
                           const std::string& field = "");

/// Attaches one metadata fact (`key` = `value`) to `status` and returns it;
/// a later value for the same key replaces the earlier one.
absl::Status WithErrorMetadata(absl::Status status, absl::string_view key,
                               absl::string_view value);

/// `status` with reason, field and metadata in one call:
/// Error(FailedPreconditionError(...), kReasonLeaseHeld, {{kMetaHolder, h}}).
absl::Status Error(
    absl::Status status, const std::string& reason,
    std::initializer_list<std::pair<absl::string_view, std::string>> metadata,
    const std::string& field = "");

/// `status` with another message, keeping code, reason, field and metadata.
absl::Status WithMessage(const absl::Status& status, absl::string_view message);

/// The metadata attached by WithErrorMetadata, by key (without "field").
std::map<std::string, std::string> ErrorMetadata(const absl::Status& status);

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
/// with the field name. A status with a reason but no field is about the
/// whole value: its field becomes `prefix`.
absl::Status WithFieldPrefix(absl::Status status, absl::string_view prefix);

}  // namespace d2delta::util

#endif  // D2DELTA_UTIL_ERROR_INFO_H_
