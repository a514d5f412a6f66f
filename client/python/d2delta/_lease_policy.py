"""When a lease's heartbeat gives up, and the error that says why: shared
by the thread of d2delta.Lease and the task of d2delta.aio.Lease.

A renewal that times out or finds the server unavailable is tried again,
each try with all the time the lease has left, until the lease would have
lapsed (counted from when the last successful renewal was sent: never later
than the server's own count): one slow call on a loaded machine must not
lose the lease. Any other error (LEASE_EXPIRED, LEASE_TAKEN: the lease is
gone) ends the heartbeat at once. Either way the lease is lost: the next
call that uses it raises the LeaseLostError, and on_lost hears of it.
"""

from typing import Callable, Optional

import grpc

from ._errors import D2DeltaError, LeaseLostError

#: Called once, from the heartbeat (a thread or a task), when it gives up.
OnLost = Callable[[LeaseLostError], None]

# The shortest renewal deadline, s (a lease about to lapse still gets one
# try).
MIN_RENEWAL_TIMEOUT_S = 0.05
# Pause between tries of a renewal that timed out, s.
RETRY_PAUSE_S = 0.01


def renewal_timeout(renewed_at: float, ttl_s: float, now: float) -> float:
    """The deadline of a renewal try, s: all the time the lease has left."""
    return max(renewed_at + ttl_s - now, MIN_RENEWAL_TIMEOUT_S)


def gives_up(error: grpc.RpcError, renewed_at: float, ttl_s: float,
             now: float) -> bool:
    """Whether the heartbeat ends after a failed renewal: the lease is gone,
    or it has lapsed by our count (renewed_at: when the last renewal that
    succeeded was sent)."""
    return not retryable(error) or now >= renewed_at + ttl_s


def retryable(error: grpc.RpcError) -> bool:
    return error.code() in (grpc.StatusCode.DEADLINE_EXCEEDED,
                            grpc.StatusCode.UNAVAILABLE)


def lost_error(lease_id: str, holder: str, ttl_s: float,
               error: grpc.RpcError) -> LeaseLostError:
    """The LeaseLostError for a heartbeat that ended on `error`: the
    server's own (LEASE_EXPIRED, LEASE_TAKEN with the new holder), or, when
    no renewal was answered within the time to live, LEASE_EXPIRED made
    here (the server counts the same lapse)."""
    cause = D2DeltaError.from_rpc_error(error)
    if isinstance(cause, LeaseLostError):
        return cause
    if retryable(error):
        message = (f"lease {lease_id} of {holder!r} lapsed: no renewal was "
                   f"answered within its time to live ttl_s = {ttl_s:g} s "
                   f"(last try: {cause.code.name}: {cause.message})")
    else:
        message = (f"lease {lease_id} of {holder!r} lost: its renewal "
                   f"failed: {cause}")
    metadata = dict(cause.metadata, holder=holder, lease_id=lease_id)
    return LeaseLostError(cause.code, message,
                          "LEASE_EXPIRED",
                          cause.field, metadata)


def report(on_lost: Optional[OnLost], error: LeaseLostError) -> None:
    if on_lost is not None:
        on_lost(error)
