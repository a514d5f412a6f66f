"""The API's error reasons as a typed value (d2delta.v1.ErrorReason)."""

import enum

from d2delta.v1 import error_reason_pb2 as _e

_PREFIX = "ERROR_REASON_"


def _members():
    names = [v.name[len(_PREFIX):] for v in _e.ErrorReason.DESCRIPTOR.values]
    return {name: name for name in names}


# A str enum: ErrorReason.LEASE_HELD == "LEASE_HELD", the ErrorInfo.reason
# string the server sends (docs/api.md "Errors" says what to do next).
ErrorReason = enum.Enum("ErrorReason", _members(), type=str)
# Printed as the reason itself ("LEASE_HELD"), as the server sends it.
ErrorReason.__str__ = lambda self: self.value
ErrorReason.__format__ = lambda self, spec: format(self.value, spec)
ErrorReason.__doc__ = ("Why a call failed: the values of d2delta.v1."
                       "ErrorReason without their ERROR_REASON_ prefix.")


def reason_of(text):
    """The ErrorReason named `text`, or ErrorReason.UNSPECIFIED."""
    try:
        return ErrorReason(text)
    except ValueError:
        return ErrorReason.UNSPECIFIED
