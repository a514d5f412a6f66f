"""The exception classes the API's error reasons (ErrorReason,
_error_reason.py) map to (docs/api.md "Errors").

Every failed call raises a subclass of D2DeltaError chosen by the reason
the server sent (LEASE_HELD -> LeaseError, BEYOND_REACH -> BeyondReachError,
...); statuses of the gRPC library itself carry no reason and are mapped by
their code (UNAVAILABLE -> ConnectionLostError, DEADLINE_EXCEEDED ->
DeadlineError). `except d2delta.D2DeltaError` still catches them all.
"""

from typing import Dict, Mapping, Optional, Type

import grpc

from d2delta.v1 import motion_service_pb2 as _m

from ._error_reason import ErrorReason as ErrorReason  # re-exported
from ._rpc import error_details_pb2 as _details
from ._rpc import status_pb2 as _status


def reason_of(text: str) -> ErrorReason:
    """The ErrorReason named `text`, or ErrorReason.UNSPECIFIED."""
    try:
        return ErrorReason(text)
    except ValueError:
        return ErrorReason.UNSPECIFIED


def _number(text: Optional[str]) -> Optional[float]:
    try:
        return float(text) if text else None
    except ValueError:
        return None


class D2DeltaError(Exception):
    """A failed call: gRPC `code`, `message`, and the server's ErrorInfo:
    `reason` (an ErrorReason; UNSPECIFIED for statuses of the gRPC library
    itself), `field` and `metadata` (holder, motion_id, value, limit, ...:
    docs/api.md "Errors")."""

    def __init__(self, code: grpc.StatusCode, message: str, reason: str = "",
                 field: str = "",
                 metadata: Optional[Mapping[str, str]] = None) -> None:
        why = reason_of(reason) if reason else ErrorReason.UNSPECIFIED
        super().__init__(f"{code.name}: {message}" +
                         (f" [{why.value}]" if why.value != "UNSPECIFIED"
                          else ""))
        self.code = code
        self.message = message
        self.reason: ErrorReason = why
        self.field = field
        self.metadata: Dict[str, str] = dict(metadata or {})

    @classmethod
    def from_rpc_error(cls, error: grpc.RpcError) -> "D2DeltaError":
        """The D2DeltaError subclass for a failed gRPC call (by its
        ErrorInfo reason, else by its code)."""
        reason = field = ""
        metadata: Dict[str, str] = {}
        for key, value in error.trailing_metadata() or ():
            if key != "grpc-status-details-bin":
                continue
            status = _status.Status.FromString(value)
            for any_detail in status.details:
                info = _details.ErrorInfo()
                if any_detail.Unpack(info):
                    reason = info.reason
                    metadata = dict(info.metadata)
                    field = metadata.get("field", "")
        code: grpc.StatusCode = error.code()
        return error_class(reason_of(reason), code)(
            code, error.details() or "", reason, field, metadata)


class RequestError(D2DeltaError):
    """The request itself is malformed (NOT_FINITE, INVALID_VALUE,
    INVALID_GEOMETRY, REQUEST_ID_REUSED): fix it; a retry cannot help."""


class OutOfRangeError(D2DeltaError):
    """A value beyond what the robot or its configuration allows
    (LIMIT_EXCEEDED, JOINT_LIMIT, ASSEMBLY_MODE, DOES_NOT_ASSEMBLE,
    SINGULARITY). `field` names the request field; `value` and `limit` are
    the numbers from the ErrorInfo metadata (in the field's unit: mm, rad,
    mm/s, ...) or None where the server gave none."""

    def __init__(self, code: grpc.StatusCode, message: str, reason: str = "",
                 field: str = "",
                 metadata: Optional[Mapping[str, str]] = None) -> None:
        super().__init__(code, message, reason, field, metadata)
        self.value = _number(self.metadata.get("value"))
        self.limit = _number(self.metadata.get("limit"))


class BeyondReachError(OutOfRangeError):
    """BEYOND_REACH: the tool point is farther than the arms reach."""


class NotFoundError(D2DeltaError):
    """UNKNOWN_NAME, UNKNOWN_ID: no point, frame, motion, job or version of
    that name or id (`metadata["value"]`)."""


class NameTakenError(D2DeltaError):
    """NAME_TAKEN: a taught point or work frame of that name exists."""


class LeaseError(D2DeltaError):
    """The lease is in the way: LEASE_REQUIRED (none held or given),
    LEASE_HELD (another client holds it: `metadata["holder"]`)."""


class LeaseLostError(LeaseError):
    """This client's lease is gone: LEASE_EXPIRED (it lapsed: no renewal
    within its time to live) or LEASE_TAKEN (an admin took it over;
    `metadata["holder"]` says who). Raised by the server, and by the client
    on the first call that uses a lease whose heartbeat failed
    (Lease.lost)."""


class NotEnabledError(D2DeltaError):
    """NOT_ENABLED: the drives are disabled; enable() first."""


class FaultError(D2DeltaError):
    """The controller or backend is faulted or refuses: CONTROLLER_FAULT,
    EMERGENCY_STOP_ACTIVE, FAULT_PERSISTS, FEEDBACK_LOST, BACKEND_REFUSED,
    NOT_REFERENCED (`metadata`: fault, fault_word)."""


class StateError(D2DeltaError):
    """The controller's state is in the way: CONTROLLER_STOPPING,
    MOTION_RUNNING, JOG_RUNNING, NOT_AT_PATH_START, CHANGE_UNDER_MOTION,
    NO_FAULT, STATE_CHANGE_TIMEOUT."""


class InterruptedCallError(D2DeltaError):
    """INTERRUPTED, DEADMAN_TIMEOUT: a stop, preemption, lease lapse or the
    jog deadman ended the call; REQUEST_IN_PROGRESS: the first call with
    this request_id is still running (retry shortly)."""


