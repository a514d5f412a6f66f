"""When a lease's heartbeat gives up, and the error that says why: shared
by the thread of d2delta.Lease and the task of d2delta.aio.Lease, so that
both behave the same.

A renewal that fails is tried again, each try with all the time the lease
has left, until the lease would have lapsed (counted from when the last
successful renewal was sent: never later than the server's own count): one
slow call on a loaded machine, a restarting proxy or a passing server error
must not lose the lease. Only answers that say the lease itself is gone or
not this client's to keep (LEASE_EXPIRED, LEASE_TAKEN, UNKNOWN_ID,
LEASE_REQUIRED; UNAUTHENTICATED, PERMISSION_DENIED) end the heartbeat at
once: no retry can change them. So does an exception that is not a gRPC
status (a closed channel). Either way the lease is lost: the next call
that uses it raises the LeaseLostError, and on_lost hears of it.
"""

import logging
from typing import Callable, Optional

import grpc

from ._errors import D2DeltaError, ErrorReason, LeaseLostError

#: Called once, from the heartbeat (a thread or a task), when it gives up.
OnLost = Callable[[LeaseLostError], None]

# The shortest renewal deadline, s (a lease about to lapse still gets one
# try).
MIN_RENEWAL_TIMEOUT_S = 0.05
# Pause between tries of a renewal that failed, s.
RETRY_PAUSE_S = 0.01

_FINAL_REASONS = frozenset({
    ErrorReason.LEASE_EXPIRED, ErrorReason.LEASE_TAKEN,
    ErrorReason.UNKNOWN_ID, ErrorReason.LEASE_REQUIRED})
_FINAL_CODES = frozenset({grpc.StatusCode.UNAUTHENTICATED,
                          grpc.StatusCode.PERMISSION_DENIED})

_log = logging.getLogger("d2delta")


def renewal_timeout(renewed_at: float, ttl_s: float, now: float) -> float:
    """The deadline of a renewal try, s: all the time the lease has left."""
    return max(renewed_at + ttl_s - now, MIN_RENEWAL_TIMEOUT_S)


def gives_up(error: BaseException, renewed_at: float, ttl_s: float,
             now: float) -> bool:
    """Whether the heartbeat ends after a failed renewal: no retry can help
    (module docstring), or the lease has lapsed by our count (renewed_at:
    when the last renewal that succeeded was sent)."""
    return final(error) or now >= renewed_at + ttl_s


def final(error: BaseException) -> bool:
    """Whether a renewal's failure says the lease cannot be kept at all."""
    if not isinstance(error, grpc.RpcError):
        return True  # not an answer of the server: the channel is unusable
    cause = D2DeltaError.from_rpc_error(error)
    return cause.reason in _FINAL_REASONS or cause.code in _FINAL_CODES


def lost_error(lease_id: str, holder: str, ttl_s: float,
               error: BaseException) -> LeaseLostError:
    """The LeaseLostError for a heartbeat that ended on `error` (chained as
    its __cause__). It carries the server's reason when the server gave the
    final answer (LEASE_TAKEN with the new holder, ...); LEASE_EXPIRED when
    no renewal was answered within the time to live (the server counts the
    same lapse), or the heartbeat could not send one."""
    cause: BaseException = error
    if isinstance(error, grpc.RpcError):
        answer = D2DeltaError.from_rpc_error(error)
        if isinstance(answer, LeaseLostError):
            return answer  # the server's own words
        cause = answer
        code, text = answer.code, f"{answer.code.name}: {answer.message}"
        reason = (str(answer.reason.value) if final(error)
                  else ErrorReason.LEASE_EXPIRED.value)
        field, metadata = answer.field, dict(answer.metadata)
    else:
        code, text = grpc.StatusCode.CANCELLED, repr(error)
        reason, field, metadata = ErrorReason.LEASE_EXPIRED.value, "", {}
    if not final(error):
        message = (f"lease {lease_id} of {holder!r} lapsed: no renewal was "
                   f"answered within its time to live ttl_s = {ttl_s:g} s "
                   f"(last try: {text})")
    else:
        message = (f"lease {lease_id} of {holder!r} lost: its renewal "
                   f"failed: {text}")
    metadata.update(holder=holder, lease_id=lease_id)
    lost = LeaseLostError(code, message, reason, field, metadata)
    lost.__cause__ = cause
    return lost


def report(on_lost: Optional[OnLost], error: LeaseLostError) -> None:
    """Calls on_lost; an exception of it is logged, not raised: it must not
    end the heartbeat's thread or task in a way that keeps release() from
    releasing (or a closing Robot from closing)."""
    if on_lost is None:
        return
    try:
        on_lost(error)
    except Exception:
        _log.exception("the on_lost callback of lease %s raised",
                       error.metadata.get("lease_id", "?"))
