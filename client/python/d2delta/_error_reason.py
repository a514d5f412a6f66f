"""d2delta.ErrorReason: the values of the proto enum d2delta.v1.ErrorReason
without their ERROR_REASON_ prefix, written out so that type checkers know
them (a misspelt reason is an error under mypy, not Any).
tests/python/test_sdk_errors.py checks that they are exactly the proto's,
in its order; a value added there must be added here.
"""

import enum


class ErrorReason(str, enum.Enum):
    """Why a call failed: the values of d2delta.v1.ErrorReason without
    their ERROR_REASON_ prefix. A str enum: ErrorReason.LEASE_HELD ==
    "LEASE_HELD", the ErrorInfo.reason string the server sends (docs/api.md
    "Errors" says what to do next)."""

    # Printed as the reason itself ("LEASE_HELD"), as the server sends it.
    def __str__(self) -> str:
        return str(self.value)

    def __format__(self, spec: str) -> str:
        return format(str(self.value), spec)

    UNSPECIFIED = "UNSPECIFIED"
    NOT_FINITE = "NOT_FINITE"
    INVALID_VALUE = "INVALID_VALUE"
    LIMIT_EXCEEDED = "LIMIT_EXCEEDED"
    BEYOND_REACH = "BEYOND_REACH"
    JOINT_LIMIT = "JOINT_LIMIT"
    ASSEMBLY_MODE = "ASSEMBLY_MODE"
    DOES_NOT_ASSEMBLE = "DOES_NOT_ASSEMBLE"
    SINGULARITY = "SINGULARITY"
    INVALID_GEOMETRY = "INVALID_GEOMETRY"
    NAME_TAKEN = "NAME_TAKEN"
    UNKNOWN_NAME = "UNKNOWN_NAME"
    UNKNOWN_ID = "UNKNOWN_ID"
    LEASE_REQUIRED = "LEASE_REQUIRED"
    LEASE_HELD = "LEASE_HELD"
    LEASE_EXPIRED = "LEASE_EXPIRED"
    LEASE_TAKEN = "LEASE_TAKEN"
    NOT_ENABLED = "NOT_ENABLED"
    CONTROLLER_FAULT = "CONTROLLER_FAULT"
    CONTROLLER_STOPPING = "CONTROLLER_STOPPING"
    MOTION_RUNNING = "MOTION_RUNNING"
    JOG_RUNNING = "JOG_RUNNING"
    NOT_AT_PATH_START = "NOT_AT_PATH_START"
    NOT_REFERENCED = "NOT_REFERENCED"
    EMERGENCY_STOP_ACTIVE = "EMERGENCY_STOP_ACTIVE"
    FAULT_PERSISTS = "FAULT_PERSISTS"
    NO_FAULT = "NO_FAULT"
    BACKEND_REFUSED = "BACKEND_REFUSED"
    STATE_CHANGE_TIMEOUT = "STATE_CHANGE_TIMEOUT"
    CHANGE_UNDER_MOTION = "CHANGE_UNDER_MOTION"
    FEEDBACK_LOST = "FEEDBACK_LOST"
    INTERRUPTED = "INTERRUPTED"
    DEADLINE_PASSED = "DEADLINE_PASSED"
    DEADMAN_TIMEOUT = "DEADMAN_TIMEOUT"
    REQUEST_ID_REUSED = "REQUEST_ID_REUSED"
    REQUEST_IN_PROGRESS = "REQUEST_IN_PROGRESS"
    CALLER_CANCELLED = "CALLER_CANCELLED"
    SHUTTING_DOWN = "SHUTTING_DOWN"
    TOO_MANY_STREAMS = "TOO_MANY_STREAMS"
    RESOURCE_LIMIT = "RESOURCE_LIMIT"
    NOT_SUPPORTED = "NOT_SUPPORTED"
    TOKEN_MISSING = "TOKEN_MISSING"
    TOKEN_INVALID = "TOKEN_INVALID"
    ROLE_INSUFFICIENT = "ROLE_INSUFFICIENT"
    CALIBRATION_NOT_APPLICABLE = "CALIBRATION_NOT_APPLICABLE"
    INTERNAL_ERROR = "INTERNAL_ERROR"