class DeadlineError(D2DeltaError):
    """DEADLINE_PASSED, or the call's deadline (gRPC DEADLINE_EXCEEDED)."""


class CallCancelledError(D2DeltaError):
    """CALLER_CANCELLED (gRPC CANCELLED)."""


class ConnectionLostError(D2DeltaError):
    """The server is unreachable or stopping: gRPC UNAVAILABLE,
    SHUTTING_DOWN. Retry against the restarted server."""


class ResourceError(D2DeltaError):
    """TOO_MANY_STREAMS, RESOURCE_LIMIT (`metadata["limit"]`)."""


class NotSupportedError(D2DeltaError):
    """NOT_SUPPORTED: the server does not offer this here."""


class AuthenticationError(D2DeltaError):
    """TOKEN_MISSING, TOKEN_INVALID: send a valid bearer token."""


class PermissionDeniedError(D2DeltaError):
    """ROLE_INSUFFICIENT: the token's role (`metadata["role"]`) is below
    the method's (`metadata["required_role"]`)."""


class CalibrationError(D2DeltaError):
    """CALIBRATION_NOT_APPLICABLE, or a calibration job that failed or was
    cancelled (calibrate())."""


class InternalError(D2DeltaError):
    """INTERNAL_ERROR: a bug in the server. Report it."""


class MotionFailedError(D2DeltaError):
    """A motion ended otherwise than SUCCEEDED (wait(), moves with wait).
    `status` is its final MotionStatus, `outcome` its MotionOutcome value
    (d2delta.v1.motion_service_pb2.MOTION_OUTCOME_*), `motion_id` its id."""

    def __init__(self, status: _m.MotionStatus) -> None:
        outcome = _m.MotionOutcome.Name(status.outcome)
        super().__init__(grpc.StatusCode.ABORTED,
                         f"motion {status.motion_id} {outcome}: "
                         f"{status.end_reason}")
        self.status = status
        self.outcome = status.outcome
        self.motion_id = status.motion_id


_BY_REASON: Dict[str, Type[D2DeltaError]] = {
    "NOT_FINITE": RequestError, "INVALID_VALUE": RequestError,
    "INVALID_GEOMETRY": RequestError, "REQUEST_ID_REUSED": RequestError,
    "LIMIT_EXCEEDED": OutOfRangeError, "JOINT_LIMIT": OutOfRangeError,
    "ASSEMBLY_MODE": OutOfRangeError, "DOES_NOT_ASSEMBLE": OutOfRangeError,
    "SINGULARITY": OutOfRangeError, "BEYOND_REACH": BeyondReachError,
    "NAME_TAKEN": NameTakenError,
    "UNKNOWN_NAME": NotFoundError, "UNKNOWN_ID": NotFoundError,
    "LEASE_REQUIRED": LeaseError, "LEASE_HELD": LeaseError,
    "LEASE_EXPIRED": LeaseLostError, "LEASE_TAKEN": LeaseLostError,
    "NOT_ENABLED": NotEnabledError,
    "CONTROLLER_FAULT": FaultError, "EMERGENCY_STOP_ACTIVE": FaultError,
    "FAULT_PERSISTS": FaultError, "FEEDBACK_LOST": FaultError,
    "BACKEND_REFUSED": FaultError, "NOT_REFERENCED": FaultError,
    "CONTROLLER_STOPPING": StateError, "MOTION_RUNNING": StateError,
    "JOG_RUNNING": StateError, "NOT_AT_PATH_START": StateError,
    "CHANGE_UNDER_MOTION": StateError, "NO_FAULT": StateError,
    "STATE_CHANGE_TIMEOUT": StateError,
    "INTERRUPTED": InterruptedCallError,
    "DEADMAN_TIMEOUT": InterruptedCallError,
    "REQUEST_IN_PROGRESS": InterruptedCallError,
    "DEADLINE_PASSED": DeadlineError,
    "CALLER_CANCELLED": CallCancelledError,
    "SHUTTING_DOWN": ConnectionLostError,
    "TOO_MANY_STREAMS": ResourceError, "RESOURCE_LIMIT": ResourceError,
    "NOT_SUPPORTED": NotSupportedError,
    "TOKEN_MISSING": AuthenticationError, "TOKEN_INVALID": AuthenticationError,
    "ROLE_INSUFFICIENT": PermissionDeniedError,
    "CALIBRATION_NOT_APPLICABLE": CalibrationError,
    "INTERNAL_ERROR": InternalError,
}

# Statuses without a reason (made by the gRPC library, or a server without
# ErrorInfo): by their code.
_BY_CODE: Dict[grpc.StatusCode, Type[D2DeltaError]] = {
    grpc.StatusCode.UNAVAILABLE: ConnectionLostError,
    grpc.StatusCode.DEADLINE_EXCEEDED: DeadlineError,
    grpc.StatusCode.CANCELLED: CallCancelledError,
    grpc.StatusCode.UNAUTHENTICATED: AuthenticationError,
    grpc.StatusCode.PERMISSION_DENIED: PermissionDeniedError,
    grpc.StatusCode.RESOURCE_EXHAUSTED: ResourceError,
    grpc.StatusCode.UNIMPLEMENTED: NotSupportedError,
    grpc.StatusCode.INTERNAL: InternalError,
}


def error_class(reason: ErrorReason,
                code: grpc.StatusCode) -> Type[D2DeltaError]:
    """The exception class for `reason` (an ErrorReason), or by `code` when
    the status carried no reason."""
    by_reason = _BY_REASON.get(str(reason.value))
    return by_reason if by_reason is not None else _BY_CODE.get(code,
                                                                D2DeltaError)
